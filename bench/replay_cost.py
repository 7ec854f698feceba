"""Teach cost of the replay setting on real views (docs/core.md, the study):
one category taught the first 60 views of a class of a bag-of-words TSV, with
replay_views 2 and 20, thread CPU time of each teach after the 20th.

    build/venv/bin/python bench/replay_cost.py [BOW_TSV] [CLASS]
"""
import sys
import time

import numpy as np

import localhdp


def bow(words):
    pairs = [w.split(":") for w in words.split()]
    return np.array([int(a) for a, _ in pairs], dtype=np.uint32), np.array([float(b) for _, b in pairs])


def main():
    path = sys.argv[1] if len(sys.argv) > 1 else "data/views/bow-90.tsv"
    cls = sys.argv[2] if len(sys.argv) > 2 else "chair"
    header = open(path).readline()
    vocab = int(header.split("words ")[1].split()[0])
    rows = [line.rstrip("\n").split("\t") for line in open(path) if not line.startswith("#")][1:]
    views = [bow(r[4]) for r in rows if r[1] == cls][:60]
    for replay in (2, 20):
        m = localhdp.Model("local-hdp", vocab_size=vocab, max_view_words=vocab, max_categories=2,
                           replay_views=replay)
        ms = []
        for v in views:
            t0 = time.thread_time()
            m.teach(v, cls)
            ms.append(1e3 * (time.thread_time() - t0))
        ms = np.array(ms[20:])
        print("replay %d: teach CPU ms after 20 views: p50 %.2f p99 %.2f" % (replay, np.median(ms),
                                                                             np.percentile(ms, 99)))


if __name__ == "__main__":
    main()
