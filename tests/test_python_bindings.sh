#!/usr/bin/env bash
# The Python package localhdp (bindings/python): installed exactly as a user
# does, `pip install ./bindings/python`, into the project's virtual
# environment, then its pytest suite (tests/bindings), one PASS/FAIL line per
# test for tests/run.
set -uo pipefail
cd "$(dirname "$0")/.."
python=$(tools/pyenv) || { echo "FAIL python_environment: tools/pyenv failed"; exit 1; }
log=${BUILD:-build}/test-logs/pip-install.log
mkdir -p "$(dirname "$log")"
if "$(dirname "$python")/pip" install --disable-pip-version-check --force-reinstall --no-deps ./bindings/python \
        >"$log" 2>&1; then
    echo "PASS pip_install_builds_localhdp"
else
    echo "FAIL pip_install_builds_localhdp: $(grep -m1 -iE 'error' "$log") (log $log)"
    exit 1
fi
# From outside the checkout, so that `import localhdp` is the installed package.
cd /tmp && "$python" -m pytest -q -rA -p no:cacheprovider "$OLDPWD/tests/bindings" 2>&1 |
    sed -nE -e 's/^PASSED [^:]*::(.*)$/PASS \1/p' -e 's/^FAILED [^:]*::([^ ]*) - (.*)$/FAIL \1: \2/p' \
        -e 's/^FAILED [^:]*::([^ ]*)$/FAIL \1/p' -e 's/^SKIPPED \[[0-9]+\] [^:]*:[0-9]+: (.*)$/SKIP python: \1/p' \
        -e 's/^ERROR [^:]*::([^ ]*).*$/FAIL \1: error in set-up/p'
exit "${PIPESTATUS[0]}"
