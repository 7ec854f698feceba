#!/usr/bin/env bash
# The fleet between two sites over a real MQTT broker (issue 31, part 3):
# Debian's mosquitto with TLS, a password per robot and an ACL
# (tools/fleet/broker), one hdp-fleet-bridge per site, each site's
# recognizer on an LCM group of its own, so that only the broker joins them.
# Checks: a category taught at site A reaches site B; mosquitto_sub sees it
# retained at fleet/<fleet>/category/<label>; a forget reaches B as a forget
# and the retained copy does not bring it back to a recognizer that starts
# empty (a late joiner gets every state, tombstones included); a state sealed
# by a principal outside the fleet, put on the broker with a robot's broker
# credentials, is refused; a wrong broker password is refused by the broker.
# Runs itself in a private network namespace; ends what it started by pid.
set -u
build=${1:-build}
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
command -v mosquitto >/dev/null || [ -x /usr/sbin/mosquitto ] ||
    { echo "SKIP fleet_mqtt: mosquitto is not installed (make deps: tools/apt/fleet.txt)"; exit 0; }
. "$root/tests/netns.sh"
in_private_netns fleet_mqtt "$0" "$build"
PATH=$PATH:/usr/sbin
bin=$build/runtime
dir=$(mktemp -d /tmp/hdp-fleet-mqtt-XXXXXX)
pids=()
failed=0
cleanup() {
    for p in "${pids[@]}"; do kill "$p" 2>/dev/null; done
    for p in "${pids[@]}"; do wait "$p" 2>/dev/null; done
    "$root/tools/fleet/broker" stop "$dir/broker"
}
trap cleanup EXIT
check() { # NAME CONDITION-RESULT(0 pass) WHY
    if [ "$2" -eq 0 ]; then echo "PASS $1"; else echo "FAIL $1: $3"; failed=1; fi
}

port=18883
U=udpm://239.255.76.67
"$bin/hdp-keys" init "$dir/cell" >/dev/null
"$bin/hdp-keys" add "$dir/cell" recognizer-b result,share
"$bin/hdp-keys" add "$dir/cell" bridge ask
"$bin/hdp-keys" add "$dir/cell" no-share result
"$bin/hdp-keys" init "$dir/stranger" >/dev/null # another cell: its recognizer is no principal of this fleet
"$root/tools/fleet/broker" start "$dir/broker" $port f1 robot-a robot-b watcher || { echo "FAIL fleet_mqtt_broker: mosquitto did not start"; exit 1; }
echo "PASS fleet_mqtt_broker_tls"

site() { # NAME KEY REQUEST-PORT FLEET-PORT MODEL
    cat >"$dir/$1.ini" <<INI
[recognizer]
model_dir = $5
lcm_url = $U:$3?ttl=0&recv_buf_size=2097152
[fleet]
name = f1
lcm_url = $U:$4?ttl=0&recv_buf_size=2097152
batch_ms = 20
INI
    "$bin/hdp-recognizer" --config "$dir/$1.ini" --key "$dir/cell/$2.key" >>"$dir/$1.log" 2>&1 &
    pids+=($!)
    eval "pid_$1=$!"
}
bridge() { # NAME LOCAL-PRINCIPAL MQTT-USER FLEET-PORT
    "$bin/hdp-fleet-bridge" --key "$dir/cell/bridge.key" --fleet f1 --broker 127.0.0.1:$port \
        --cafile "$dir/broker/ca.crt" --mqtt-user "$3" --mqtt-password-file "$dir/broker/$3.pass" \
        --local "$2" --lcm-url "$U:$4?ttl=0&recv_buf_size=2097152" >>"$dir/bridge-$1.log" 2>&1 &
    pids+=($!)
    eval "bpid_$1=$!"
}
TA="$bin/hdp-teacher --key $dir/cell/teacher.key --lcm-url $U:7701?ttl=0"
TB="$bin/hdp-teacher --key $dir/cell/teacher.key --lcm-url $U:7702?ttl=0"
knows() { # TEACHER-CMD LABEL STATE: waits up to 5 s for the list to show it
    for _ in $(seq 50); do
        $1 list 2>/dev/null | grep -Eq "^  $2 +$3" && return 0
        sleep 0.1
    done
    return 1
}

