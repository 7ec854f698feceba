#!/usr/bin/env python3
"""Collects the reliability figures of issue 6 into bench/out/reliability.json:
the fuzz executions per target (the long run's table when there is one, else
the short run's), and the fault-injection figures; and those of issue 15's
power cuts (make bench-power: BUILD/field/power-cuts.json). Prints the table
it wrote.
Usage: report.py BUILD OUT_JSON"""
import json
import os
import sys


def fuzz_table(build):
    for mode in ("long", "short"):
        path = os.path.join(build, "fuzz", "execs-%s.tsv" % mode)
        if os.path.exists(path):
            rows = [line.split("\t") for line in open(path).read().splitlines() if line]
            return mode, {r[0]: {"execs": int(r[1]), "seconds": int(r[2]), "crashes": int(r[3])} for r in rows}
    return None, {}


def main():
    build, out = sys.argv[1], sys.argv[2]
    mode, fuzz = fuzz_table(build)
    faults_path = os.path.join(build, "hardening", "faults.json")
    faults = json.load(open(faults_path)) if os.path.exists(faults_path) else {}
    rej = faults.get("corrupt_inputs_rejected", {})
    power_path = os.path.join(build, "field", "power-cuts.json")
    power = json.load(open(power_path)) if os.path.exists(power_path) else {}
    report = {
        "fuzz_run": mode,
        "fuzz_execs": {t: v["execs"] for t, v in fuzz.items()},
        "fuzz_seconds": {t: v["seconds"] for t, v in fuzz.items()},
        "fuzz_crashes": sum(v["crashes"] for v in fuzz.values()),
        "kills_survived": faults.get("kills_survived"),
        "kills": faults.get("kills"),
        "acked_teaches": faults.get("teaches_acked"),
        "acked_teaches_lost": faults.get("acked_teaches_lost"),
        "acked_teaches_doubled": faults.get("acked_teaches_doubled"),
        "unsafe_motion_events": faults.get("unsafe_motion_events"),
        "unsafe_motion_details": faults.get("unsafe_motion_details"),
        "corrupt_inputs_rejected": sum(rej.get("recognizer_by_reason", {}).values())
        + rej.get("sim_can_frames_rejected", 0) + rej.get("robot_lcm_decode_errors_logged", 0),
        "corrupt_inputs_rejected_detail": rej,
        "faults_injected": {"lcm": faults.get("lcm_faults_injected"), "can": faults.get("can_faults_injected")},
        "process_crashes": faults.get("crashes"),
        "power_cuts": power.get("power_cuts"),
        "power_cuts_survived": power.get("power_cuts_survived"),
        "acked_teaches_power": power.get("acked_teaches_power"),
        "acked_teaches_lost_power": power.get("acked_teaches_lost_power"),
        "acked_teaches_doubled_power": power.get("acked_teaches_doubled_power"),
    }
    os.makedirs(os.path.dirname(out), exist_ok=True)
    with open(out, "w") as f:
        json.dump(report, f, indent=1)
    print("fuzz (%s run): %s" % (mode, ", ".join("%s %d" % kv for kv in report["fuzz_execs"].items())))
    for k in ("kills_survived", "acked_teaches_lost", "acked_teaches_doubled", "unsafe_motion_events",
              "corrupt_inputs_rejected", "power_cuts_survived", "acked_teaches_lost_power",
              "acked_teaches_doubled_power"):
        print("%s: %s" % (k, report[k]))
    print("wrote %s" % out)


if __name__ == "__main__":
    main()
