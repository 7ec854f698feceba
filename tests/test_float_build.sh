#!/usr/bin/env bash
# The core built with REAL=float (hdp_real = float, in build/float) passes the
# core tests at its own precision. The gensim reference is a double-precision
# property and is not repeated here.
set -u
cd "$(dirname "$0")/.."
tests=(test_math test_core test_baselines test_noheap test_ask_prune test_fleet)
if ! make -s BUILD=build/float REAL=float "${tests[@]/#/build/float/tests/}" >build/float.log 2>&1; then
    echo "FAIL float_build_compiles: $(grep -m1 -E 'error' build/float.log)"
    exit 1
fi
echo "PASS float_build_compiles"
rc=0
for t in "${tests[@]}"; do
    build/float/tests/$t | sed -E 's/^(PASS|FAIL|SKIP) /\1 float:/' || rc=1
done
exit $rc
