#!/usr/bin/env python3
"""Every budget of the benchmarks in one table, from bench/out/*.json: its
figure, its limit, and whether it is met. `make bench` prints it last and
fails when a budget is missed or its benchmark wrote no figure.

    bench/budgets.py [OUT_DIR]      (default bench/out)
"""
import json
import os
import sys

# file, key, comparison, limit, unit, what it is
BUDGETS = [
    ("core.json", "ask_p99_us", "<=", 100, "us", "ask for the best category, V 90, one core"),
    ("core.json", "ask_full_p99_us", "<=", 100, "us", "the same, every category's stored views full"),
    ("core.json", "ask_p99_us_v2000", "<=", 500, "us", "the same at V 2000"),
    ("core.json", "ask_agree_exhaustive", "==", 1, "", "the pruned ask's best is the exhaustive ask's"),
    ("core.json", "teach_p99_us", "<=", 1000, "us", "teach one view"),
    ("core.json", "heap_calls_inference", "==", 0, "calls", "heap calls while teaching and asking"),
    ("features.json", "bow_p99_ms", "<=", 5, "ms", "cloud -> bag of words, CPU"),
    ("features.json", "dataset_build_s", "<=", 600, "s", "the default dataset, built"),
    ("runtime.json", "ask_rtt_p99_ms", "<=", 0.25, "ms", "ask over LCM, round trip, wall"),
    ("runtime.json", "asks_per_s", ">=", 10000, "asks/s", "asks answered over LCM, 8 in flight, wall"),
    ("reliability.json", "acked_teaches_lost", "==", 0, "teaches", "acknowledged, lost across kills"),
    ("reliability.json", "acked_teaches_doubled", "==", 0, "teaches", "acknowledged, applied twice"),
    ("reliability.json", "unsafe_motion_events", "==", 0, "events", "motion during faults"),
    ("reliability.json", "fuzz_crashes", "==", 0, "crashes", "fuzzed message decoders"),
    ("perception.json", "perception_p99_ms", "<=", 50, "ms", "cloud published -> labelled objects, wall"),
    ("perception.json", "render_p99_ms", "<=", 50, "ms", "sim camera 640 x 480, wall"),
    ("perception.json", "segment_found_rate", "==", 1, "", "placed objects found, one segment each"),
    ("control.json", "demo_success_rate", "==", 1, "", "scenes whose task succeeded"),
    ("control.json", "objects_wrongly_moved", "==", 0, "objects", "moved without being the target"),
    ("control.json", "asks_wrong_rate", "<=", 0.05, "", "new objects named wrong"),
    ("control.json", "loop_jitter_p99_us", "<=", 100, "us", "500 Hz loop wake-up lateness"),
    ("control.json", "missed_cycles_own", "==", 0, "cycles", "missed with the loop on its CPU"),
    ("control.json", "perception_p99_ms", "<=", 50, "ms", "in the loop: cloud published -> answer, wall"),
    ("control.json", "render_p99_ms", "<=", 50, "ms", "in the loop: sim camera, wall"),
    ("security.json", "forged_lcm_accepted", "==", 0, "messages", "forged LCM messages acted on"),
    ("security.json", "forged_can_accepted", "==", 0, "frames", "forged CAN frames acted on"),
    ("security.json", "arm_moved_by_attacker", "==", 0, "", "the arm moved by forged messages"),
    ("security.json", "objects_moved_by_attacker", "==", 0, "objects", "objects moved by forged sim commands"),
    ("security.json", "model_changed_by_attacker", "==", 0, "", "model unlike the same run without the attacker"),
    ("security.json", "acked_teaches_lost", "==", 0, "teaches", "acknowledged, lost under attack"),
    ("security.json", "auth_over_plain_p99", "<=", 1.10, "", "sealed ask p99 over unsealed, same run"),
    ("security.json", "auth_ask_rtt_p99_ms_under_flood", "<=", 5, "ms", "sealed ask, 10 000 forged/s"),
    ("security.json", "loop_jitter_p99_us", "<=", 100, "us", "500 Hz loop under attack"),
    ("fleet.json", "fleet_accuracy_shortfall", "<=", 0.01, "", "one robot taught all minus the worst of 3 sharing"),
    ("fleet.json", "share_latency_p99_ms_lcm", "<=", 1000, "ms", "teach acked on A -> B names it, one cell, wall"),
    ("fleet.json", "share_latency_p99_ms_mqtt", "<=", 1000, "ms", "the same, other site via the broker, wall"),
    ("fleet.json", "categories_lost", "==", 0, "labels", "missing or short after 20 kills"),
    ("fleet.json", "categories_doubled", "==", 0, "labels", "twice, with extra views, or back after 20 kills"),
    ("fleet.json", "bytes_per_category", "<=", 131072, "bytes", "a sealed category state at the defaults"),
    ("fleet.json", "forged_category_accepted", "==", 0, "states", "states from outside the fleet taken"),
    ("fleet_merge.json", "merge_gain_over_alone_best", ">=", 0, "", "merged category's accuracy minus the better alone"),
]


def verdict(value, op, limit):
    if not isinstance(value, (int, float)) or isinstance(value, bool):
        return "no figure"
    met = value <= limit if op == "<=" else value >= limit if op == ">=" else value == limit
    return "met" if met else "MISSED"


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else "bench/out"
    cache, missed = {}, 0
    print("| benchmark file | key | figure | budget | verdict | what |")
    print("|---|---|---|---|---|---|")
    for name, key, op, limit, unit, what in BUDGETS:
        if name not in cache:
            path = os.path.join(out, name)
            cache[name] = json.load(open(path)) if os.path.exists(path) else None
        value = cache[name].get(key) if cache[name] is not None else None
        v = verdict(value, op, limit)
        missed += v != "met"
        shown = "%g" % value if v != "no figure" else ("not run" if cache[name] is None else "absent")
        print("| %s | %s | %s | %s %g %s | %s | %s |" % (name, key, shown, op, limit, unit, v, what))
    print("budgets: %s" % ("every one met" if not missed else "%d of %d missed or without a figure"
                            % (missed, len(BUDGETS))))
    return 1 if missed else 0


if __name__ == "__main__":
    sys.exit(main())
