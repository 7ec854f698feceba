#!/usr/bin/env bash
# The Python bindings (bindings/python/hdp) over build/libhdp.so.
set -euo pipefail
cd "$(dirname "$0")/.."
python=$(tools/pyenv)
exec "$python" tests/bindings/test_python.py
