"""The Python bindings against the C library: the struct layout, teach / ask /
correct, errors with the library's reasons, snapshots."""
import ctypes
import sys

import numpy as np

sys.path.insert(0, "bindings/python")
import hdp  # noqa: E402

RESULTS = []


def check(name, ok, why=""):
    print("PASS %s" % name if ok else "FAIL %s: %s" % (name, why))
    RESULTS.append(ok)


def views(rng, topic, n):
    """n views of 200 tokens from one of 6 disjoint 15-word topics of a 90-word vocabulary."""
    out = []
    for _ in range(n):
        words = rng.integers(15 * topic, 15 * topic + 15, 200)
        out.append(hdp.bow_from_histogram(np.bincount(words, minlength=90)))
    return out


def config_layout_matches_the_library():
    lib = hdp.load_library()
    size = ctypes.sizeof(hdp.Config)
    buf = (ctypes.c_ubyte * (size + 64))(*([0xA5] * (size + 64)))
    lib.hdp_config_default(buf)
    cfg = hdp.Config.from_buffer(buf)
    untouched = all(b == 0xA5 for b in bytes(buf)[size:])
    ok = (cfg.max_topics, cfg.max_view_topics, cfg.vocab_size, cfg.max_view_tokens) == (100, 10, 90, 1024)
    check("config_layout_matches_the_library", ok and untouched and lib.hdp_config_check(buf) == 0,
          "fields or size differ from include/hdp/hdp.h")


def teach_ask_correct_round_trip():
    rng = np.random.default_rng(3)
    ok = True
    for method in hdp.METHODS:
        model = hdp.Model(max_categories=8, max_topics=20 if "lda" in method else 100, method=method)
        for topic in range(6):
            for ids, counts in views(rng, topic, 3):
                model.teach("t%d" % topic, ids, counts)
        right = sum(model.ask(*v)[0] == "t%d" % t for t in range(6) for v in views(rng, t, 3))
        best, ranking = model.ask(*views(rng, 2, 1)[0])
        ids, counts = views(rng, 4, 1)[0]
        model.correct("t4", ids, counts)
        info = {c["label"]: c for c in model.categories()}
        ok &= right >= 17 and len(ranking) == 6 and ranking[0][0] == best and info["t4"]["corrections"] == 1
        ok &= all(ranking[i][1] >= ranking[i + 1][1] for i in range(5))
        if not ok:
            check("teach_ask_correct_round_trip", False, "%s: %d of 18 right" % (method, right))
            return
    check("teach_ask_correct_round_trip", ok)


def errors_carry_reasons_and_change_nothing():
    model = hdp.Model(max_categories=2)
    rng = np.random.default_rng(4)
    ids, counts = views(rng, 0, 1)[0]
    model.teach("a", ids, counts)
    before = model.encode()
    cases = [(lambda: model.teach("a", np.array([90]), np.array([1.0])), "word id"),
             (lambda: model.teach("a", ids, counts * np.nan), "count"),
             (lambda: model.correct("never", ids, counts), "never taught"),
             (lambda: model.teach("x" * 40, ids, counts), "label"),
             (lambda: model.decode(before[:-3]), "snapshot")]
    seen = []
    for call, reason in cases:
        try:
            call()
            seen.append("no error for %r" % reason)
        except hdp.HdpError as e:
            if reason not in e.reason:
                seen.append("%r not in %r" % (reason, e.reason))
    check("errors_carry_reasons_and_change_nothing", not seen and model.encode() == before, "; ".join(seen))


def snapshots_restore_into_a_new_model():
    rng = np.random.default_rng(5)
    a, b = hdp.Model(max_categories=4), hdp.Model(max_categories=4)
    for topic in range(3):
        for ids, counts in views(rng, topic, 2):
            a.teach("t%d" % topic, ids, counts)
    b.decode(a.encode())
    probe = views(rng, 1, 1)[0]
    check("snapshots_restore_into_a_new_model", b.encode() == a.encode() and b.ask(*probe) == a.ask(*probe))


config_layout_matches_the_library()
teach_ask_correct_round_trip()
errors_carry_reasons_and_change_nothing()
snapshots_restore_into_a_new_model()
sys.exit(0 if all(RESULTS) else 1)
