#!/usr/bin/env python3
"""Writes the generated tables of docs/dataset.md from a built dataset.

usage: tools/dataset/dataset_doc.py DATASET_DIR DOC.md

Replaces the text between '<!-- generated:begin -->' and '<!-- generated:end -->'
in DOC.md with the class table, totals, render parameters and attribution,
all read from DATASET_DIR/manifest.tsv, params.tsv and skipped.tsv.
"""
import collections
import csv
import os
import sys


def read_tsv(path):
    with open(path, newline="", encoding="utf-8") as f:
        return list(csv.DictReader((l for l in f if not l.startswith("#")), delimiter="\t",
                                   quoting=csv.QUOTE_NONE))


def tree_bytes(root):
    total = 0
    for d, _, files in os.walk(root):
        total += sum(os.path.getsize(os.path.join(d, f)) for f in files)
    return total


def class_table(rows):
    inst = collections.defaultdict(set)
    views = collections.Counter()
    points = collections.defaultdict(list)
    for r in rows:
        inst[r["class"]].add(r["instance"])
        views[r["class"]] += 1
        points[r["class"]].append(int(r["points"]))
    out = ["| class | instances | views | median points per view |", "|---|---:|---:|---:|"]
    for c in sorted(inst):
        p = sorted(points[c])
        out.append(f"| {c} | {len(inst[c])} | {views[c]} | {p[len(p) // 2]} |")
    return out, inst


def attribution(rows):
    by_archive = collections.defaultdict(dict)
    for r in rows:
        archive = r["source"].split(":")[0]
        by_archive[archive][(r["name"], r["creator"])] = r["licence"]
    out = []
    for a in sorted(by_archive):
        models = by_archive[a]
        licence = next(iter(models.values()))
        out.append(f"**{a}** ({licence}):")
        out.append("")
        out.append(", ".join(f"{n} by {c or 'unknown'}" for n, c in sorted(models)) + ".")
        out.append("")
    return out


def generated(d):
    rows = read_tsv(os.path.join(d, "manifest.tsv"))
    params = read_tsv(os.path.join(d, "params.tsv"))
    skipped = read_tsv(os.path.join(d, "skipped.tsv"))
    table, inst = class_table(rows)
    n_inst = sum(len(v) for v in inst.values())
    size_mb = tree_bytes(os.path.join(d, "views")) / 1e6
    out = [f"{len(inst)} classes, {n_inst} instances, {len(rows)} views, "
           f"{size_mb:.0f} MB of binary PCD files.", ""]
    out += table + ["", "### Render parameters", "", "| parameter | value | meaning |", "|---|---|---|"]
    out += [f"| {p['parameter']} | {p['value']} | {p['meaning']} |" for p in params]
    out += ["", "### Models skipped", ""]
    broken = [s for s in skipped if "fewer than" not in s["why"]]
    small = sorted({s["why"].split()[1] for s in skipped if "fewer than" in s["why"]})
    out.append(f"Broken meshes: {len(broken)}." + "".join(f"\n- {s['what']}: {s['why']}" for s in broken))
    out.append("")
    out.append("Classes dropped for having fewer than the minimum of instances: " + (", ".join(small) or "none") + ".")
    out += ["", "### Attribution", "",
            "The models come from Debian's sweethome3d-furniture package (Sweet Home 3D furniture "
            "libraries, https://www.sweethome3d.com). The views are renderings (adaptations) of "
            "these models. Models used, by archive and licence:", ""]
    out += attribution(rows)
    return "\n".join(out)


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    d, doc = sys.argv[1], sys.argv[2]
    text = open(doc, encoding="utf-8").read()
    begin, end = "<!-- generated:begin -->", "<!-- generated:end -->"
    a, b = text.index(begin) + len(begin), text.index(end)
    with open(doc, "w", encoding="utf-8") as f:
        f.write(text[:a] + "\n" + generated(d) + "\n" + text[b:])


if __name__ == "__main__":
    main()
