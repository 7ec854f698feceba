"""The lab's gensim Local-HDP as a learner: one gensim HdpModel per category
(chunksize 1, view truncation 10, category truncation 100), rebuilt from the
category's views and updated PASSES times, a view labelled by the highest
evaluate_test_corpus score. build_category is also bench/peer_gensim.py's.

Run as a program, it is the evaluation tools' peer (tools/eval/peer.c): one
request per line on stdin, one reply per line on stdout, fields separated by
tabs, a view as space-separated ID:COUNT pairs:

    reset SEED VOCAB         -> ok           forget everything; the views' word ids are < VOCAB
    teach LABEL VIEW         -> ok           the view joins LABEL's views
    correct LABEL VIEW       -> ok           the same as teach (the lab's peer has no other correction)
    ask VIEW                 -> best LABEL   the category with the highest score
    stored                   -> stored MEAN  mean views kept per category (all of them: no ring)
    quit                     -> (exits)
    anything else, or a failure -> error REASON

A category is built lazily, at the first ask after its views changed, with
the seed that its last teach would have used (SEED + that teach's index from
0), so the answers are those of rebuilding at every teach, as the lab's peer
does, at the cost of one build per category per run of teaches.
"""
import os
import sys

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")
import numpy as np  # noqa: E402
from gensim.corpora import Dictionary  # noqa: E402
from gensim.matutils import dirichlet_expectation  # noqa: E402
from gensim.models.hdpmodel import HdpModel  # noqa: E402

PASSES = 10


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


def dictionary(vocab):
    return Dictionary([[str(i) for i in range(vocab)]])


def best_label(models, doc):
    """The label of the highest score (the first in label order on a tie)."""
    labels = sorted(models)
    scores = [models[c].evaluate_test_corpus([doc]) for c in labels]
    return labels[int(np.argmax(scores))]


class LocalHdp:
    """The learner behind the protocol: views per category, models built lazily."""

    def __init__(self, seed, vocab):
        self.seed, self.vocab, self.id2word = seed, vocab, dictionary(vocab)
        self.views, self.view_seed, self.models = {}, {}, {}
        self.teaches = 0

    def teach(self, label, doc):
        self.views.setdefault(label, []).append(doc)
        self.view_seed[label] = self.seed + self.teaches
        self.models.pop(label, None)
        self.teaches += 1

    def ask(self, doc):
        if not self.views:
            raise ValueError("nothing taught yet")
        for label, views in self.views.items():
            if label not in self.models:
                self.models[label] = build_category(views, self.id2word, self.view_seed[label])
        return best_label(self.models, doc)

    def stored(self):
        return sum(len(v) for v in self.views.values()) / len(self.views) if self.views else 0.0

    def parse_view(self, text):
        doc = []
        for pair in text.split():
            word, sep, count = pair.partition(":")
            if not sep or not word.isdigit() or int(word) >= self.vocab:
                raise ValueError("bad word %r (want ID:COUNT with ID < %d)" % (pair, self.vocab))
            value = float(count)
            if not 0 <= value < float("inf"):
                raise ValueError("bad count in %r (want a finite count >= 0)" % pair)
            doc.append((int(word), value))
        return doc


def handle(learner, fields):
    """The reply to one request (fields split on tabs), and the learner after it."""
    op, args = fields[0], fields[1:]
    if op == "reset" and len(args) == 2:
        return "ok", LocalHdp(int(args[0]), int(args[1]))
    if op == "quit":
        return None, learner
    if learner is None:
        raise ValueError("%s before reset" % op)
    if op in ("teach", "correct") and len(args) == 2 and args[0]:
        learner.teach(args[0], learner.parse_view(args[1]))
        return "ok", learner
    if op == "ask" and len(args) == 1:
        return "best\t" + learner.ask(learner.parse_view(args[0])), learner
    if op == "stored" and not args:
        return "stored\t%.17g" % learner.stored(), learner
    raise ValueError("unknown request %r with %d fields" % (op, len(args)))


def serve(inp, out):
    learner = None
    for line in inp:
        try:
            reply, learner = handle(learner, line.rstrip("\n").split("\t"))
        except (ValueError, ZeroDivisionError, FloatingPointError) as e:
            reply = "error\t" + str(e).replace("\n", " ").replace("\t", " ")
        if reply is None:
            return
        out.write(reply + "\n")
        out.flush()


if __name__ == "__main__":
    serve(sys.stdin, sys.stdout)
