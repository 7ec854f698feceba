#!/usr/bin/env bash
# A teaching session recorded with lcm-logger, rebuilt by the log-replay tool
# (hdp-recognizer --replay-log: every message verified with the cell's keys
# from an empty counter state) gives a snapshot byte-equal to the live one
# (issue 15, item 5); played back with lcm-logplayer into the live
# recognizer, every sealed message in it is refused as a replay (issue 28).
# Runs itself again inside a private network namespace (unshare -rn), where
# it starts and ends its own processes by pid.
set -u
cd "$(dirname "$0")/../.."
B=${BUILD:-build}
if [ "${HDP_IN_NETNS:-}" != 1 ]; then
    command -v lcm-logger >/dev/null && command -v lcm-logplayer >/dev/null ||
        { echo "FAIL lcm_replay: lcm-logger/lcm-logplayer missing (liblcm-bin: tools/install-deps)"; exit 1; }
    HDP_IN_NETNS=1 exec unshare -rn "$0" "$@"
fi
ip link set lo up && ip route add 224.0.0.0/4 dev lo
URL="udpm://239.255.76.69:7669?ttl=0"
# What clients sent: the recognizer's own answers in the log are not played
# back (LCM over UDP: every message on the group lands in the recognizer's
# socket buffer, and a replay faster than the recognizer overflows it).
REQUESTS='^HDP_(REQUEST_BOW|REQUEST_CLOUD|STATUS_REQUEST)$'
BIG_BUF="$URL&recv_buf_size=4194304"
T=$(mktemp -d)
pids=()
cleanup() { for p in "${pids[@]}"; do kill "$p" 2>/dev/null; done; wait 2>/dev/null; rm -rf "$T"; }
trap cleanup EXIT
TEACHES=${TEACHES:-40}
"$B/runtime/hdp-keys" init "$T/cell" >/dev/null || { echo "FAIL lcm_replay_live: hdp-keys failed"; exit 1; }
export HDP_KEY=$T/cell/teacher.key # the teacher's, for power_teacher and hdp-teacher
REC_KEY=(--key "$T/cell/recognizer.key")

status() { "$B/runtime/hdp-teacher" --lcm-url "$URL" status 2>/dev/null; }
wait_ready() { for _ in $(seq 100); do status >/dev/null && return 0; sleep 0.1; done; return 1; }
change_of() { status | sed -n 's/.*change \([0-9]*\), snapshot.*/\1/p'; }
stop() { kill -TERM "$1"; wait "$1"; }
newest_snap() { ls "$1"/snap-*.hdps | sort | tail -n1; }

# the live session, recorded
"$B/runtime/hdp-recognizer" --lcm-url "$URL" --model-dir "$T/live" "${REC_KEY[@]}" 2>"$T/live.log" & live=$!; pids+=($live)
wait_ready || { echo "FAIL lcm_replay_live: the recognizer did not answer"; exit 1; }
lcm-logger -q -f --lcm-url="$URL" "$T/session.lcm" >/dev/null & logger=$!; pids+=($logger)
sleep 0.5
kill -0 "$logger" 2>/dev/null || { echo "FAIL lcm_replay_live: lcm-logger did not start"; exit 1; }
"$B/tests/field/power_teacher" "$URL" 77 1 "$TEACHES" > "$T/acks" || { echo "FAIL lcm_replay_live: teacher failed"; exit 1; }
echo "5:2 17:1 40:3" > "$T/view.bow"
"$B/runtime/hdp-teacher" --lcm-url "$URL" correct L3 "$T/view.bow" >/dev/null ||
    { echo "FAIL lcm_replay_live: the correction was refused"; exit 1; }
live_change=$(change_of)
sleep 0.5
stop "$logger"
stop "$live"
acked=$(grep -c '^ack ' "$T/acks")
echo "live session: $acked teaches acknowledged, model at change $live_change, log $(stat -c %s "$T/session.lcm") bytes"

# the log-replay tool, into a fresh model directory
"$B/runtime/hdp-recognizer" --replay-log "$T/session.lcm" --model-dir "$T/replay" "${REC_KEY[@]}" \
    2>"$T/replay.log" || { echo "FAIL lcm_replay_fresh: $(tail -n 1 "$T/replay.log")"; exit 1; }
replay_change=$(sed -n 's/.*model at change \([0-9]*\)$/\1/p' "$T/replay.log")
a=$(newest_snap "$T/live") b=$(newest_snap "$T/replay")
echo "replayed: model at change $replay_change; snapshots $(basename "$a") $(stat -c %s "$a") bytes, $(basename "$b") $(stat -c %s "$b") bytes"
if [ "$acked" -ge "$TEACHES" ] && [ -n "$live_change" ] && [ "$replay_change" = "$live_change" ] && cmp -s "$a" "$b"; then
    echo "PASS lcm_replay_gives_a_byte_equal_snapshot ($acked teaches, change $live_change)"
else
    echo "FAIL lcm_replay_gives_a_byte_equal_snapshot: acked $acked, live change $live_change, replay $replay_change, $(cmp "$a" "$b" 2>&1)"
fi
# the log played back on the group: the live recognizer, restarted on its
# model (its senders' counters are in its journal), refuses every message
"$B/runtime/hdp-recognizer" --lcm-url "$BIG_BUF" --model-dir "$T/live" "${REC_KEY[@]}" 2>"$T/again.log" & again=$!; pids+=($again)
wait_ready
lcm-logplayer -e "$REQUESTS" --lcm-url="$URL" "$T/session.lcm" >/dev/null
sleep 0.5
after=$(change_of)
stop "$again"
replayed=$(sed -n 's/.*, replayed \([0-9]*\),.*/\1/p' "$T/again.log" | tail -n 1)
if [ "$after" = "$live_change" ] && [ "${replayed:-0}" -ge "$TEACHES" ]; then
    echo "PASS lcm_replay_on_the_group_is_refused_as_replays ($replayed refused)"
else
    echo "FAIL lcm_replay_on_the_group_is_refused_as_replays: change $live_change became $after, $replayed refused as replays"
fi
