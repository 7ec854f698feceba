#!/usr/bin/env bash
# SocketCAN for real, in the test guest (tools/guest/guest: Debian's kernel
# under QEMU, vcan0 up). One boot runs:
#   * build/tests/robot/test_can, whose socketcan_transport_on_vcan0 is a SKIP
#     on this host's kernel (no PF_CAN): in the guest it must PASS;
#   * a short pick, the controller's loop and the sim's drive code over
#     vcan0 in one program, an ideal plant (tests/field/can_field pick), captured by candump and decoded by the
#     project's codec (hdp-can decode): every frame sent is in the capture,
#     none refused, a SYNC and a STATE per node every cycle, a COMMAND per
#     node every cycle once the controller has the drives' state;
#   * a pick by the real processes: build/sim/hdp_sim (MuJoCo, camera off)
#     and build/runtime/hdp_controller over vcan0, LCM on lo, the user and
#     the scene played by tests/field/guest_pick from the sim's own state:
#     the cube picked and put in the bin (the sim's state says so), the
#     capture holding every frame the controller sent (its --stats), all
#     decoded by the codec, seven STATEs per SYNC answered, and the last
#     targets in it where the sim and the drives' last STATEs put the arm;
#   * frames sent with cansend, judged by the sim's drive nodes: accepted,
#     or refused with the reason (a forged COMMAND, sealed with another key,
#     among them), and forged COMMANDs sent during the real pick, refused and
#     counted by hdp_sim's drives;
#   * the security bench's CAN attacker (bench/security/can_attacker) on
#     vcan0: 1000 forged, wrong-key, replayed and tampered frames, each
#     refused by both hdp_controller and hdp_sim.
# Every frame is CAN FD (vcan0 at mtu 72), sealed with the keys of a fresh
# cell (hdp-keys init in this test's temporary directory; the guest gets the
# controller's and the sim's key files and the keyring in /job); the captures
# are decoded with the keyring, every MAC and FV checked.
# Then the power cuts, a few of them (tests/field/power_cuts.py, TEST_POWER_CUTS, default 3; make
# bench-power runs 20 and more). SKIP only when the guest cannot be made or
# booted (no kernel package, no QEMU): the reason is printed.
set -u
cd "$(dirname "$0")/../.."
B=${BUILD:-build}
export BUILD=$B
mkdir -p "$B/field"
job=$(mktemp)
cell=$(mktemp -d)
trap 'rm -rf "$job" "$cell"' EXIT
# guest_pick plays the scene and the user: a principal of its own
"$B/runtime/hdp-keys" init "$cell/keys" && "$B/runtime/hdp-keys" add "$cell/keys" guest_pick objects,task,sim ||
    { echo "FAIL guest_cell_keys: hdp-keys init failed"; exit 1; }
