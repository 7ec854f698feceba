"""localhdp against the C library: identical results for identical calls,
errors with the library's statuses that change nothing, the GIL released,
one model safe from many threads, and the feature pipeline."""
import os
import re
import struct
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

import localhdp
from localhdp import auth

V = 90


def views(rng, topic, n, vocab=V):
    """n views of 200 tokens from one of 6 disjoint 15-word topics."""
    return [np.bincount(rng.integers(15 * topic, 15 * topic + 15, 200), minlength=vocab) for _ in range(n)]


def bits(x):
    return struct.pack("<d", x)


# ---- identity with the C library ----------------------------------------------

def bow_text(bow):
    b = localhdp.as_bow(bow, V)
    return "%d %s" % (b.ids.size, " ".join("%d:%s" % (i, float(c).hex()) for i, c in zip(b.ids, b.counts)))


def calls_for(method, seed):
    """A script of teaches, asks and corrections (one of them refused) on 5 topics."""
    rng = np.random.default_rng(seed)
    calls = []
    for r in range(3):
        for t in range(5):
            calls.append(("teach", "t%d" % t, views(rng, t, 1)[0]))
        calls.append(("ask", None, views(rng, r, 1)[0]))
    calls.append(("correct", "t3", views(rng, 2, 1)[0]))
    calls.append(("correct", "never-taught", views(rng, 2, 1)[0]))
    calls += [("ask", None, v) for t in range(5) for v in views(rng, t, 1)]
    return calls


@pytest.mark.parametrize("method", list(localhdp.METHODS))
def test_teach_ask_correct_equal_the_c_library(method, c_calls, tmp_path):
    config = dict(max_categories=8, max_topics=20, vocab_size=V, seed=11)
    calls = calls_for(method, 5)
    script = ["config method=%d %s" % (localhdp.METHODS[method], " ".join("%s=%d" % kv for kv in config.items()))]
    script += ["%s %s%s" % (op, label + " " if label else "", bow_text(b)) for op, label, b in calls]
    (tmp_path / "script").write_text("\n".join(script) + "\n")
    c_out = subprocess.run([c_calls, "core", str(tmp_path / "script"), str(tmp_path / "snap")], check=True,
                           capture_output=True, text=True).stdout.splitlines()

    model = localhdp.Model(method, **config)
    py_out = []
    for op, label, b in calls:
        if op == "ask":
            _, ranking = model.ask(b)
            py_out.append([(model.labels.index(lab), score) for lab, score in ranking])
            continue
        try:
            getattr(model, op)(b, label)
            py_out.append("HDP_OK")
        except localhdp.HdpError as e:
            py_out.append(e.name)
    assert len(c_out) == len(py_out)
    for c_line, mine in zip(c_out, py_out):
        if isinstance(mine, str):
            assert c_line == "status " + mine
            continue
        fields = c_line.split()
        assert fields[:2] == ["ask", "HDP_OK"]
        theirs = [(int(i), float.fromhex(s)) for i, s in (f.split(":") for f in fields[2:])]
        assert [i for i, _ in theirs] == [i for i, _ in mine]
        assert [bits(s) for _, s in theirs] == [bits(s) for _, s in mine], "scores differ in their bits"
    assert model.to_bytes() == (tmp_path / "snap").read_bytes()


def test_snapshots_restore_into_a_new_model():
    rng = np.random.default_rng(5)
    a = localhdp.Model("local-lda", max_categories=4, max_topics=12, eta=0.2)
    for t in range(3):
        for v in views(rng, t, 2):
            a.teach(v, "t%d" % t)
    blob = a.to_bytes()
    b = localhdp.Model.from_bytes(blob)
    probe = views(rng, 1, 1)[0]
    assert b.to_bytes() == blob and b.ask(probe) == a.ask(probe)
    assert b.config == a.config and localhdp.snapshot_config(blob)["eta"] == 0.2


# ---- bad input --------------------------------------------------------------------

def trained():
    model = localhdp.Model(max_categories=2, vocab_size=V)
    rng = np.random.default_rng(4)
    model.teach(views(rng, 0, 1)[0], "a")
    model.teach(views(rng, 1, 1)[0], "b")
    return model, views(rng, 0, 1)[0]


