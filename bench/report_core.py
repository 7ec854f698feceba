"""Merges the core benchmark's parts into bench/out/core.json, prints a table
and exits non-zero when a budget is missed.

    report_core.py PARTS_DIR JSON_OUT
"""
import json
import os
import sys

BUDGETS = [  # key, limit, unit (V=90 unless named): the goals of issue 29
    ("ask_p99_us", 100.0, "us"),
    ("ask_full_p99_us", 100.0, "us"),
    ("ask_p99_us_v2000", 500.0, "us"),
    ("teach_p99_us", 1000.0, "us"),
    ("heap_calls_inference", 0, "calls"),
]
AGREE_GOAL = 1.0  # ask_agree_exhaustive: the pruned ask's best is the exhaustive one's


def load(parts, name):
    return json.load(open(os.path.join(parts, name)))


def main():
    parts, out_path = sys.argv[1], sys.argv[2]
    v90, v2000, peer = load(parts, "ours_90.json"), load(parts, "ours_2000.json"), load(parts, "peer_90.json")
    offline = [load(parts, name)["local_hdp"] for name in ("offline_views.json", "offline_metric.json")]
    agree_views = sum(o["ask_agree_views"] for o in offline)
    agree = sum(o["ask_agree_exhaustive"] * o["ask_agree_views"] for o in offline) / agree_views
    out = {
        "ask_p50_us": v90["ask_p50_us"], "ask_p99_us": v90["ask_p99_us"],
        "ask_full_p50_us": v90["ask_full_p50_us"], "ask_full_p99_us": v90["ask_full_p99_us"],
        "stored_views": v90["stored_views"], "accuracy_full": v90["accuracy_full"],
        "teach_p50_us": v90["teach_p50_us"], "teach_p99_us": v90["teach_p99_us"],
        "ask_p50_us_v2000": v2000["ask_p50_us"], "ask_p99_us_v2000": v2000["ask_p99_us"],
        "teach_p50_us_v2000": v2000["teach_p50_us"], "teach_p99_us_v2000": v2000["teach_p99_us"],
        "arena_bytes": v90["arena_bytes"], "arena_bytes_v2000": v2000["arena_bytes"],
        "heap_calls_inference": v90["heap_calls_inference"] + v2000["heap_calls_inference"],
        "peer_ask_p50_us": peer["peer_ask_p50_us"], "peer_teach_p50_us": peer["peer_teach_p50_us"],
        "peer_ask_ratio": peer["peer_ask_p50_us"] / v90["ask_p50_us"],
        "peer_teach_ratio": peer["peer_teach_p50_us"] / v90["teach_p50_us"],
        "accuracy": v90["accuracy"], "accuracy_v2000": v2000["accuracy"], "peer_accuracy": peer["peer_accuracy"],
        "categories": v90["categories"], "views_taught": v90["views_taught"], "views_asked": v90["views_asked"],
        "topics_used_mean": v90["topics_used_mean"],
        "ask_agree_exhaustive": agree, "ask_agree_views": agree_views,
        "ask_agree_exhaustive_bench": min(v90["ask_agree_exhaustive_bench"], v2000["ask_agree_exhaustive_bench"]),
        "ask_speedup": v90["ask_speedup"], "ask_speedup_v2000": v2000["ask_speedup"],
        "ask_full_speedup": v90["ask_full_speedup"],
        "ask_exhaustive_p50_us": v90["ask_exhaustive_p50_us"], "ask_exhaustive_p99_us": v90["ask_exhaustive_p99_us"],
        "ask_full_exhaustive_p50_us": v90["ask_full_exhaustive_p50_us"],
        "ask_top16_p50_us": v90["ask_top16_p50_us"], "ask_top16_p99_us": v90["ask_top16_p99_us"],
        "ask_full_top16_p99_us": v90["ask_full_top16_p99_us"],
        "open_set_full_p50_us": v90["open_set_full_p50_us"], "open_set_full_p99_us": v90["open_set_full_p99_us"],
        "ask_top2_open_set_full_p99_us": v90["ask_top2_open_set_full_p99_us"],
    }
    json.dump(out, open(out_path, "w"), indent=1)
    print("core benchmark: %d categories x 7 views taught, %d held-out views asked, K=100 T=10, one core"
          % (out["categories"], out["views_asked"]))
    print("%-34s %14s %14s" % ("", "V=90", "V=2000"))
    for name, key in [("ask, all categories, p50 (us)", "ask_p50_us"), ("ask p99 (us)", "ask_p99_us"),
                      ("teach one view, p50 (us)", "teach_p50_us"), ("teach p99 (us)", "teach_p99_us"),
                      ("arena (bytes)", "arena_bytes"), ("accuracy, held-out views", "accuracy")]:
        print("%-34s %14.4g %14.4g" % (name, out[key], out[key + "_v2000"]))
    print("%-34s %14d" % ("heap calls during inference", out["heap_calls_inference"]))
    print("every ring full (%d stored views a category): ask p50 %.0f us, p99 %.0f us, accuracy %.4f (V=90)"
          % (out["stored_views"], out["ask_full_p50_us"], out["ask_full_p99_us"], out["accuracy_full"]))
    print("shipped ask (the best category, pruned) against the exhaustive ask (every score), same run:")
    print("  p50 %.1f us against %.1f us: ask_speedup %.2f (V=2000: %.2f; every ring full: %.2f)"
          % (out["ask_p50_us"], out["ask_exhaustive_p50_us"], out["ask_speedup"], out["ask_speedup_v2000"],
             out["ask_full_speedup"]))
    print("  the same best: ask_agree_exhaustive %.4f over %d views of the offline runs (default and metric"
          " views), %.4f over the bench's" % (out["ask_agree_exhaustive"], out["ask_agree_views"],
                                              out["ask_agree_exhaustive_bench"]))
    print("  the runtime's 16 ranked (exact top 16): p50 %.0f us, p99 %.0f us; every ring full p99 %.0f us"
          % (out["ask_top16_p50_us"], out["ask_top16_p99_us"], out["ask_full_top16_p99_us"]))
    print("  the open-set reading (hdp_open_set after a top-2 ask, every ring full): p50 %.0f us, p99 %.0f us;"
          " with the ask p99 %.0f us (not in the ask budget: the recognizer's, after the answer)"
          % (out["open_set_full_p50_us"], out["open_set_full_p99_us"], out["ask_top2_open_set_full_p99_us"]))
    print("gensim Local-HDP peer, same V=90 views, same run:")
    print("  ask p50 %.0f us (%.1fx ours), teach p50 %.0f us (%.1fx ours), accuracy %.4f (ours %.4f)"
          % (out["peer_ask_p50_us"], out["peer_ask_ratio"], out["peer_teach_p50_us"], out["peer_teach_ratio"],
             out["peer_accuracy"], out["accuracy"]))
    missed = [(k, out[k], lim, unit) for k, lim, unit in BUDGETS if out[k] > lim]
    for k, val, lim, unit in missed:
        print("BUDGET MISSED: %s = %g %s > %g" % (k, val, unit, lim))
    if out["accuracy"] < out["peer_accuracy"]:  # the goal of issue 13: at least the lab's peer
        missed.append(("accuracy", out["accuracy"], out["peer_accuracy"], ""))
        print("GOAL MISSED: accuracy %.4f < peer_accuracy %.4f" % (out["accuracy"], out["peer_accuracy"]))
    for key in ("ask_agree_exhaustive", "ask_agree_exhaustive_bench"):
        if out[key] < AGREE_GOAL:
            missed.append((key, out[key], AGREE_GOAL, ""))
            print("GOAL MISSED: %s %.4f < %g" % (key, out[key], AGREE_GOAL))
    print("budgets: %s" % ("all met" if not missed else "%d missed" % len(missed)))
    return 1 if missed else 0


if __name__ == "__main__":
    sys.exit(main())
