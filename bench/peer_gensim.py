"""The gensim-based Local-HDP peer, as its authors' lab ran it, on the views
that bench/core_bench wrote: one gensim HdpModel per category (chunksize 1,
view truncation 10, category truncation 100), rebuilt from the category's
views on each teach and updated 10 times (update_chunk per view: gensim's
update() stops once it has seen as many views as the corpus size given at
construction), a view labelled by the highest evaluate_test_corpus score.
The model is tools/eval/gensim_learner.py's, which the evaluation tools run.

    peer_gensim.py VIEWS_TSV JSON_OUT

Times are the thread's CPU time, as bench/core_bench measures its own.
"""
import json
import os
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tools", "eval"))
from gensim_learner import build_category, dictionary, best_label  # noqa: E402  (sets the BLAS threads first)
import numpy as np  # noqa: E402


def read_views(path):
    teach, test = [], []
    for line in open(path):
        split, label, words = line.rstrip("\n").split("\t")
        doc = [(int(w), float(c)) for w, c in (p.split(":") for p in words.split())]
        (teach if split == "teach" else test).append((label, doc))
    return teach, test


def main():
    teach, test = read_views(sys.argv[1])
    vocab = 1 + max(w for _, d in teach + test for w, _ in d)
    id2word = dictionary(vocab)
    models, views = {}, {}
    teach_s = []
    for i, (label, doc) in enumerate(teach):
        views.setdefault(label, []).append(doc)
        t0 = time.thread_time()
        models[label] = build_category(views[label], id2word, seed=i)
        teach_s.append(time.thread_time() - t0)
    ask_s, right = [], 0
    for label, doc in test:
        t0 = time.thread_time()
        best = best_label(models, doc)
        ask_s.append(time.thread_time() - t0)
        right += best == label
    out = {
        "peer_teach_p50_us": float(np.median(teach_s) * 1e6),
        "peer_ask_p50_us": float(np.median(ask_s) * 1e6),
        "peer_accuracy": right / len(test),
        "peer_teaches": len(teach_s),
        "peer_asks": len(ask_s),
    }
    json.dump(out, open(sys.argv[2], "w"), indent=1)


if __name__ == "__main__":
    main()
