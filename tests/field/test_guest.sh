#!/usr/bin/env bash
# SocketCAN for real, in the test guest (tools/guest/guest: Debian's kernel
# under QEMU, vcan0 up). One boot runs:
#   * build/tests/robot/test_can, whose socketcan_transport_on_vcan0 is a SKIP
#     on this host's kernel (no PF_CAN): in the guest it must PASS;
#   * a short pick, the controller's loop and the sim's drives over vcan0
#     (tests/field/can_field pick), captured by candump and decoded by the
#     project's codec (hdp-can decode): every frame sent is in the capture,
#     none refused, a SYNC and a STATE per node every cycle, a COMMAND per
#     node every cycle once the controller has the drives' state;
#   * frames sent with cansend, judged by the sim's drive nodes: accepted,
#     or refused with the reason.
# Then the power cuts, a few of them (tests/field/power_cuts.py, TEST_POWER_CUTS, default 3; make
# bench-power runs 20 and more). SKIP only when the guest cannot be made or
# booted (no kernel package, no QEMU): the reason is printed.
set -u
cd "$(dirname "$0")/../.."
B=${BUILD:-build}
export BUILD=$B
mkdir -p "$B/field"
job=$(mktemp)
trap 'rm -f "$job"' EXIT
cat > "$job" <<'JOB'
echo "== test_can"
build/tests/robot/test_can | sed 's/^/test_can: /'
echo "== pick"
candump -L -r 8388608 vcan0 > /tmp/pick.log &   # a big socket buffer: TCG is slow to drain it
D=$!
sleep 0.3
build/tests/field/can_field pick vcan0
sleep 0.5
kill $D
build/runtime/hdp-can decode < /tmp/pick.log > /tmp/pick.dec
echo "capture $(tail -n1 /tmp/pick.dec)"
for k in sync command state heartbeat emcy; do echo "capture-kind $k $(grep -c "^ok $k " /tmp/pick.dec)"; done
echo "== cansend"
build/tests/field/can_field drives vcan0 9 20 > /tmp/drives.out &
P=$!
n=0; until grep -q drives-ready /tmp/drives.out; do n=$((n+1)); [ $n -gt 100 ] && break; sleep 0.1; done
C=$(build/runtime/hdp-can seal 202#40420F00000300)     # node 2: 1 rad, enable + fault reset, seq 0
S=$(build/runtime/hdp-can seal 080#00)                 # SYNC 0
F=$(build/runtime/hdp-can seal 202#00127A00000301)     # 8 rad: beyond the joints' 7
case $C in *00) X=${C%??}01 ;; *) X=${C%??}00 ;; esac # the CRC byte changed
for f in $C $S $C $X 202#40420F0000 7FF#00 12345678#00 $F $(build/runtime/hdp-can seal 080#01); do
    cansend vcan0 $f; sleep 0.05
done
wait $P
sed 's/^/drives: /' /tmp/drives.out
JOB
log=$B/field/guest-can.log
tools/guest/guest run --timeout 900 "$job" > "$log" 2> "$B/field/guest-can.err"
rc=$?
if [ $rc -eq 124 ]; then
    echo "FAIL guest_boot: $(tail -n1 "$B/field/guest-can.err"); console: $(tail -n3 "$log" | tr -d '\r' | tr '\n' ';')"
    exit 1
elif [ $rc -eq 125 ]; then
    echo "SKIP guest_socketcan: $(tail -n1 "$B/field/guest-can.err")"
    exit 0
fi
fail=0
verdict() { # name condition-status why
    if [ "$2" -eq 0 ]; then echo "PASS $1"; else echo "FAIL $1: $3"; fail=1; fi
}
tr -d '\r' < "$log" > "$log.txt"
# test_can in the guest: every test passes there, the SocketCAN one included
sed -n 's/^test_can: \(PASS\|FAIL\|SKIP\) /\1 guest_test_can./p' "$log.txt"
grep -q '^test_can: FAIL' "$log.txt" && fail=1
grep -q '^test_can: PASS socketcan_transport_on_vcan0$' "$log.txt"
verdict guest_socketcan_transport_on_vcan0 $? "not passed in the guest: $(grep socketcan "$log.txt" | head -n2)"
# the pick and its capture
sed -n 's/^\(PASS\|FAIL\) pick_over_socketcan/\1 guest_pick_over_socketcan/p' "$log.txt"
grep -q '^FAIL pick_over_socketcan' "$log.txt" && fail=1
read -r sent_c sent_d < <(sed -n 's/^pick-frames controller \([0-9]*\) drives \([0-9]*\)$/\1 \2/p' "$log.txt")
cycles=$(sed -n 's/^pick-steps [0-9]* cycles \([0-9]*\)$/\1/p' "$log.txt")
read -r cap_n cap_ok cap_ref < <(sed -n 's/^capture frames \([0-9]*\) ok \([0-9]*\) refused \([0-9]*\)$/\1 \2 \3/p' "$log.txt")
kind() { sed -n "s/^capture-kind $1 \([0-9]*\)$/\1/p" "$log.txt"; }
sync=$(kind sync) cmd=$(kind command) st=$(kind state)
echo "pick: $cycles cycles; sent: controller ${sent_c:-?} drives ${sent_d:-?}; candump: ${cap_n:-?} frames, ${cap_ok:-?} decoded, ${cap_ref:-?} refused; sync $sync command $cmd state $st heartbeat $(kind heartbeat) emcy $(kind emcy)"
[ -n "${sent_c:-}" ] && [ -n "${cap_n:-}" ] && [ "$cap_n" -eq $((sent_c + sent_d)) ] && [ "$cap_ref" -eq 0 ] &&
    [ "$sync" -eq "$cycles" ] && [ "$st" -eq $((7 * sync)) ] && [ $((cmd % 7)) -eq 0 ] &&
    [ "$cmd" -ge $((7 * (cycles - 5))) ] && [ $((cmd + sync + $(kind heartbeat))) -eq "$sent_c" ]
verdict guest_candump_capture_decoded_by_the_codec $? "capture $cap_n frames ($cap_ok ok, $cap_ref refused) for $((sent_c + sent_d)) sent; sync $sync command $cmd state $st heartbeat $(kind heartbeat) for $cycles cycles"
# cansend frames judged by the drives
want="accepted command 2
accepted sync 0
latched 2 1.000000
refused stale sequence counter
refused CRC-8 mismatch
refused wrong data length
refused unknown frame id
refused unknown frame id
refused value out of range
accepted sync 0"
got=$(sed -n 's/^drives: //p' "$log.txt" | grep -v drives-ready)
[ "$got" = "$want" ]
verdict guest_cansend_frames_accepted_or_refused_with_reasons $? "drives said: $(echo "$got" | tr '\n' ';')"
# power cuts: a few in make test
py=$(command -v python3)
"$py" tests/field/power_cuts.py "$B" --cuts "${TEST_POWER_CUTS:-3}" --json "$B/field/power-cuts-test.json" || fail=1
exit $fail
