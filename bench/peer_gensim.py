"""The gensim-based Local-HDP peer, as its authors' lab ran it, on the views
that bench/core_bench wrote: one gensim HdpModel per category (chunksize 1,
view truncation 10, category truncation 100), rebuilt from the category's
views on each teach and updated 10 times (update_chunk per view: gensim's
update() stops once it has seen as many views as the corpus size given at
construction), a view labelled by the highest evaluate_test_corpus score.

    peer_gensim.py VIEWS_TSV JSON_OUT

Times are the thread's CPU time, as bench/core_bench measures its own.
"""
import json
import os
import sys
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")
import numpy as np  # noqa: E402
from gensim.corpora import Dictionary  # noqa: E402
from gensim.matutils import dirichlet_expectation  # noqa: E402
from gensim.models.hdpmodel import HdpModel  # noqa: E402

PASSES = 10


def read_views(path):
    teach, test = [], []
    for line in open(path):
        split, label, words = line.rstrip("\n").split("\t")
        doc = [(int(w), float(c)) for w, c in (p.split(":") for p in words.split())]
        (teach if split == "teach" else test).append((label, doc))
    return teach, test


def build_category(views, id2word, seed):
    """A fresh HdpModel sized for len(views) views, then PASSES passes over them."""
    h = HdpModel(corpus=None, id2word=id2word, chunksize=1, T=100, K=10, alpha=1, gamma=1, eta=0.01,
                 random_state=seed)
    # gensim sizes its random initial lambda by the corpus size D, which is 0
    # without a corpus (every topic would start at exactly eta): size it as
    # the constructor would for these views, without its own update() run.
    h.m_D = len(views)
    h.m_lambda = h.random_state.gamma(1.0, 1.0, (h.m_T, h.m_W)) * h.m_D * 100 / (h.m_T * h.m_W) - h.m_eta
    h.m_lambda_sum = np.sum(h.m_lambda, axis=1)
    h.m_Elogbeta = dirichlet_expectation(h.m_eta + h.m_lambda)
    for _ in range(PASSES):
        for doc in views:
            h.update_chunk([doc])
    h.update_expectations()
    return h


def main():
    teach, test = read_views(sys.argv[1])
    vocab = 1 + max(w for _, d in teach + test for w, _ in d)
    id2word = Dictionary([[str(i) for i in range(vocab)]])
    models, views = {}, {}
    teach_s = []
    for i, (label, doc) in enumerate(teach):
        views.setdefault(label, []).append(doc)
        t0 = time.thread_time()
        models[label] = build_category(views[label], id2word, seed=i)
        teach_s.append(time.thread_time() - t0)
    ask_s, right = [], 0
    labels = sorted(models)
    for label, doc in test:
        t0 = time.thread_time()
        scores = [models[c].evaluate_test_corpus([doc]) for c in labels]
        ask_s.append(time.thread_time() - t0)
        right += labels[int(np.argmax(scores))] == label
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
