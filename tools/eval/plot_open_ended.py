#!/usr/bin/env python3
"""The open-ended figures of the paper from hdp-eval-open-ended's TSVs:
learned categories vs iterations, global accuracy vs learned categories,
stored views per category (experiment 1, categories in introduction order).
usage: plot_open_ended.py DIR   (reads DIR/open_ended_*.tsv, writes DIR/*.png)"""
import csv
import os
import sys
from collections import defaultdict

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

COLOURS = {"local_hdp": "C3", "local_lda": "C0", "hdp": "C2", "lda": "C1", "bow": "C4"}


def rows(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f, delimiter="\t"))


def traces(directory):
    out = defaultdict(lambda: defaultdict(list))  # method -> experiment -> rows
    for r in rows(os.path.join(directory, "open_ended_trace.tsv")):
        out[r["method"]][r["experiment"]].append(r)
    return out


def plot_curves(tr, directory, x_key, y_key, xlabel, ylabel, name):
    fig, ax = plt.subplots(figsize=(6, 4))
    for method, exps in tr.items():
        for i, (_, rs) in enumerate(sorted(exps.items())):
            ax.plot([float(r[x_key]) for r in rs], [float(r[y_key]) for r in rs], color=COLOURS.get(method, "k"),
                    alpha=0.6, linewidth=0.8, label=method if i == 0 else None)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.legend()
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(os.path.join(directory, name), dpi=120)
    plt.close(fig)


def plot_stored(directory):
    per = defaultdict(dict)  # method -> category -> views stored, experiment 1
    order = []
    for r in rows(os.path.join(directory, "open_ended_categories.tsv")):
        if r["experiment"] != "1":
            continue
        per[r["method"]][r["category"]] = int(r["views_taught"])
        if r["category"] not in order:
            order.append(r["category"])
    fig, ax = plt.subplots(figsize=(max(6, 0.35 * len(order)), 4))
    width = 0.8 / max(1, len(per))
    for k, (method, cats) in enumerate(per.items()):
        xs = [i + k * width for i, c in enumerate(order) if c in cats]
        ax.bar(xs, [cats[c] for c in order if c in cats], width, color=COLOURS.get(method, "k"), label=method)
    ax.set_xticks([i + 0.4 - width / 2 for i in range(len(order))])
    ax.set_xticklabels(order, rotation=70, fontsize=7)
    ax.set_ylabel("views taught incl. corrections (experiment 1)")
    ax.legend()
    fig.tight_layout()
    fig.savefig(os.path.join(directory, "stored_views_per_category.png"), dpi=120)
    plt.close(fig)


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    d = sys.argv[1]
    tr = traces(d)
    plot_curves(tr, d, "iteration", "learned", "question/correction iterations", "learned categories",
                "learned_vs_iterations.png")
    plot_curves(tr, d, "learned", "gca", "learned categories", "global classification accuracy",
                "accuracy_vs_learned.png")
    plot_stored(d)
    print("plots:", ", ".join(os.path.join(d, n) for n in
                               ("learned_vs_iterations.png", "accuracy_vs_learned.png", "stored_views_per_category.png")))


if __name__ == "__main__":
    main()
