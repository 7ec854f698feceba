#!/usr/bin/env bash
# The gensim peer's server (tests/eval/test_gensim_learner.py), in the project's venv.
set -euo pipefail
cd "$(dirname "$0")/../.."
python=$(tools/pyenv)
exec "$python" tests/eval/test_gensim_learner.py
