#!/usr/bin/env bash
# runtime/can/ur5e.dbc against the codec, with cantools from the test venv (tools/pyenv).
set -u
cd "$(dirname "$0")/../.."
py=$(tools/pyenv) || { echo "FAIL test_dbc: tools/pyenv could not make the venv"; exit 1; }
exec "$py" tests/field/test_dbc.py "${BUILD:-build}/runtime/hdp-can" runtime/can/ur5e.dbc
