#!/usr/bin/env bash
# Reference equivalence with gensim's HdpModel, in a virtual environment of
# its own (build/venv-ref, made once from PyPI).
set -euo pipefail
cd "$(dirname "$0")/.."
venv=build/venv-ref
if [ ! -x "$venv/bin/python" ] || ! "$venv/bin/python" -c "import gensim" 2>/dev/null; then
    python3 -m venv "$venv" >/dev/null
    "$venv/bin/pip" install -q "gensim==4.4.0" "numpy<3" "scipy" >/dev/null
fi
exec "$venv/bin/python" tests/ref/gensim_reference.py
