#!/usr/bin/env bash
# The fleet in one cell, over LCM (issue 31, parts 2 and 4): two recognizers,
# each with its own request channel and model directory, sharing on the
# cell's fleet group. Checks: what A is taught, B knows and names right; a
# forget, an undo and a rename made on A (from hdp-teacher, and from Python:
# localhdp.fleet) each survive a kill -9 of A and reach B as what they are;
# B killed while A changes things catches up when it starts again; states
# sealed by a principal outside the fleet, or in it without the share right,
# change nothing. Runs itself in a private network namespace.
set -u
build=${1:-build}
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
. "$root/tests/netns.sh"
in_private_netns fleet_lcm "$0" "$build"
bin=$build/runtime
dir=$(mktemp -d /tmp/hdp-fleet-lcm-XXXXXX)
pids=()
failed=0
cleanup() {
    for p in "${pids[@]}"; do kill "$p" 2>/dev/null; done
    for p in "${pids[@]}"; do wait "$p" 2>/dev/null; done
}
trap cleanup EXIT
check() {
    if [ "$2" -eq 0 ]; then echo "PASS $1"; else echo "FAIL $1: $3"; failed=1; fi
}
U=udpm://239.255.76.67
FLEET_URL="$U:7700?ttl=0&recv_buf_size=2097152"
"$bin/hdp-keys" init "$dir/cell" >/dev/null
"$bin/hdp-keys" add "$dir/cell" recognizer-b result,share
"$bin/hdp-keys" add "$dir/cell" no-share result
"$bin/hdp-keys" init "$dir/stranger" >/dev/null

start() { # NAME KEY REQUEST-PORT
    cat >"$dir/$1.ini" <<INI
[recognizer]
model_dir = $dir/model-$1
lcm_url = $U:$3?ttl=0&recv_buf_size=2097152
snapshot_every = 1
[fleet]
name = f1
lcm_url = $FLEET_URL
batch_ms = 20
INI
    "$bin/hdp-recognizer" --config "$dir/$1.ini" --key "$dir/cell/$2.key" >>"$dir/$1.log" 2>&1 &
    pids+=($!)
    eval "pid_$1=$!"
    sleep 0.3
}
kill9() { # NAME
    local p; eval "p=\$pid_$1"
    kill -9 "$p"; wait "$p" 2>/dev/null
}
TA="$bin/hdp-teacher --key $dir/cell/teacher.key --lcm-url $U:7701?ttl=0"
TB="$bin/hdp-teacher --key $dir/cell/teacher.key --lcm-url $U:7702?ttl=0"
line() { $1 list 2>/dev/null | grep -E "^  $2 "; }
wait_for() { # TEACHER LABEL PATTERN
    for _ in $(seq 40); do line "$1" "$2" | grep -Eq "$3" && return 0; sleep 0.1; done
    return 1
}
printf '1:3 5:2 7:4 9:1\n' >"$dir/v1"; printf '1:2 5:3 7:3 11:1\n' >"$dir/v2"
printf '40:3 41:2 45:4\n' >"$dir/v3"; printf '60:5 61:1 66:2\n' >"$dir/v4"

start a recognizer 7701
start b recognizer-b 7702
$TA teach cup "$dir/v1" >/dev/null && $TA teach cup "$dir/v2" >/dev/null && $TA teach box "$dir/v3" >/dev/null
wait_for "$TB" cup "taught 2 "; check fleet_lcm_b_knows_what_a_was_taught $? "$(line "$TB" cup)"
wait_for "$TB" box "taught 1 " # taught last: the ask below is about it
[ "$($TB ask "$dir/v3" 2>/dev/null | head -1)" = box ]; check fleet_lcm_b_names_a_view_right $? "B named box's view wrongly"

# undo, from hdp-teacher, then a kill -9 of A
$TA teach plate "$dir/v4" >/dev/null && $TA teach plate "$dir/v1" >/dev/null && $TA undo plate >/dev/null
r=$?
kill9 a; start a recognizer 7701
[ $r -eq 0 ] && line "$TA" plate | grep -q "taught 1 "; check fleet_lcm_undo_survives_a_kill $? "$(line "$TA" plate)"
wait_for "$TB" plate "taught 1 "; check fleet_lcm_undo_reaches_b $? "$(line "$TB" plate)"

# rename, from hdp-teacher, then a kill -9 of A
$TA rename cup mug >/dev/null; r=$?
kill9 a; start a recognizer 7701
[ $r -eq 0 ] && line "$TA" mug | grep -q "taught 2 " && line "$TA" cup | grep -q "renamed to mug"
check fleet_lcm_rename_survives_a_kill $? "$(line "$TA" mug) / $(line "$TA" cup)"
wait_for "$TB" mug "taught 2 " && wait_for "$TB" cup "forgotten: renamed to mug"
check fleet_lcm_rename_reaches_b $? "$(line "$TB" mug) / $(line "$TB" cup)"

# forget, from Python (localhdp.fleet), then a kill -9 of A
PYTHONPATH="$build/lcmtypes/python:$root/bindings/python/localhdp" HDP_KEY="$dir/cell/teacher.key" python3 - <<'PY'
import fleet
robot = fleet.Client(url="udpm://239.255.76.67:7701?ttl=0")
robot.forget("box")
try:
    robot.undo("nothing-here")
    print("FAIL fleet_lcm_python_refusal: an undo of an unknown label was not refused")
except fleet.Refused as e:
    print("PASS fleet_lcm_python_refusal" if "unknown" in e.reason.lower() or "label" in e.reason.lower()
          else "FAIL fleet_lcm_python_refusal: %s" % e.reason)
labels = {e["label"]: e for e in robot.list()}
print("PASS fleet_lcm_python_list" if labels["box"]["state"] == "forgotten" and labels["mug"]["views_taught"] == 2
      else "FAIL fleet_lcm_python_list: %r" % labels)
PY
kill9 a; start a recognizer 7701
line "$TA" box | grep -q "forgotten"; check fleet_lcm_forget_survives_a_kill $? "$(line "$TA" box)"
wait_for "$TB" box "forgotten"; check fleet_lcm_forget_reaches_b_as_a_forget $? "$(line "$TB" box)"

# B down while A changes things: it catches up when it starts again
kill9 b
$TA teach bowl "$dir/v3" >/dev/null && $TA forget plate >/dev/null
start b recognizer-b 7702
wait_for "$TB" bowl "taught 1 " && wait_for "$TB" plate "forgotten"
check fleet_lcm_restarted_robot_catches_up $? "$(line "$TB" bowl) / $(line "$TB" plate)"

# forged states on the fleet group: a tombstone of mug at a huge version, a new label
for key in "$dir/stranger/recognizer.key" "$dir/cell/no-share.key"; do
    HDP_KEY=$key python3 "$here/forge_state.py" "$build/lcmtypes/python" "$FLEET_URL" f1 mug 1 1000000
done
sleep 0.5
line "$TA" mug | grep -q "taught 2 " && line "$TB" mug | grep -q "taught 2 "
check fleet_lcm_forged_states_change_nothing $? "$(line "$TA" mug) / $(line "$TB" mug)"
kill "$pid_a" "$pid_b"; wait "$pid_a" "$pid_b" 2>/dev/null
grep -q "refused 2 (" "$dir/a.log" && grep -q "not allowed for this operation 1," "$dir/a.log"
check fleet_lcm_forgeries_counted_as_refusals $? "$(grep messages "$dir/a.log" | tail -1)"
if [ "$failed" -eq 0 ]; then rm -rf "$dir"; else echo "# kept $dir"; fi
exit 0