GOOD_IDS = np.array([1, 2, 3], dtype=np.int64)
GOOD_COUNTS = np.array([1.0, 2.0, 3.0])
BAD_INPUT = [
    # (name, call(model, view), exception class, status name or None)
    ("float_ids", lambda m, v: m.teach((GOOD_IDS.astype(float), GOOD_COUNTS), "a"), TypeError, None),
    ("string_counts", lambda m, v: m.teach((GOOD_IDS, np.array(["1", "2", "3"])), "a"), TypeError, None),
    ("complex_counts", lambda m, v: m.ask((GOOD_IDS, GOOD_COUNTS + 1j)), TypeError, None),
    ("bool_dense", lambda m, v: m.teach(v > 0, "a"), TypeError, None),
    ("label_not_str", lambda m, v: m.teach(v, b"a"), TypeError, None),
    ("ids_2d", lambda m, v: m.teach((GOOD_IDS.reshape(3, 1), GOOD_COUNTS), "a"), ValueError, None),
    ("lengths_differ", lambda m, v: m.teach((GOOD_IDS, GOOD_COUNTS[:2]), "a"), ValueError, None),
    ("dense_wrong_length", lambda m, v: m.teach(v[:-1], "a"), ValueError, None),
    ("dense_2d", lambda m, v: m.ask(v.reshape(9, 10)), ValueError, None),
    ("not_a_pair", lambda m, v: m.ask((GOOD_IDS, GOOD_COUNTS, GOOD_COUNTS)), ValueError, None),
    ("negative_count", lambda m, v: m.teach((GOOD_IDS, -GOOD_COUNTS), "a"), localhdp.InputError, "HDP_ERR_COUNT"),
    ("negative_dense", lambda m, v: m.teach(-v, "a"), localhdp.InputError, "HDP_ERR_COUNT"),
    ("nan_count", lambda m, v: m.teach((GOOD_IDS, GOOD_COUNTS * np.nan), "a"), localhdp.InputError, "HDP_ERR_COUNT"),
    ("inf_count", lambda m, v: m.correct((GOOD_IDS, GOOD_COUNTS * np.inf), "a"), localhdp.InputError, "HDP_ERR_COUNT"),
    ("id_out_of_range", lambda m, v: m.teach((np.array([V]), [1.0]), "a"), localhdp.InputError, "HDP_ERR_WORD_ID"),
    ("negative_id", lambda m, v: m.teach((np.array([-1]), [1.0]), "a"), localhdp.InputError, "HDP_ERR_WORD_ID"),
    ("id_over_32_bits", lambda m, v: m.ask((np.array([2 ** 40]), [1.0])), localhdp.InputError, "HDP_ERR_WORD_ID"),
    ("duplicate_id", lambda m, v: m.teach((np.array([4, 4]), [1.0, 1.0]), "a"), localhdp.InputError,
     "HDP_ERR_WORD_DUPLICATE"),
    ("empty_view", lambda m, v: m.teach(np.zeros(V), "a"), localhdp.InputError, "HDP_ERR_VIEW_EMPTY"),
    ("empty_label", lambda m, v: m.teach(v, ""), localhdp.InputError, "HDP_ERR_LABEL_EMPTY"),
    ("long_label", lambda m, v: m.teach(v, "x" * 40), localhdp.InputError, "HDP_ERR_LABEL_TOO_LONG"),
    ("nul_in_label", lambda m, v: m.teach(v, "a\0b"), ValueError, None),
    ("unknown_label", lambda m, v: m.correct(v, "never"), localhdp.UnknownLabelError, "HDP_ERR_UNKNOWN_LABEL"),
    ("unknown_label_topics", lambda m, v: m.topics("never"), KeyError, "HDP_ERR_UNKNOWN_LABEL"),
    ("table_full", lambda m, v: m.teach(v, "c"), localhdp.CapacityError, "HDP_ERR_TABLE_FULL"),
    ("truncated_snapshot", lambda m, v: m.load_bytes(m.to_bytes()[:-3]), localhdp.SnapshotError,
     "HDP_ERR_SNAP_TRUNCATED"),
    ("corrupt_snapshot", lambda m, v: m.load_bytes(m.to_bytes()[:100] + b"\xff" + m.to_bytes()[101:]),
     localhdp.SnapshotError, "HDP_ERR_SNAP_CHECKSUM"),
    ("other_vocabulary_snapshot",
     lambda m, v: m.load_bytes(localhdp.Model(vocab_size=80, max_view_words=80).to_bytes()),
     localhdp.SnapshotError, "HDP_ERR_SNAP_VOCAB"),
    ("bad_config", lambda m, v: localhdp.Model(kappa=2.0), localhdp.ConfigError, "HDP_ERR_CFG_KAPPA"),
    ("unknown_config_field", lambda m, v: localhdp.Model(max_topic=4), TypeError, None),
    ("unknown_method", lambda m, v: localhdp.Model("lsa"), ValueError, None),
]


