#!/usr/bin/env bash
# The generated Python message types against the C recognizer over LCM, sealed
# and verified by localhdp.auth with a cell of the test's own, in a private
# network namespace made here (unshare -n, or -rn without root).
# Usage: tests/runtime/test_lcmtypes_python.sh [BUILD]
set -u
build=${1:-build}
. "$(dirname "$0")/../netns.sh"
in_private_netns lcmtypes_python "$0" "$build"
dir=$(mktemp -d /tmp/hdp-rt-py-XXXXXX)
# A fresh cell of the test's own: the recognizer's key, and the teacher's for
# the Python client, which takes it as the C tools do ($HDP_KEY).
"$build/runtime/hdp-keys" init "$dir/cell" >/dev/null || { echo "FAIL lcmtypes_python_cell: hdp-keys init"; exit 1; }
"$build/runtime/hdp-recognizer" --model-dir "$dir/model" --set core.max_categories=8 \
    --set core.max_topics=10 --set core.max_view_topics=4 --key "$dir/cell/recognizer.key" \
    >"$dir/recognizer.log" 2>&1 &
pid=$!
sleep 0.3
HDP_KEY="$dir/cell/teacher.key" python3 "$(dirname "$0")/lcmtypes_python.py" "$build/lcmtypes/python"
rc=$?
kill -TERM "$pid"
wait "$pid"
[ "$rc" -eq 0 ] && rm -rf "$dir" || echo "# kept $dir"
exit "$rc"
