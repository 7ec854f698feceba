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
ABLATIONS = [("defaults", "defaults (score LDA conversion, replay 2, K 100, T 10, V 90, ring 20)"),
             ("score_hdp_bound", "ask score: view-level HDP bound"), ("replay_0", "replay off"),
             ("replay_6", "replay 6 views"), ("K_50", "K = 50"), ("K_200", "K = 200"), ("T_5", "T = 5"),
             ("T_20", "T = 20"), ("V_200", "dictionary V = 200"), ("V_500", "dictionary V = 500"),
             ("ring_100", "stored-view ring 100 (default 20)"), ("ring_1000", "stored-view ring 1000")]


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
              "runs it made (column runs), the others' for all of theirs."]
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


def ablation_section(out):
    lines = ["## Ablations of Local-HDP", "",
             "Each row changes one thing from the defaults; open-ended: all experiments, offline: folds by view.", "",
             "| configuration | #LC | #QCI | AIC | GCA % | APA % | s per experiment | offline accuracy % | offline s |",
             "|---|---|---|---|---|---|---|---|---|"]
    cmds = []
    for key, title in ABLATIONS:
        d = os.path.join(out, "ab_" + key)
        oe = load_json(os.path.join(d, "open.json")).get("local_hdp")
        off = load_json(os.path.join(d, "offline.json")).get("local_hdp")
        rows = experiments(os.path.join(d, "open_ended_experiments.tsv"))
        secs = sum(float(r["seconds"]) for r in rows) / len(rows) if rows else None
        if not oe and not off:
            lines.append("| %s | not run |||||||| " % title)
            continue
        o = oe or {}
        lines.append("| %s | %s | %s | %s | %s | %s | %s | %s | %s |" % (
            title, fmt(o.get("LC"), "%.1f"), fmt(o.get("QCI"), "%.1f"), fmt(o.get("AIC")),
            fmt(100 * o["GCA"] if oe else None), fmt(100 * o["APA"] if oe else None), fmt(secs, "%.1f"),
            fmt(100 * off["accuracy_view_folds"] if off else None), fmt(off["seconds"] if off else None, "%.0f")))
        for kind in ("open", "offline"):
            c, secs = command(out, "ab_%s_%s" % (key, kind))
            if secs is not None and c != "(not run)":
                cmds.append(c)
    return lines + ["", "```sh"] + cmds + ["```"]


def sweep_section(out):
    cmd, secs = command(out, "sweep")
    return ["## Parameter sweep (the paper's table tbl1)", "", "```sh", cmd, "```", "",
            "took %s s; one factor at a time around IW 8, VS 0.03 m, SL 0.1 m, V 90:" % fmt(secs, "%d"), "",
            tables(read(os.path.join(out, "sweep.out")))]


def goals_section(off, oe, out, n_classes):
    lines = ["## The issue's goals, as measured", ""]
    acc = {m: r["accuracy_view_folds"] for m, r in off.items() if r.get("accuracy_view_folds") is not None}
    if acc:
        best = max(acc, key=acc.get)
        lines.append("- highest offline accuracy (folds by view): %s (%.2f%%; Local-HDP %s) -> %s" % (
            NAMES.get(best, best), 100 * acc[best], fmt(100 * acc["local_hdp"] if "local_hdp" in acc else None),
            "met" if best == "local_hdp" else "missed by %.2f points" % (100 * (acc[best] - acc.get("local_hdp", 0)))))
    gca = {m: r["GCA"] for m, r in oe.items()}
    if gca:
        best = max(gca, key=gca.get)
        lines.append("- highest GCA: %s (%.2f%%) -> %s" % (
            NAMES.get(best, best), 100 * gca[best],
            "met" if best == "local_hdp" else "missed by %.2f points" % (100 * (gca[best] - gca.get("local_hdp", 0)))))
    peer_off, ours_off = off.get("gensim_local_hdp"), off.get("local_hdp")
    for split in ("view", "instance"):
        key = "accuracy_%s_folds" % split
        if peer_off and ours_off and peer_off.get(key) is not None and ours_off.get(key) is not None:
            a, b = ours_off[key], peer_off[key]
            lines.append("- offline, folds by %s: Local-HDP %.2f%% against the lab's peer %.2f%% -> %s" % (
                split, 100 * a, 100 * b, "met" if a >= b else "missed by %.2f points" % (100 * (b - a))))
    if "gensim_local_hdp" in oe and "local_hdp" in oe:
        a, b = oe["local_hdp"]["GCA"], oe["gensim_local_hdp"]["GCA"]
        lines.append("- open-ended GCA: Local-HDP %.2f%% against the lab's peer %.2f%% -> %s" % (
            100 * a, 100 * b, "met" if a >= b else "missed by %.2f points" % (100 * (b - a))))
    rows = [r for r in experiments(os.path.join(out, "open_ended_experiments.tsv")) if r["method"] == "local_hdp"]
    if rows:
        learned = sum(1 for r in rows if r["stop"].startswith("lack of data"))
        lines.append("- Local-HDP learns every category (%d) in all %d experiments: %d of %d -> %s" % (
            n_classes, len(rows), learned, len(rows), "met" if learned == len(rows) else "missed"))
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
    lines += offline_section(out, off) + [""] + open_section(out, oe) + [""] + ablation_section(out) + [""]
    lines += sweep_section(out) + [""] + goals_section(off, oe, out, n_classes) + [""]
    lines += [read("tools/eval/reading.md", "")]
    print("\n".join(lines))


if __name__ == "__main__":
    main()