@pytest.mark.parametrize("name,call,kind,status", BAD_INPUT, ids=[c[0] for c in BAD_INPUT])
def test_bad_input_raises_and_changes_nothing(name, call, kind, status):
    model, view = trained()
    before = model.to_bytes()
    with pytest.raises(kind) as info:
        call(model, view)
    if status:
        e = info.value
        assert e.name == status and localhdp.status_names()[e.status] == status
        assert e.reason and e.reason in str(e)
    assert model.to_bytes() == before


def test_ask_before_teaching_is_a_state_error():
    with pytest.raises(localhdp.StateError) as info:
        localhdp.Model().ask(np.ones(V))
    assert info.value.name == "HDP_ERR_NO_CATEGORIES"


def header_enum(root, header, enum):
    text = open(os.path.join(root, "include", "hdp", header)).read()
    body = text[text.index("typedef enum %s {" % enum):text.index("} %s;" % enum)]
    return [n for n in re.findall(r"^\s+(HDP_[A-Z0-9_]+)", body, re.M) if not n.endswith("STATUS_COUNT")]


def test_status_names_are_the_headers(root):
    assert list(localhdp.status_names().values()) == header_enum(root, "hdp.h", "hdp_status")
    if localhdp.HAVE_FEATURES:
        from localhdp import _features
        names = [_features.status_name(s) for s in range(_features.STATUS_COUNT)]
        assert names == header_enum(root, "features.h", "hdp_feat_status")


# ---- configuration and inspection ------------------------------------------------------

def test_config_defaults_and_arena():
    cfg = localhdp.default_config("shared_hdp")
    assert cfg["method"] == "shared_hdp" and cfg["tau0"] == 64.0 and cfg["max_topics"] == 100
    model = localhdp.Model(**{**cfg, "max_categories": 5})
    assert model.config["max_categories"] == 5 and model.config["tau0"] == 64.0
    assert model.arena_bytes == localhdp.arena_bytes("shared_hdp", max_categories=5) > 0


def test_topics_and_stored_views_are_what_was_taught():
    model = localhdp.Model(max_categories=3, max_stored_views=4)
    rng = np.random.default_rng(9)
    taught = views(rng, 2, 6)
    for v in taught:
        model.teach(v, "mug")
    stored = model.stored_views("mug")
    assert len(stored) == 4 == model.category("mug").views_stored
    for got, want in zip(stored, taught[-4:]):
        w = localhdp.as_bow(want)
        assert np.array_equal(got.ids, w.ids) and np.array_equal(got.counts, w.counts)
    weight, word = model.topics("mug")
    assert word.shape == (100, V) and abs(weight.sum() - 1) < 1e-9 and (word > 0).all()
    used = model.category("mug").topics_used
    assert 1 <= used == int((weight > model.config["topic_threshold"]).sum())
    top = word[np.argmax(weight)] - model.config["eta"]  # what the views added to the heaviest topic
    assert top[30:45].sum() > 0.5 * top.sum(), "the heaviest topic is not on the taught words 30..44"
    with pytest.raises(localhdp.StateError):
        bow_model = localhdp.Model("bow")
        bow_model.teach(taught[0], "mug")
        bow_model.topics("mug")


# ---- threads -------------------------------------------------------------------------

def heavy_model():
    model = localhdp.Model(max_categories=8, max_topics=400, max_view_topics=40, vocab_size=2000,
                           max_view_words=2000, estep_prune_weight=0.0, ask_prune_weight=0.0,
                           ask_score_tolerance=0.0)
    rng = np.random.default_rng(2)
    for t in range(4):
        model.teach(np.bincount(rng.integers(0, 2000, 3000), minlength=2000), "t%d" % t)
    return model, np.bincount(rng.integers(0, 2000, 3000), minlength=2000)


