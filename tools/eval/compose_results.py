#!/usr/bin/env python3
"""docs/results.md from the outputs of tools/eval/results.sh (usage: compose_results.py OUT).
The tables are the tools' own; this script puts them beside the paper's numbers,
checks the issue's goals, and appends the hand-written reading (tools/eval/reading.md)."""
import csv
import json
import os
import sys
import time

METHODS = ["local_hdp", "gensim_local_hdp", "local_lda", "hdp", "lda", "bow", "bow_category"]
NAMES = {"local_hdp": "Local-HDP", "gensim_local_hdp": "gensim Local-HDP (the lab's peer)", "local_lda": "Local-LDA",
         "hdp": "HDP (shared topics)", "lda": "LDA (shared topics)", "bow": "BoW", "bow_category": "BoW per category"}
# The paper's Table 2 (10-class restaurant set; accuracy %, run time s) and Table 3 (Washington RGB-D, 51 classes).
PAPER_OFFLINE = {"local_hdp": (97.11, 352), "local_lda": (91.0, 348), "hdp": (90.33, 233), "lda": (88.0, 227),
                 "bow": (89.0, 195.6)}
PAPER_OPEN = {"local_hdp": {"LC": 51, "AIC": 6.85, "GCA": 85.23, "QCI": 1330.2},
              "local_lda": {"LC": 40.6, "AIC": 13.75, "GCA": 69.44, "QCI": 1411.2},
              "hdp": {"LC": 27.2, "AIC": 12.76, "GCA": 66.14}, "lda": {"LC": 9.1, "AIC": 16.74, "GCA": 51.0}}
# Variants of Local-HDP run beside the shipped one (results.sh: variant_<key>_{open,offline}).
VARIANTS = [("paper", "Local-HDP with the paper's score (`--score lda`: the LDA conversion alone)")]


def read(path, default=None):
    try:
        with open(path) as f:
            return f.read()
    except OSError:
        return default


def load_json(path):
    text = read(path)
    return json.loads(text) if text else {}


def tables(text):
    """The markdown table lines of a tool's output, and its other lines."""
    keep = [line for line in (text or "").splitlines() if line[:1] in ("|", "(", "")]
    return "\n".join(line for i, line in enumerate(keep) if line or (i and keep[i - 1])).strip()


def fmt(x, spec="%.2f"):
    return "-" if x is None else spec % x


def command(out, name):
    cmd = read(os.path.join(out, name + ".cmd"), "(not run)")
    secs = read(os.path.join(out, name + ".done"))
    return cmd.strip(), (int(secs) if secs else None)


def offline_section(out, off):
    lines = ["## Offline: cross-validation (the paper's Table 2)", ""]
    cmd, secs = command(out, "offline")
    lines += ["```sh", cmd, "```", "", "took %s s. The tool's table:" % fmt(secs, "%d"), "",
              tables(read(os.path.join(out, "offline.out"))), "",
              "Beside the paper (their 10-class restaurant set, folds by view, 10 permutations):", "",
              "| method | ours, folds by view % | ours, folds by instance % | ours, s (folds by view) | runs | "
              "paper % | paper, s |",
              "|---|---|---|---|---|---|---|"]
    for m in METHODS:
        r = off.get(m)
        p = PAPER_OFFLINE.get(m)
        paper = "%.2f | %.0f" % p if p else "- | -"
        if r:
            view, inst = r["accuracy_view_folds"], r["accuracy_instance_folds"]
            runs = "%s permutation(s) x %s fold(s)" % (r.get("permutations", "?"), r.get("folds_tested", "?"))
            lines.append("| %s | %s | %s | %.0f | %s | %s |" % (
                NAMES[m], fmt(None if view is None else 100 * view), fmt(None if inst is None else 100 * inst),
                r["seconds"], runs, paper))
        elif p:
            lines.append("| %s | not run | | | | %s |" % (NAMES[m], paper))
    lines += ["", "The lab's peer (`gensim_local_hdp`: tools/eval/gensim_learner.py, one gensim HdpModel per "
              "category rebuilt from its views and updated 10 passes, the highest evaluate_test_corpus score) "
              "runs on the first of the same permutations and folds, in the same run; its seconds are for the "
              "runs it made (column runs), the others' for all of theirs. The tool's second table gives every "
              "method on the peer's folds alone, which is the like-with-like comparison the goals below use."]
    return lines


