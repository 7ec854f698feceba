#!/usr/bin/env bash
# Reference equivalence with gensim's HdpModel (tests/ref/gensim_reference.py).
set -euo pipefail
cd "$(dirname "$0")/.."
python=$(tools/pyenv)
exec "$python" tests/ref/gensim_reference.py
