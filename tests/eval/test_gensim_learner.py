"""The gensim peer's server (tools/eval/gensim_learner.py): building a
category lazily, at the next ask, answers as rebuilding it at every teach
(the lab's peer) does, score for score; the protocol refuses bad requests
with a reason and keeps what it learned."""
import io
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "tools", "eval"))
import gensim_learner as g  # noqa: E402


def report(name, ok, detail=""):
    print(("PASS %s" % name) if ok else ("FAIL %s: %s" % (name, detail)))


def views(seed, n, vocab=12):
    """n views of 3 classes, each mostly from its own 4 words."""
    rng = g.np.random.default_rng(seed)
    out = []
    for i in range(n):
        c = i % 3
        ids = sorted(set(int(w) for w in rng.integers(4 * c, 4 * c + 4, 5)) | {int(rng.integers(0, vocab))})
        out.append(("class%d" % c, [(w, float(rng.integers(1, 6))) for w in ids]))
    return out


def lazy_equals_rebuilding_at_each_teach():
    seed, vocab = 5, 12
    data = views(1, 12, vocab)
    lazy = g.LocalHdp(seed, vocab)
    eager, stored, idw = {}, {}, g.dictionary(vocab)
    for i, (label, doc) in enumerate(data):
        lazy.teach(label, doc)
        stored.setdefault(label, []).append(doc)
        eager[label] = g.build_category(stored[label], idw, seed + i)
        if i % 4 == 3:  # asks between teaches: only the changed categories rebuild
            probe = data[(i * 7) % len(data)][1]
            if lazy.ask(probe) != g.best_label(eager, probe):
                return report("lazy_equals_rebuilding_at_each_teach", False, "answers differ after teach %d" % i)
            for c in eager:
                a, b = lazy.models[c].evaluate_test_corpus([probe]), eager[c].evaluate_test_corpus([probe])
                if a != b:
                    return report("lazy_equals_rebuilding_at_each_teach", False, "%s: %r != %r" % (c, a, b))
    report("lazy_equals_rebuilding_at_each_teach", True)


def protocol_refuses_bad_requests_and_keeps_what_it_learned():
    requests = ["teach\tmug\t1:2", "reset\t1\t5", "teach\tmug\t1:2 3:1", "teach\tmug\t7:1", "teach\tcup\t1:x",
                "ask\t1:2", "stored", "frobnicate", "quit", "ask\t1:2"]
    out = io.StringIO()
    g.serve(io.StringIO("".join(r + "\n" for r in requests)), out)
    got = out.getvalue().splitlines()
    want_prefix = ["error\tteach before reset", "ok", "ok", "error\tbad word '7:1'", "error\t", "best\tmug",
                   "stored\t1", "error\tunknown request 'frobnicate'"]
    ok = len(got) == len(want_prefix) and all(a.startswith(b) for a, b in zip(got, want_prefix))
    report("protocol_refuses_bad_requests_and_keeps_what_it_learned", ok, repr(got))


if __name__ == "__main__":
    lazy_equals_rebuilding_at_each_teach()
    protocol_refuses_bad_requests_and_keeps_what_it_learned()