def open_section(out, oe):
    cmd, secs = command(out, "open_ended")
    text = read(os.path.join(out, "open_ended.out"), "")
    lines = ["## Open-ended: the simulated teacher (the paper's Table 3)", "", "```sh", cmd,
             "build/venv/bin/python tools/eval/plot_open_ended.py build/eval/results", "```", "",
             "took %s s. Averages over the experiments, beside the paper (Washington RGB-D, 51 classes):" %
             fmt(secs, "%d"), "",
             "| method | experiments | #LC | #QCI | AIC | GCA % | APA % | s per experiment | paper #LC | paper #QCI | "
             "paper AIC | paper GCA % |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    rows = experiments(os.path.join(out, "open_ended_experiments.tsv"))
    for m in METHODS:
        r, p = oe.get(m), PAPER_OPEN.get(m, {})
        if not r:
            continue
        mine = [float(x["seconds"]) for x in rows if x["method"] == m]
        lines.append("| %s | %d | %.1f | %.1f | %.2f | %.2f | %.2f | %s | %s | %s | %s | %s |" % (
            NAMES[m], len(mine), r["LC"], r["QCI"], r["AIC"], 100 * r["GCA"], 100 * r["APA"],
            fmt(sum(mine) / len(mine) if mine else None, "%.1f"), p.get("LC", "-"), p.get("QCI", "-"),
            p.get("AIC", "-"), p.get("GCA", "-")))
    lines += ["", "The lab's peer runs the first of the same experiments (the same category and view orders); "
              "seconds are wall-clock with experiments in parallel."]
    lines += ["", "The tool's tables (per experiment, then averages):", "", tables(text), "",
              "![learned categories vs iterations](results/learned_vs_iterations.png)",
              "![global accuracy vs learned categories](results/accuracy_vs_learned.png)",
              "![stored views per category, experiment 1](results/stored_views_per_category.png)"]
    return lines


def experiments(path):
    try:
        with open(path, newline="") as f:
            return list(csv.DictReader(f, delimiter="\t"))
    except OSError:
        return []


def variant_section(out):
    lines = ["## The paper's Local-HDP beside the shipped one", "",
             "The shipped default scores a view by the LDA conversion per token minus 3 times the chi-squared "
             "distance to the category's nearest stored view (`HDP_SCORE_LDA_NEAREST`, chosen on the selection "
             "seeds: docs/core.md); the paper's method scores by the LDA conversion alone. Same data, folds and "
             "orders as the tables above.", "",
             "| variant | #LC | #QCI | AIC | GCA % | APA % | offline % by view | offline % by instance | offline s |",
             "|---|---|---|---|---|---|---|---|---|"]
    cmds = []
    for key, title in VARIANTS:
        d = os.path.join(out, "variant_" + key)
        o = load_json(os.path.join(d, "open.json")).get("local_hdp") or {}
        f = load_json(os.path.join(d, "offline.json")).get("local_hdp") or {}
        pct = lambda r, k: fmt(100 * r[k] if r.get(k) is not None else None)
        lines.append("| %s | %s | %s | %s | %s | %s | %s | %s | %s |" % (
            title, fmt(o.get("LC"), "%.1f"), fmt(o.get("QCI"), "%.1f"), fmt(o.get("AIC")), pct(o, "GCA"),
            pct(o, "APA"), pct(f, "accuracy_view_folds"), pct(f, "accuracy_instance_folds"),
            fmt(f.get("seconds"), "%.0f")))
        for kind in ("open", "offline"):
            c, secs = command(out, "variant_%s_%s" % (key, kind))
            if secs is not None and c != "(not run)":
                cmds.append(c)
    return lines + ["", "```sh"] + cmds + ["```"]


def sweep_section(out):
    cmd, secs = command(out, "sweep")
    return ["## Parameter sweep (the paper's table tbl1)", "", "```sh", cmd, "```", "",
            "took %s s; one factor at a time around the defaults (IW 8, VS 0.025 m, SL 0.1 m, V 90):" % fmt(secs, "%d"), "",
            tables(read(os.path.join(out, "sweep.out"), "(not run)"))]


def peer_offline_goals(off):
    """Local-HDP against the lab's peer offline, on the folds the peer ran
    (on_peer_folds: like with like), else on each one's own folds."""
    peer, ours = off.get("gensim_local_hdp"), off.get("local_hdp")
    if not (peer and ours):
        return []
    lines = []
    where = "on the peer's folds" if ours.get("on_peer_folds") else "each on its own folds"
    for split in ("view", "instance"):
        key = "accuracy_%s_folds" % split
        a, b = (ours.get("on_peer_folds") or ours).get(key), peer.get(key)
        if a is not None and b is not None:
            lines.append("- offline, folds by %s, %s: Local-HDP %.2f%% against the lab's peer %.2f%% -> %s" % (
                split, where, 100 * a, 100 * b, "met" if a >= b else "missed by %.2f points" % (100 * (b - a))))
    return lines


def goals_section(off, oe, out, n_classes):
    lines = ["## The issue's goals, as measured", ""]
    for split in ("view", "instance"):
        key = "accuracy_%s_folds" % split
        acc = {m: r[key] for m, r in off.items() if r.get(key) is not None and m != "gensim_local_hdp"}
        if acc:
            best = max(acc, key=acc.get)
            gap = 100 * (acc[best] - acc.get("local_hdp", 0))
            lines.append("- highest offline accuracy (folds by %s): %s (%.2f%%; Local-HDP %s) -> %s" % (
                split, NAMES.get(best, best), 100 * acc[best],
                fmt(100 * acc["local_hdp"] if "local_hdp" in acc else None),
                "met" if gap <= 0 else "missed by %.2f points" % gap))
    gca = {m: r["GCA"] for m, r in oe.items()}
    if gca:
        best = max(gca, key=gca.get)
        lines.append("- highest GCA: %s (%.2f%%) -> %s" % (
            NAMES.get(best, best), 100 * gca[best],
            "met" if best == "local_hdp" else "missed by %.2f points" % (100 * (gca[best] - gca.get("local_hdp", 0)))))
    lines += peer_offline_goals(off)
    if "gensim_local_hdp" in oe and "local_hdp" in oe:
        a, b = oe["local_hdp"]["GCA"], oe["gensim_local_hdp"]["GCA"]
        lines.append("- open-ended GCA: Local-HDP %.2f%% against the lab's peer %.2f%% -> %s" % (
            100 * a, 100 * b, "met" if a >= b else "missed by %.2f points" % (100 * (b - a))))
    rows = [r for r in experiments(os.path.join(out, "open_ended_experiments.tsv")) if r["method"] == "local_hdp"]
    if rows:
        learned = sum(1 for r in rows if r["stop"].startswith("lack of data"))
        lines.append("- Local-HDP learns every category (%d) in at least 8 of %d experiments: %d of %d -> %s" % (
            n_classes, len(rows), learned, len(rows), "met" if learned >= 0.8 * len(rows) else "missed"))
        worst = max(float(r["seconds"]) for r in rows)
        lines.append("- one Local-HDP experiment <= 60 s on 2 cores: longest %.1f s -> %s" % (
            worst, "met" if worst <= 60 else "missed"))
    if "local_hdp" in oe and "local_lda" in oe:
        a, b = oe["local_hdp"]["AIC"], oe["local_lda"]["AIC"]
        lines.append("- AIC below Local-LDA's: %.2f vs %.2f -> %s" % (a, b, "met" if a < b else "missed"))
    return lines


def main():
    out = sys.argv[1]
    off = load_json("bench/out/offline.json")
    oe = load_json("bench/out/openended.json")
    outputs = (read(os.path.join(out, name), "") for name in ("offline.out", "open_ended.out"))
    data = next((line for text in outputs for line in text.splitlines() if line.startswith("data:")), "data: ?")
    n_classes = int(data.split()[1]) if data.split()[1:2] and data.split()[1].isdigit() else 0
    total = read(os.path.join(out, "total_seconds"), "?").strip()
    lines = ["# Results: the evaluation on the default dataset", "",
             "Generated by `make results` (tools/eval/results.sh) on %s, %d cores, load average at the end %s; "
             "the whole run took %s s. Every table below is the output of the command printed above it; "
             "`bench/out/offline.json` and `bench/out/openended.json` hold the headline figures. "
             "How the tools work: [evaluation.md](evaluation.md)." % (
                 time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()), os.cpu_count() or 0,
                 open("/proc/loadavg").read().split()[0], total), "",
             "```sh", "make dataset   # data/views: the default views (only when missing)", "make results", "```", "",
             data.replace("data:", "Data:"), ""]
    lines += offline_section(out, off) + [""] + open_section(out, oe) + [""] + variant_section(out) + [""]
    lines += sweep_section(out) + [""] + goals_section(off, oe, out, n_classes) + [""]
    lines += [read("tools/eval/reading.md", "")]
    print("\n".join(lines))


if __name__ == "__main__":
    main()
