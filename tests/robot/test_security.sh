#!/usr/bin/env bash
# Forged messages move nothing and change nothing: the security bench's two
# runs (bench/security/run, its own network namespace and cell), small, with
# a cup on the table where the attacker's forged object lists and "clear
# cup" tasks point, and forged, replayed and tampered CAN frames on the
# local bus. Asserts behaviour, not the bench's timing figures.
set -u
B=${BUILD:-build}
out=$(mktemp -d /tmp/hdp-sec-test.XXXXXX)
if ! SEC_OUT=$out SEC_TEACH=20 SEC_FORGED=1200 BUILD=$B bench/security/run >"$out/run.log" 2>&1; then
    echo "FAIL security_bench_runs: bench/security/run failed: $(tail -n 3 "$out/run.log" | tr '\n' ' ')"
    exit 1
fi
python3 - "$out/security.json" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
def check(name, ok, why):
    print(("PASS %s" % name) if ok else ("FAIL %s: %s" % (name, why)))
    return ok
ok = check("forged_messages_of_every_kind_were_sent",
           r["forged_lcm_sent"] >= 1000 and all(sum(v.values()) > 0 for v in r["by_kind"].values()),
           "sent %d, by kind %s" % (r["forged_lcm_sent"], r["by_kind"]))
ok &= check("every_forged_message_was_refused_by_its_receiver", r["forged_lcm_accepted"] == 0,
            "%d not refused: %s" % (r["forged_lcm_accepted"], r["by_receiver"]))
ok &= check("a_forged_task_moves_nothing",
            r["arm_moved_by_attacker"] == 0 and r["objects_moved_by_attacker"] == 0,
            "arm %d, objects %d" % (r["arm_moved_by_attacker"], r["objects_moved_by_attacker"]))
ok &= check("a_forged_teach_changes_nothing",
            r["model_changed_by_attacker"] == 0 and r["acked_teaches_lost"] == 0 and r["teaches_acked"] == 20,
            "model changed %d, lost %d, acked %d" % (r["model_changed_by_attacker"], r["acked_teaches_lost"],
                                                    r["teaches_acked"]))
ok &= check("every_forged_can_frame_was_refused_by_both_sides",
            r.get("forged_can_sent", 0) >= 1000 and r.get("forged_can_accepted", -1) == 0,
            "sent %s, accepted %s" % (r.get("forged_can_sent"), r.get("forged_can_accepted")))
sys.exit(0 if ok else 1)
PY
rc=$?
[ "$rc" -eq 0 ] && rm -rf "$out" || echo "# kept $out"
exit "$rc"