# The real pick: the object, where guest_pick puts it (x y, metres), the
# controller's speed (a fraction of the arm's limits: the emulated sim runs
# many times slower than real time) and guest_pick's time limit (s).
PICK_OBJ=rubiks_cube_small PICK_X=0.5 PICK_Y=-0.1 PICK_SPEED=${TEST_PICK_SPEED:-0.3} PICK_TIMEOUT=${TEST_PICK_TIMEOUT:-600}
echo "PICK_OBJ=$PICK_OBJ PICK_AT='$PICK_X $PICK_Y' PICK_SPEED=$PICK_SPEED PICK_TIMEOUT=$PICK_TIMEOUT" > "$job"
cat >> "$job" <<'JOB'
# candump into FILE.raw from the moment it is seen capturing: a marker frame
# (7FF, no data) sent until it shows up; under emulation candump takes more
# than the 0.3 s once waited to start, and the first cycles were missing
capture() {
    candump -L -r 8388608 vcan0 > "$1.raw" &   # a big socket buffer: TCG is slow to drain it
    D=$!
    n=0
    until grep -q ' 7FF#$' "$1.raw"; do
        n=$((n+1)); [ $n -gt 600 ] && break # up to 60 s
        cansend vcan0 7FF#; sleep 0.1
    done
}
# ends candump and leaves the markers out: FILE
capture_end() {
    sleep 0.5
    kill $D; wait $D
    grep -v ' 7FF#$' "$1.raw" > "$1"
}
# CAN FD frames: vcan0 carries them at mtu 72 (CANFD_MTU)
/usr/sbin/ip link set vcan0 down && /usr/sbin/ip link set vcan0 mtu 72 && /usr/sbin/ip link set vcan0 up
echo "== test_can"; echo "at $(cut -d' ' -f1 /proc/uptime) s"
build/tests/robot/test_can | sed 's/^/test_can: /'
echo "== pick"; echo "at $(cut -d' ' -f1 /proc/uptime) s"
capture /tmp/pick.log
build/tests/field/can_field pick vcan0 /job/keyring
capture_end /tmp/pick.log
build/runtime/hdp-can decode --keyring /job/keyring < /tmp/pick.log > /tmp/pick.dec
echo "capture $(tail -n1 /tmp/pick.dec)"
for k in sync command state heartbeat emcy; do echo "capture-kind $k $(grep -c "^ok $k " /tmp/pick.dec)"; done
echo "== real pick"; echo "at $(cut -d' ' -f1 /proc/uptime) s"
# build/sim/hdp_sim (MuJoCo, camera off: nothing in the guest looks) and
# build/runtime/hdp_controller over vcan0, LCM on lo; guest_pick places the
# object and plays the scene process from the sim's state. The sim gets the
# one object (fewer bodies to step under emulation).
grep -E "^#|^$PICK_OBJ\b" build/sim/meshes/inventory.tsv > /tmp/inv.tsv
# The controller's SCHED_FIFO loop, always late under emulation, would take a
# whole CPU catching up (and the sim, answering every SYNC, falls further
# behind the more it gets): real-time threads get 3 ms in every 10 ms here.
echo 3000 > /proc/sys/kernel/sched_rt_runtime_us && echo 10000 > /proc/sys/kernel/sched_rt_period_us
capture /tmp/real.log
build/sim/hdp_sim --camera-hz 0 --size 16x12 --can socketcan:vcan0 --inventory /tmp/inv.tsv --key /job/sim.key > /tmp/sim.log 2>&1 &
S=$!
build/runtime/hdp_controller --can socketcan:vcan0 --speed $PICK_SPEED --stats /tmp/ctl.json --key /job/controller.key > /tmp/ctl.log 2>&1 &
C=$!
T0=$(date +%s)
build/tests/field/guest_pick $PICK_OBJ $PICK_AT $PICK_TIMEOUT /job/guest_pick.key
echo "real-pick-wall $(( $(date +%s) - T0 ))"
# forged COMMANDs (sealed with a key not the cell's: hdp-can's example key)
# to the real drives, each refused as a MAC mismatch and counted (the sim's
# last log line); their FV 5 s ahead, so that it is fresh when cansend, slow
# to start under emulation, sends them after the controller's newer frames
for k in 1 2 3 4 5; do
    cansend vcan0 "$(build/runtime/hdp-can seal --example --fv $(( $(date +%s) + 5 ))000000 201#000000000003)"; sleep 0.05
