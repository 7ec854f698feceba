#!/usr/bin/env bash
# make demo-fleet, small (issue 31, part 5): robot A taught by the scripted
# person, robot B in another namespace, taught nothing, clears a category
# only A was taught; passes only when B's task succeeds with no wrong object
# moved (tools/demo/run_demo_fleet's exit status and its summary line).
set -u
build=${1:-build}
cd "$(dirname "$0")/../.."
command -v mosquitto >/dev/null || [ -x /usr/sbin/mosquitto ] ||
    { echo "SKIP demo_fleet: mosquitto is not installed (tools/apt/fleet.txt)"; exit 0; }
unshare -n true 2>/dev/null || { echo "SKIP demo_fleet: cannot make network namespaces"; exit 0; }
out=$(mktemp -d /tmp/hdp-demo-fleet-test.XXXXXX)
BUILD=$build timeout 600 tools/demo/run_demo_fleet --seed 1 --new 2 --out "$out" >"$out/run.log" 2>&1
rc=$?
summary=$(grep -E "objects wrongly moved" "$out/run.log" | tail -1)
if [ $rc -eq 0 ] && echo "$summary" | grep -q "objects wrongly moved 0, left behind 0,.*SUCCESS"; then
    echo "PASS demo_fleet_b_clears_what_only_a_was_taught"
    rm -rf "$out"
else
    echo "FAIL demo_fleet_b_clears_what_only_a_was_taught: rc $rc; $summary (log $out/run.log)"
    tail -n 15 "$out/run.log" | sed 's/^/# /'
fi
exit 0