def test_the_gil_is_released_during_library_calls():
    """With a switch interval of an hour, another thread can only run while
    this one is inside a call that released the GIL: it must make progress
    during the asks and none while this thread runs Python code."""
    model, probe = heavy_model()
    ticks, stop = [0], threading.Event()

    def ticker():
        while not stop.is_set():
            ticks[0] += 1
            time.sleep(0)

    old = sys.getswitchinterval()
    thread = threading.Thread(target=ticker)
    thread.start()
    sys.setswitchinterval(3600)
    try:
        progressed = 0
        for _ in range(30):
            before = ticks[0]
            model.ask(probe)
            progressed += ticks[0] > before
            if progressed >= 3:
                break
    finally:
        sys.setswitchinterval(old)
        stop.set()
        thread.join()
    assert progressed >= 3, "the other thread ran during %d of 30 asks" % progressed


def test_one_model_from_many_threads_answers_as_alone():
    model, probe = heavy_model()
    rng = np.random.default_rng(3)
    probes = [probe] + [np.bincount(rng.integers(0, 2000, 3000), minlength=2000) for _ in range(3)]
    alone = [model.ask(p) for p in probes]
    results, errors = {}, []

    def worker(k):
        try:
            for r in range(3):
                results[(k, r)] = model.ask(probes[(k + r) % 4])
        except Exception as e:  # noqa: BLE001 (reported below)
            errors.append(e)

    threads = [threading.Thread(target=worker, args=(k,)) for k in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors
    assert all(results[(k, r)] == alone[(k + r) % 4] for k in range(4) for r in range(3))


# ---- the feature pipeline ------------------------------------------------------------------

features = pytest.importorskip("localhdp.features") if localhdp.HAVE_FEATURES else None
needs_features = pytest.mark.skipif(not localhdp.HAVE_FEATURES, reason="localhdp was built without PCL")


@needs_features
def test_dictionary_and_cloud_bows_equal_the_c_pipeline(real_views, c_calls, tmp_path):
    clouds = [features.read_pcd(p) for p in real_views]
    desc = np.concatenate([features.describe(c.xyz, c.viewpoint).descriptors for c in clouds])
    d = features.Dictionary.build(desc, words=40, seed=3)
    out = subprocess.run([c_calls, "dictbuild", str(tmp_path / "c.hdpd"), "40", "3"] + real_views, check=True,
                         capture_output=True, text=True).stdout.split()
    assert out == ["checksum", "%016x" % d.checksum], "the C build gave another dictionary"
    d.save(tmp_path / "py.hdpd")
    again = features.Dictionary.load(tmp_path / "py.hdpd")
    assert again.checksum == d.checksum and np.array_equal(again.centres, d.centres)
    lines = subprocess.run([c_calls, "cloudbow", str(tmp_path / "py.hdpd")] + real_views, check=True,
                           capture_output=True, text=True).stdout.splitlines()
    for cloud, line in zip(clouds, lines):
        bow = d.bow(cloud.xyz, cloud.viewpoint)
        theirs = [(int(i), float.fromhex(c)) for i, c in (f.split(":") for f in line.split()[1:])]
        assert theirs == list(zip(bow.ids.tolist(), bow.counts.tolist()))
        spin = bow.ids < d.words
        assert bow.counts[spin].sum() == features.describe(cloud.xyz, cloud.viewpoint).keypoint_index.size
        assert abs(bow.counts[~spin].sum() - 2 * d.params["shape_tokens"]) < 1e-6 and bow.ids.max() < d.vocab


@needs_features
def test_real_views_teach_and_ask(real_views):
    clouds = {p: features.read_pcd(p) for p in real_views}
    desc = np.concatenate([features.describe(c.xyz, c.viewpoint).descriptors for c in clouds.values()])
    d = features.Dictionary.build(desc, words=40, seed=3)
    model = localhdp.Model(max_categories=4, vocab_size=d.vocab, max_view_words=d.vocab)
    for path, cloud in clouds.items():
        model.teach(d.bow(cloud.xyz, cloud.viewpoint), os.path.basename(os.path.dirname(path)))
    assert sorted(model.labels) == ["chair", "lamp", "table"]
    right = sum(model.ask(d.bow(c.xyz, c.viewpoint))[0] == os.path.basename(os.path.dirname(p))
                for p, c in clouds.items())
    assert right >= len(clouds) // 2, "%d of %d taught views recognised" % (right, len(clouds))


@needs_features
def test_feature_errors_carry_the_librarys_status(real_views, tmp_path):
    cloud = features.read_pcd(real_views[0])
    d = features.Dictionary.build(features.describe(cloud.xyz).descriptors, words=8, seed=1)
    bad = cloud.xyz.copy()
    bad[5, 1] = np.nan
    cases = [(lambda: d.bow(bad), localhdp.FeatureInputError, "HDP_FEAT_ERR_CLOUD_NONFINITE"),
             (lambda: d.bow(np.zeros((0, 3))), localhdp.FeatureInputError, "HDP_FEAT_ERR_CLOUD_EMPTY"),
             (lambda: features.read_pcd(tmp_path / "missing.pcd"), OSError, "HDP_FEAT_ERR_IO_OPEN"),
             (lambda: features.describe(cloud.xyz, voxel_size_m=-1.0), ValueError, "HDP_FEAT_ERR_PARAM"),
             (lambda: d.nearest(np.zeros((2, 7), np.float32)), localhdp.FeatureInputError, "HDP_FEAT_ERR_DIM")]
    for call, kind, status in cases:
        with pytest.raises(kind) as info:
            call()
        assert info.value.name == status and info.value.reason
    with pytest.raises(ValueError):
        d.bow(cloud.xyz[:, :2])
    with pytest.raises(TypeError):
        d.bow(cloud.xyz.astype(str))
    d.save(tmp_path / "d.hdpd")
    raw = bytearray((tmp_path / "d.hdpd").read_bytes())
    raw[-20] ^= 0xFF
    (tmp_path / "bad.hdpd").write_bytes(bytes(raw))
    with pytest.raises(localhdp.FeatureInputError) as info:
        features.Dictionary.load(tmp_path / "bad.hdpd")
    assert info.value.name == "HDP_FEAT_ERR_DICT_CHECKSUM"
    features.write_pcd(tmp_path / "w.pcd", cloud.xyz, binary=False)
    assert np.array_equal(features.read_pcd(tmp_path / "w.pcd").xyz, cloud.xyz)


def test_python_reference_covers_the_api(root):
    """docs/python.md names every public name of the package and every public method."""
    page = open(os.path.join(root, "docs", "python.md")).read()
    names = set(localhdp.__all__) | {n for n in dir(localhdp.Model) if not n.startswith("_")} | set(auth.__all__)
    if localhdp.HAVE_FEATURES:
        names |= set(features.__all__) | {n for n in dir(features.Dictionary) if not n.startswith("_")}
    missing = sorted(n for n in names if not re.search(r"\b%s\b" % re.escape(n), page))
    assert not missing, "docs/python.md does not mention %s" % ", ".join(missing)


def test_names_are_the_cores_and_the_old_spelling_still_reads():
    assert list(localhdp.METHODS) == ["local_hdp", "local_lda", "shared_lda", "shared_hdp", "bow", "bow_category"]
    assert list(localhdp.SCORES) == ["lda", "hdp_bound", "lda_nearest"]
    old = localhdp.Model("local-lda", score="hdp-bound", replay_order="new-last", max_categories=3)
    new = localhdp.Model("local_lda", score="hdp_bound", replay_order="new_last", max_categories=3)
    assert old.config == new.config
    assert new.config["method"] == "local_lda" and new.config["score"] == "hdp_bound"
    assert new.config["replay_order"] == "new_last" and new.config["rate_step"] == "per_update"
    with pytest.raises(ValueError, match="unknown method"):
        localhdp.Model("local hdp")


# ---- fleet: category blobs and a person's operations ---------------------------

def two_robots(rng):
    a = localhdp.Model(max_categories=4, max_topics=12, max_stored_views=6)
    b = localhdp.Model(max_categories=4, max_topics=12, max_stored_views=6)
    a.set_origin("robot-a")
    a.set_clock(1000)
    for v in views(rng, 0, 3):
        a.teach(v, "mug")
    for v in views(rng, 1, 2):
        b.teach(v, "mug")
    for v in views(rng, 2, 2):
        a.teach(v, "bowl")
    return a, b


def test_category_blobs_add_merge_and_do_nothing_twice():
    rng = np.random.default_rng(21)
    a, b = two_robots(rng)
    blob = a.export_category("bowl")
    info = localhdp.blob_info(blob)
    assert info["label"] == "bowl" and info["exporter"] == "robot-a" and info["views_stored"] == 2
    first = b.import_category(blob)
    assert first["action"] == "added" and first["blob_id"] == info["blob_id"] and first["taught_differs"] == []
    assert b.labels == ["mug", "bowl"] and b.stored_views("bowl")[1].counts.tolist() == \
        a.stored_views("bowl")[1].counts.tolist()
    assert b.provenance("bowl")["origin"] == "robot-a" and b.provenance("bowl")["merged"] == [info["blob_id"]]
    snap = b.to_bytes()
    assert b.import_category(blob)["action"] == "unchanged" and b.to_bytes() == snap
    merged = a.import_category(b.export_category("mug"))
    assert merged["action"] == "merged" and merged["views_added"] == 2 and a.category("mug").views_taught == 5


@pytest.mark.parametrize("change, kind, status", [
    (lambda blob: blob[:-3], localhdp.SnapshotError, "HDP_ERR_SNAP_TRUNCATED"),
    (lambda blob: b"X" + blob[1:], localhdp.SnapshotError, "HDP_ERR_SNAP_MAGIC"),
    (lambda blob: blob[:40] + bytes([blob[40] ^ 1]) + blob[41:], localhdp.SnapshotError, "HDP_ERR_SNAP_CHECKSUM"),
])
def test_bad_blobs_raise_and_change_nothing(change, kind, status):
    rng = np.random.default_rng(22)
    a, b = two_robots(rng)
    snap = b.to_bytes()
    with pytest.raises(kind) as err:
        b.import_category(change(a.export_category("bowl")))
    assert err.value.name == status and b.to_bytes() == snap


def test_a_blob_of_another_vocabulary_is_refused():
    rng = np.random.default_rng(23)
    a, _ = two_robots(rng)
    other = localhdp.Model(max_categories=4, max_topics=12, vocab_size=80, max_view_words=80)
    with pytest.raises(localhdp.SnapshotError) as err:
        other.import_category(a.export_category("mug"))
    assert err.value.name == "HDP_ERR_SNAP_VOCAB" and len(other) == 0


def test_forget_undo_rename():
    rng = np.random.default_rng(24)
    a, _ = two_robots(rng)
    snap = a.to_bytes()
    with pytest.raises(localhdp.StateError) as err:
        a.undo("mug")  # the last teach was bowl's
    assert err.value.name == "HDP_ERR_NO_UNDO"
    with pytest.raises(localhdp.UnknownLabelError):
        a.forget("cup")
    with pytest.raises(localhdp.InputError) as err:
        a.rename("mug", "bowl")
    assert err.value.name == "HDP_ERR_LABEL_TAKEN" and a.to_bytes() == snap
    a.teach(views(rng, 3, 1)[0], "mug")
    a.undo("mug")
    assert a.to_bytes() == snap
    a.rename("mug", "cup")
    assert a.labels == ["cup", "bowl"]
    a.forget("cup")
    assert a.labels == ["bowl"]


def test_a_snapshot_of_other_settings_loads_and_says_so():
    rng = np.random.default_rng(25)
    old = localhdp.Model(max_categories=4, max_topics=12, max_stored_views=6, tau0=1.0, kappa=0.6)
    for v in views(rng, 0, 3):
        old.teach(v, "mug")
    new = localhdp.Model(max_categories=8, max_topics=12, max_stored_views=20)
    new.load_bytes(old.to_bytes())
    taught, differing = new.taught()
    assert taught["tau0"] == 1.0 and taught["max_stored_views"] == 6
    assert differing == ["max_categories", "max_stored_views", "tau0", "kappa"]
    assert set(differing) <= set(localhdp.SETTING_NAMES)
    assert new.labels == ["mug"] and new.config["tau0"] != 1.0
