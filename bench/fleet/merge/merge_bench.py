#!/usr/bin/env python3
"""The merge rule of category blobs, measured (issue 31; docs/core.md "Fleet").

Two robots are taught every class of the default data from different
instances: per class, its instances in catalogue order are dealt into three
groups (i mod 3); one group is held out, robot A is taught the views of the
next, robot B those of the third. The folds rotate the groups, so every
instance is held out once. Each robot's accuracy on the held-out views (all
classes, named right by ask's best) is measured alone, then:

  merge_accuracy    A after importing every category blob of B (each label both
                    have: merged by the core's rule, the category taught anew
                    with A's and B's stored views interleaved)
  merge_alone_best  the better of A and B alone
  replay_accuracy   the rule it was chosen over: B's stored views taught into
                    A's category as it is, oldest first (the ring then holds
                    mostly B's views)
  merge_accuracy_ba B after importing A's blobs (the other direction)

Figures are means over the folds and the report seeds. The rule was chosen
on the selection seed (--seeds 101), disjoint from the report seeds (1 2 3).
bytes_per_category: the median size of the blobs of a model taught every
view of the default data at the core's defaults (hdp_config_default) with
the default dictionary's V (bytes_per_category_vocab).

merge_gain_over_alone_best = merge_accuracy - merge_alone_best (budget >= 0).
Writes bench/out/fleet_merge.json (bench/out/fleet.json is the runtime's).
Times: CPU seconds of this process (time.process_time).
"""
import argparse
import json
import os
import re
import statistics
import subprocess
import sys
import time

import numpy as np

import localhdp


def read_bows(path):
    """[(class, instance, (ids, counts))] of a hdp-bow TSV, and its V."""
    out, vocab = [], 0
    with open(path) as f:
        vocab = int(re.search(r"\twords (\d+)", f.readline()).group(1))
        for line in f:
            if line.startswith("view_id"):
                continue
            view_id, cls, instance, _, words = line.rstrip("\n").split("\t")
            pairs = [w.split(":") for w in words.split()]
            ids = np.array([int(i) for i, _ in pairs], np.uint32)
            counts = np.array([float(c) for _, c in pairs], np.float64)
            out.append((cls, instance, (ids, counts)))
    return out, vocab


def groups_by_instance(rows):
    """{class: [instance, ...]} in catalogue order."""
    classes = {}
    for cls, instance, _ in rows:
        classes.setdefault(cls, [])
        if instance not in classes[cls]:
            classes[cls].append(instance)
    return classes


def split(rows, classes, fold):
    """(held-out views, A's views, B's views) of one fold."""
    group = {inst: i % 3 for insts in classes.values() for i, inst in enumerate(insts)}
    parts = ([], [], [])
    for cls, instance, bow in rows:
        parts[(group[instance] - fold) % 3].append((cls, bow))
    return parts


def model(vocab):
    return localhdp.Model(vocab_size=vocab, max_view_words=vocab)


def taught(vocab, views, rng):
    m = model(vocab)
    for i in rng.permutation(len(views)):
        cls, bow = views[i]
        m.teach(bow, cls)
    return m


def accuracy(m, held):
    return sum(m.ask(bow)[0] == cls for cls, bow in held) / len(held)


def merged(into, other):
    m = localhdp.Model.from_bytes(into.to_bytes())
    for label in other.labels:
        m.import_category(other.export_category(label))
    return m


def replayed(into, other):
    """into with other's stored views of each label taught into it, oldest first."""
    m = localhdp.Model.from_bytes(into.to_bytes())
    for label in other.labels:
        for view in other.stored_views(label):
            m.teach(view, label)
    return m


def bytes_per_category(rows, vocab):
    m = model(vocab)
    for cls, _, bow in rows:
        m.teach(bow, cls)
    return int(statistics.median(len(m.export_category(label)) for label in m.labels))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--input", default="data/views/bow-90.tsv")
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3])
    ap.add_argument("--out", default="bench/out/fleet_merge.json")
    ap.add_argument("--cost", help="blob_cost program: its keys (blob_bytes_v90, export_us, import_added_us, "
                    "import_merged_ms, thread CPU medians of 3) are added")
    args = ap.parse_args()
    t0 = time.process_time()
    rows, vocab = read_bows(args.input)
    classes = groups_by_instance(rows)
    runs = []
    for seed in args.seeds:
        rng = np.random.default_rng(seed)
        for fold in range(3):
            held, va, vb = split(rows, classes, fold)
            a, b = taught(vocab, va, rng), taught(vocab, vb, rng)
            run = {"seed": seed, "fold": fold, "alone_a": accuracy(a, held), "alone_b": accuracy(b, held),
                   "merge_ab": accuracy(merged(a, b), held), "merge_ba": accuracy(merged(b, a), held),
                   "replay": accuracy(replayed(a, b), held), "held_out_views": len(held)}
            runs.append(run)
            print("seed %d fold %d: A %.4f B %.4f merged A<-B %.4f B<-A %.4f replayed A<-B %.4f" % (
                seed, fold, run["alone_a"], run["alone_b"], run["merge_ab"], run["merge_ba"], run["replay"]),
                flush=True)
    median_bytes = bytes_per_category(rows, vocab)

    def mean(key):
        return round(statistics.mean(r[key] for r in runs), 4)

    out = {
        "merge_accuracy": mean("merge_ab"),
        "merge_alone_best": round(statistics.mean(max(r["alone_a"], r["alone_b"]) for r in runs), 4),
        "merge_accuracy_ba": mean("merge_ba"),
        "merge_gain_over_alone_best": None,
        "replay_accuracy": mean("replay"),
        "merge_alone_a": mean("alone_a"),
        "merge_alone_b": mean("alone_b"),
        "merge_at_least_alone_best_runs": sum(r["merge_ab"] >= max(r["alone_a"], r["alone_b"]) for r in runs),
        "merge_runs": len(runs),
        "bytes_per_category": median_bytes,
        "bytes_per_category_vocab": vocab,
        "seeds": args.seeds,
        "input": args.input,
        "cpu_seconds": round(time.process_time() - t0, 1),
        "runs": runs,
    }
    out["merge_gain_over_alone_best"] = round(out["merge_accuracy"] - out["merge_alone_best"], 4)
    if args.cost:
        out.update(json.loads(subprocess.run([args.cost], check=True, capture_output=True, text=True).stdout))
    os.makedirs(os.path.dirname(args.out) or ".", exist_ok=True)
    with open(args.out, "w") as f:
        json.dump(out, f, indent=1)
    print(json.dumps({k: v for k, v in out.items() if k != "runs"}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