site a recognizer 7701 7700 "$dir/model-a"
site b recognizer-b 7702 7800 "$dir/model-b"
bridge a recognizer robot-a 7700
bridge b recognizer-b robot-b 7800
sleep 0.5
printf '1:3 5:2 7:4 9:1\n' >"$dir/v1"; printf '1:2 5:3 7:3 11:1\n' >"$dir/v2"; printf '40:3 41:2 45:4\n' >"$dir/v3"
$TA teach cup "$dir/v1" >/dev/null && $TA teach cup "$dir/v2" >/dev/null && $TA teach box "$dir/v3" >/dev/null
knows "$TB" cup taught; check fleet_mqtt_taught_at_a_known_at_b $? "site B never listed cup: $($TB list 2>&1 | tr '\n' '|')"
knows "$TB" box taught # taught last: the ask below is about it
got=$($TB ask "$dir/v3" 2>/dev/null | head -1)
[ "$got" = box ]; check fleet_mqtt_b_names_a_view_right $? "site B named box's view '$got'"

W="mosquitto_sub -h 127.0.0.1 -p $port --cafile $dir/broker/ca.crt -u watcher -P $(cat "$dir/broker/watcher.pass")"
topics=$(timeout 5 $W -t 'fleet/f1/category/#' -F '%t %l %r' -W 2 2>/dev/null | sort)
echo "$topics" | grep -q '^fleet/f1/category/cup [0-9]* 1$' && echo "$topics" | grep -q '^fleet/f1/category/box [0-9]* 1$'
check fleet_mqtt_sub_sees_retained_topics $? "mosquitto_sub saw: $(echo "$topics" | tr '\n' '|')"

$TA forget box >/dev/null
knows "$TB" box forgotten; check fleet_mqtt_forget_reaches_b_as_a_forget $? "$($TB list 2>&1 | tr '\n' '|')"
! $TB list 2>/dev/null | grep -Eq '^  box +taught'; check fleet_mqtt_b_no_longer_knows_box $? "box still known at B"

# A late joiner: site B's recognizer killed, its model directory gone, started again:
# every retained state comes back through the bridge's sync answer, the tombstone too.
kill -9 "$pid_b"; wait "$pid_b" 2>/dev/null
rm -rf "$dir/model-b"
site b recognizer-b 7702 7800 "$dir/model-b"
knows "$TB" cup taught; check fleet_mqtt_late_joiner_gets_every_category $? "$($TB list 2>&1 | tr '\n' '|')"
sleep 0.3
! $TB list 2>/dev/null | grep -Eq '^  box +taught'; check fleet_mqtt_retained_copy_does_not_undo_a_forget $? "$($TB list 2>&1 | tr '\n' '|')"

# Forgeries, put on the broker with robot-a's broker credentials: the bridge must refuse them.
P="mosquitto_pub -h 127.0.0.1 -p $port --cafile $dir/broker/ca.crt -u robot-a -P $(cat "$dir/broker/robot-a.pass")"
forge() { # KEY-FILE LABEL ORIGIN: a tombstone of cup at a huge version, and a new label
    HDP_KEY=$1 python3 "$here/forge_state.py" "$build/lcmtypes/python" "$dir/forged" f1 "$2" "$3" 1000000 &&
        $P -t "fleet/f1/category/$2" -f "$dir/forged" -r
}
forge "$dir/stranger/recognizer.key" cup 1
forge "$dir/cell/no-share.key" cup 1
sleep 1
knows "$TB" cup taught; check fleet_mqtt_forged_states_refused $? "a forged tombstone of cup was taken: $($TB list 2>&1 | tr '\n' '|')"
knows "$TA" cup taught; check fleet_mqtt_forged_states_refused_at_a $? "$($TA list 2>&1 | tr '\n' '|')"
bad=$(mosquitto_pub -h 127.0.0.1 -p $port --cafile "$dir/broker/ca.crt" -u robot-a -P wrong -t fleet/f1/category/x -m x 2>&1)
rc=$?
[ $rc -ne 0 ]; check fleet_mqtt_wrong_password_refused_by_broker $? "mosquitto_pub with a wrong password: rc $rc '$bad'"
plain=$(timeout 3 mosquitto_pub -h 127.0.0.1 -p $port -u robot-a -P "$(cat "$dir/broker/robot-a.pass")" -t fleet/f1/category/x -m x 2>&1)
rc=$?
[ $rc -ne 0 ]; check fleet_mqtt_plain_tcp_refused $? "a client without TLS: rc $rc '$plain'"

kill "$bpid_a" "$bpid_b"; wait "$bpid_a" "$bpid_b" 2>/dev/null
grep -h "refused" "$dir"/bridge-*.log | sed 's/^/# /'
[ "$(grep -Eh -o "[0-9]+ refused" "$dir/bridge-a.log" "$dir/bridge-b.log" | tr '\n' ' ')" = "2 refused 2 refused " ]
check fleet_mqtt_bridges_refused_both_forgeries $? "each bridge should have refused the 2 forged states"
cleanup # the broker ends by the pid in $dir, so before $dir goes
if [ "$failed" -eq 0 ]; then rm -rf "$dir"; else echo "# kept $dir"; fi
exit 0