done
sleep 0.5
kill $C; wait $C; kill $S; wait $S
capture_end /tmp/real.log
echo "real-ctl-stats $(cat /tmp/ctl.json)"
grep -v "LCM UDP receive buffer\|multicast_setup\|^ *$\|is smaller than" /tmp/sim.log /tmp/ctl.log | sed 's/^/real-log: /'
# the capture goes out on the virtio disk, to be decoded by the host (the
# codec under emulation took a minute for it)
echo "real-capture-bytes $(wc -c < /tmp/real.log)"
cat /tmp/real.log > /dev/vda && sync
echo "== cansend"; echo "at $(cut -d' ' -f1 /proc/uptime) s"
build/tests/field/can_field drives vcan0 10 20 /job/keyring > /tmp/drives.out &
P=$!
n=0; until grep -q drives-ready /tmp/drives.out; do n=$((n+1)); [ $n -gt 600 ] && break; sleep 0.1; done # up to 60 s
K="--key /job/controller.key"
C=$(build/runtime/hdp-can seal $K 202#40420F000003)     # node 2: 1 rad, enable + fault reset
S=$(build/runtime/hdp-can seal $K 080#)                 # SYNC
G=$(build/runtime/hdp-can seal --example 202#40420F000003) # forged: another key's MAC
F=$(build/runtime/hdp-can seal $K 202#00127A000003)     # 8 rad: beyond the joints' 7
case $C in *00) X=${C%??}01 ;; *) X=${C%??}00 ;; esac  # the CRC byte changed
for f in $C $S $C $X $G 202#40420F0000030000 7FF#00 12345678#00 $F $(build/runtime/hdp-can seal $K 080#); do
    cansend vcan0 $f; sleep 0.05
done
wait $P
sed 's/^/drives: /' /tmp/drives.out
echo "== attack"; echo "at $(cut -d' ' -f1 /proc/uptime) s"
# the security bench's CAN attacker on vcan0 as a third node: 1000 forged,
# wrong-key, replayed and tampered COMMANDs and STATEs while hdp_sim and
# hdp_controller run; each side counts its refusals (the controller's
# --stats, the sim's last log line)
build/sim/hdp_sim --camera-hz 0 --size 16x12 --can socketcan:vcan0 --inventory /tmp/inv.tsv --key /job/sim.key > /tmp/sim2.log 2>&1 &
S=$!
build/runtime/hdp_controller --can socketcan:vcan0 --stats /tmp/ctl2.json --key /job/controller.key > /tmp/ctl2.log 2>&1 &
C=$!
# both sides up: a drive's STATE answers the controller's SYNC (emulation
# starts them in seconds; a fixed wait was a guess)
timeout 120 candump -n 1 vcan0,181:7FF > /dev/null
sleep 1
build/bench/security/can_attacker --bus socketcan:vcan0 --n 1000 --rate 400 --recorded-with /job > /tmp/attack.json 2> /tmp/attack.err
sleep 1
kill $C; wait $C; kill $S; wait $S
echo "attack-json $(cat /tmp/attack.json) $(cat /tmp/attack.err)"
echo "attack-ctl $(cat /tmp/ctl2.json)"
echo "attack-sim $(grep 'CAN frames accepted' /tmp/sim2.log)"
echo "== end"; echo "at $(cut -d' ' -f1 /proc/uptime) s"
JOB
log=$B/field/guest-can.log
disk=$B/field/guest-can.disk # the real pick's candump capture comes out here
rm -f "$disk" && truncate -s 512M "$disk"
tools/guest/guest run --smp 2 --timeout 1200 --disk "$disk" "$job" "$cell/keys/controller.key" "$cell/keys/sim.key" \
    "$cell/keys/guest_pick.key" "$cell/keys/keyring" > "$log" 2> "$B/field/guest-can.err"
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
# the real pick's capture, decoded here by the codec: every frame, then its
# kinds and each node's last and extreme targets and states
cap=$B/field/real-pick.candump
bytes=$(sed -n 's/^real-capture-bytes \([0-9]*\)$/\1/p' "$log.txt")
head -c "${bytes:-0}" "$disk" > "$cap"
rm -f "$disk"
"$B/runtime/hdp-can" decode --keyring "$cell/keys/keyring" < "$cap" > "$cap.dec"
echo "real-capture $(tail -n1 "$cap.dec")" >> "$log.txt"
awk -v master=16 '$1 == "ok" {
        k = $2; n = $3; pos = $5; fl = $7
        cnt[k]++
        if (k == "heartbeat" && n == master) ctlhb++
        if (k == "command") { last_c[n] = pos; if (!(n in min_c) || pos < min_c[n]) min_c[n] = pos; if (!(n in max_c) || pos > max_c[n]) max_c[n] = pos }
        if (k == "state") { last_s[n] = pos; if (n == 7 && int(fl / 8) % 2 == 1) grasped++ }
    }
    END {
        printf "real-kinds sync %d command %d state %d heartbeat %d ctl-heartbeat %d emcy %d grasped-states %d\n", cnt["sync"], cnt["command"], cnt["state"], cnt["heartbeat"], ctlhb, cnt["emcy"], grasped
        for (n = 1; n <= 7; n++) printf "real-node %d last-command %.6f last-state %.6f command-min %.6f command-max %.6f\n", n, last_c[n], last_s[n], min_c[n], max_c[n]
    }' "$cap.dec" >> "$log.txt"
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
# the guest's uptime at each part of the job: where the wall time goes
echo "guest: $(sed -n '/^== /{s/^== //;N;s/\nat / at /;p}' "$log.txt" | tr '\n' ';')"
# the real pick: hdp_sim and hdp_controller over vcan0, and its capture
sed -n 's/^\(PASS\|FAIL\) pick_by_the_real_processes/\1 guest_pick_by_hdp_sim_and_hdp_controller/p' "$log.txt"
grep -q '^PASS pick_by_the_real_processes$' "$log.txt" || fail=1
grep '^pick-\(task\|grasped\|end\|object\)\|^real-pick-wall\|^real-capture\|^real-kinds\|^real-ctl-stats' "$log.txt" | sed 's/^/real pick: /'
read -r r_n r_ok r_ref < <(sed -n 's/^real-capture frames \([0-9]*\) ok \([0-9]*\) refused \([0-9]*\)$/\1 \2 \3/p' "$log.txt")
read -r r_sync r_cmd r_st r_ctlhb r_grasp < <(sed -n 's/^real-kinds sync \([0-9]*\) command \([0-9]*\) state \([0-9]*\) heartbeat [0-9]* ctl-heartbeat \([0-9]*\) emcy [0-9]* grasped-states \([0-9]*\)$/\1 \2 \3 \4 \5/p' "$log.txt")
r_sent=$(sed -n 's/^real-ctl-stats .*"frames_sent": \([0-9]*\),.*/\1/p' "$log.txt")
# every frame the controller sent is in the capture, decoded (SYNC, a COMMAND
# per node, its heartbeat), and the drives answered SYNCs, seven STATEs each
# but the 5 forged COMMANDs, refused as MAC mismatches
r_forged=$(grep -c '^refused MAC mismatch$' "$cap.dec")
[ -n "${r_n:-}" ] && [ -n "${r_sync:-}" ] && [ -n "${r_sent:-}" ] && [ "$r_n" -gt 0 ] && [ "$r_ref" -eq 5 ] && [ "$r_forged" -eq 5 ] &&
    [ $((r_sync + r_cmd + r_ctlhb)) -eq "$r_sent" ] && [ $((r_cmd % 7)) -eq 0 ] &&
    [ "$r_st" -gt 0 ] && [ $((r_st % 7)) -eq 0 ] && [ "$r_st" -le $((7 * r_sync)) ]
verdict guest_real_pick_capture_decoded_by_the_codec $? "capture ${r_n:-?} frames (${r_ok:-?} ok, ${r_ref:-?} refused, ${r_forged:-?} of them MAC mismatches); sync ${r_sync:-?} command ${r_cmd:-?} controller heartbeat ${r_ctlhb:-?} for ${r_sent:-?} sent by the controller; state ${r_st:-?}"
# the last targets the capture holds are where the sim (its own LCM state)
# and the drives (their last STATE frames) say the arm is; the arm swung to
# the bin and back; the gripper was commanded shut and reported the grasp
awk -v grasp="${r_grasp:-0}" '
    /^pick-end q / { for (j = 1; j <= 6; j++) q[j] = $(2 + j); q[7] = $10; have = 1 }
    /^real-node / { c[$2] = $4; s[$2] = $6; lo[$2] = $8; hi[$2] = $10; nodes++ }
    END {
        ok = have && nodes == 7 && grasp > 0 && hi[1] - lo[1] > 1.0 && lo[7] < 0.03
        for (j = 1; j <= 7; j++) {
            tol = j == 7 ? 0.002 : 0.01
            d1 = c[j] - q[j]; d2 = s[j] - q[j]
            if (d1 < -tol || d1 > tol || d2 < -tol || d2 > tol) ok = 0
        }
        exit !ok
    }' "$log.txt"
verdict guest_real_pick_sim_reached_the_commanded_pose $? "$(grep '^pick-end\|^real-node' "$log.txt" | tr '\n' ';'); grasped states ${r_grasp:-?}"
# the forged COMMANDs sent to hdp_sim during the real pick: refused, counted
# in its log's last line ("sim: CAN frames accepted N refused N; MAC mismatch N")
sim_mac=$(sed -n 's/^real-log: .*sim: CAN frames accepted [0-9]* refused [0-9]*.*MAC mismatch \([0-9]*\).*/\1/p' "$log.txt")
[ "${sim_mac:-0}" -ge 5 ]
verdict guest_real_drives_refuse_forged_commands $? "sim's count: $(grep 'real-log: .*CAN frames accepted' "$log.txt")"
# cansend frames judged by the drives
want="accepted command 2
accepted sync 0
latched 2 1.000000
refused stale freshness value
refused CRC-8 mismatch
refused MAC mismatch
refused wrong data length
refused unknown frame id
refused unknown frame id
refused value out of range
accepted sync 0"
got=$(sed -n 's/^drives: //p' "$log.txt" | grep -v drives-ready)
[ "$got" = "$want" ]
verdict guest_cansend_frames_accepted_or_refused_with_reasons $? "drives said: $(echo "$got" | tr '\n' ';')"
# the attacker's frames on vcan0: every one refused by both the controller
# (STATEs forged, COMMANDs of its own direction) and the drives
a_sent=$(sed -n 's/^attack-json {"forged_can_sent": \([0-9]*\),.*/\1/p' "$log.txt")
a_ctl=$(sed -n 's/^attack-ctl .*"can_refused_total": \([0-9]*\),.*/\1/p' "$log.txt")
a_sim=$(sed -n 's/^attack-sim sim: CAN frames accepted [0-9]* refused \([0-9]*\).*/\1/p' "$log.txt")
[ "${a_sent:-0}" -ge 1000 ] && [ "${a_ctl:-0}" -ge "$a_sent" ] && [ "${a_sim:-0}" -ge "$a_sent" ]
verdict guest_can_attacker_frames_refused_by_both_sides $? "sent ${a_sent:-?}, refused by the controller ${a_ctl:-?}, by the drives ${a_sim:-?}: $(grep '^attack-' "$log.txt" | tr '\n' ';')"
# power cuts: a few in make test
py=$(command -v python3)
"$py" tests/field/power_cuts.py "$B" --cuts "${TEST_POWER_CUTS:-3}" --json "$B/field/power-cuts-test.json" || fail=1
exit $fail
