"""localhdp.auth: the envelope byte for byte as the C side seals and opens it
(build/tests/bindings/c_auth over a cell made by hdp-keys), each refusal
reason, the replay window, the key files' modes and paths."""
import os
import subprocess

import pytest

from localhdp import auth

PAYLOAD = bytes(range(256)) * 3 + b"request"


@pytest.fixture(scope="session")
def c_auth():
    path = os.path.join(os.environ.get("BUILD", os.path.join(os.path.dirname(__file__), "..", "..", "build")),
                        "tests", "bindings", "c_auth")
    assert os.access(path, os.X_OK), "%s is not built (make test builds it)" % path
    return path


@pytest.fixture()
def cell(tmp_path, root):
    """A fresh cell: hdp-keys init's key files and keyring."""
    keys = os.path.join(os.environ.get("BUILD", os.path.join(root, "build")), "runtime", "hdp-keys")
    subprocess.run([keys, "init", str(tmp_path / "cell")], check=True, capture_output=True)
    return tmp_path / "cell"


def key(cell, name):
    return auth.Key.load(str(cell / ("%s.key" % name)))


def verifier(cell, **kw):
    return auth.Verifier(auth.Keyring.load(str(cell / "keyring")), **kw)


def c_seal(c_auth, cell, name, channel, counter, tmp_path):
    (tmp_path / "in").write_bytes(PAYLOAD)
    subprocess.run([c_auth, "seal", str(cell / ("%s.key" % name)), channel, str(counter), str(tmp_path / "in"),
                    str(tmp_path / "out")], check=True)
    return (tmp_path / "out").read_bytes()


def c_open(c_auth, cell, channel, messages, tmp_path):
    """The C verifier's line for each message, opened in order by one verifier."""
    files = []
    for i, m in enumerate(messages):
        files.append(str(tmp_path / ("m%d" % i)))
        with open(files[-1], "wb") as f:
            f.write(m)
    out = subprocess.run([c_auth, "open", str(cell / "keyring"), channel] + files, check=True,
                         capture_output=True, text=True).stdout
    return out.splitlines()


# ---- byte compatibility with runtime/auth ------------------------------------------

def test_python_seals_the_bytes_c_seals(c_auth, cell, tmp_path):
    ours = auth.seal_counter(key(cell, "teacher"), 1234567890123, "HDP_REQUEST_BOW", PAYLOAD)
    assert ours == c_seal(c_auth, cell, "teacher", "HDP_REQUEST_BOW", 1234567890123, tmp_path)
    assert len(ours) == len(PAYLOAD) + auth.TRAILER_BYTES


def test_c_accepts_what_python_seals_once(c_auth, cell, tmp_path):
    sealer = auth.Sealer(key(cell, "teacher"))
    first, second = sealer.seal("ROBOT_TASK", PAYLOAD), sealer.seal("ROBOT_TASK", PAYLOAD)
    lines = c_open(c_auth, cell, "ROBOT_TASK", [first, second, first], tmp_path)
    counters = [int(line.split()[2]) for line in lines[:2]]
    assert lines[0].startswith("ok teacher ") and lines[0].endswith(" " + PAYLOAD.hex())
    assert lines[1].startswith("ok teacher ") and counters[1] > counters[0]
    assert lines[2] == "replayed"


def test_c_refuses_what_python_seals_wrongly(c_auth, cell, tmp_path):
    sealed = auth.Sealer(key(cell, "teacher")).seal("ROBOT_TASK", PAYLOAD)
    flipped = bytearray(sealed)
    flipped[3] ^= 1
    lines = c_open(c_auth, cell, "ROBOT_TASK", [bytes(flipped), PAYLOAD], tmp_path)
    assert lines == ["tampered with", "unsigned"]
    assert c_open(c_auth, cell, "ROBOT_SIM_CMD", [sealed], tmp_path) == ["sealed for another channel"]


def test_python_opens_what_c_seals(c_auth, cell, tmp_path):
    sealed = c_seal(c_auth, cell, "recognizer", "HDP_RESULT", 0, tmp_path)
    v = verifier(cell)
    payload, sender = v.open("HDP_RESULT", sealed)
    assert payload == PAYLOAD
    assert (sender.name, sender.rights) == ("recognizer", frozenset({"result", "share"}))
    with pytest.raises(auth.Refused) as e:
        v.open("HDP_RESULT", sealed)
    assert e.value.reason == "replayed"


# ---- each refusal, in robot_auth_open_msg's order -----------------------------------

def refusal(v, channel, data, **kw):
    with pytest.raises(auth.Refused) as e:
        v.open(channel, data, **kw)
    return e.value.reason


def test_unsigned_is_refused_unless_opened(cell):
    assert refusal(verifier(cell), "HDP_REQUEST_BOW", PAYLOAD) == "unsigned"
    assert refusal(verifier(cell), "HDP_REQUEST_BOW", b"short") == "unsigned"
    payload, sender = verifier(cell, open_rights={"ask"}).open("HDP_REQUEST_BOW", PAYLOAD)
    assert payload == PAYLOAD and (sender.id, sender.name) == (0, "anyone")
    assert refusal(verifier(cell, open_rights={"ask"}), "ROBOT_TASK", PAYLOAD) == "unsigned"


def test_unknown_key_is_refused(cell):
    stranger = auth.Key("stranger", 999, bytes(32))
    assert refusal(verifier(cell), "ROBOT_TASK", auth.Sealer(stranger).seal("ROBOT_TASK", PAYLOAD)) == "unknown key"


def test_revoked_key_is_refused(cell):
    teacher = key(cell, "teacher")
    sealed = auth.Sealer(teacher).seal("ROBOT_TASK", PAYLOAD)
    ring = auth.Keyring.load(str(cell / "keyring"))
    revoked = auth.Keyring(p._replace(revoked=True) if p.name == "teacher" else p for p in ring.principals)
    assert refusal(auth.Verifier(revoked), "ROBOT_TASK", sealed) == "revoked key"
    assert auth.Verifier(ring).open("ROBOT_TASK", sealed)[0] == PAYLOAD


def test_another_channel_is_refused(cell):
    sealed = auth.Sealer(key(cell, "user")).seal("ROBOT_SIM_CMD", PAYLOAD)
    assert refusal(verifier(cell), "ROBOT_TASK", sealed) == "sealed for another channel"


def test_a_role_without_the_right_is_refused(cell):
    scene = auth.Sealer(key(cell, "scene"))
    assert refusal(verifier(cell), "ROBOT_TASK", scene.seal("ROBOT_TASK", PAYLOAD)) == "not allowed for this operation"
    asks = scene.seal("HDP_REQUEST_BOW", PAYLOAD)
    assert refusal(verifier(cell), "HDP_REQUEST_BOW", asks, need={"task"}) == "not allowed for this operation"
    assert verifier(cell).open("HDP_REQUEST_BOW", asks, need={"teach"})[1].name == "scene"
    unknown = scene.seal("NOT_A_CHANNEL", PAYLOAD)
    assert refusal(verifier(cell), "NOT_A_CHANNEL", unknown) == "not allowed for this operation"


def test_a_replay_is_refused(cell):
    sealed = auth.Sealer(key(cell, "teacher")).seal("ROBOT_TASK", PAYLOAD)
    v = verifier(cell)
    v.open("ROBOT_TASK", sealed)
    assert refusal(v, "ROBOT_TASK", sealed) == "replayed"


@pytest.mark.parametrize("where", [0, len(PAYLOAD) - 1, len(PAYLOAD) + 8, len(PAYLOAD) + 24, len(PAYLOAD) + 55])
def test_a_changed_byte_is_tampering(cell, where):
    """In the message, the counter, the tag: refused, and its counter not taken."""
    sealed = auth.seal_counter(key(cell, "teacher"), 5000, "ROBOT_TASK", PAYLOAD)
    bad = bytearray(sealed)
    bad[where] ^= 0x40
    v = verifier(cell)
    assert refusal(v, "ROBOT_TASK", bytes(bad)) == "tampered with"
    assert v.open("ROBOT_TASK", sealed)[1].counter == 5000


def test_checks_run_in_the_c_order(cell):
    """A message wrong in every way after its id reads as the first check's verdict."""
    user = key(cell, "user")
    sealed = bytearray(auth.seal_counter(user, 1, "ROBOT_SIM_CMD", PAYLOAD))
    sealed[-1] ^= 1
    v = verifier(cell)
    assert refusal(v, "ROBOT_OBJECTS", bytes(sealed)) == "sealed for another channel"
    other = bytearray(auth.seal_counter(user, 1, "ROBOT_OBJECTS", PAYLOAD))
    other[-1] ^= 1
    assert refusal(v, "ROBOT_OBJECTS", bytes(other)) == "not allowed for this operation"
    v.open("ROBOT_SIM_CMD", auth.seal_counter(user, 7, "ROBOT_SIM_CMD", PAYLOAD))
    again = bytearray(auth.seal_counter(user, 7, "ROBOT_SIM_CMD", PAYLOAD))
    again[-1] ^= 1
    assert refusal(v, "ROBOT_SIM_CMD", bytes(again)) == "replayed"


# ---- the replay window (robot_auth_fresh_take) -----------------------------------------

def test_messages_crossing_in_flight_are_taken_in_either_order(cell):
    k, v = key(cell, "teacher"), verifier(cell)
    for c in (10, 12, 11, 9):
        assert v.open("ROBOT_TASK", auth.seal_counter(k, c, "ROBOT_TASK", PAYLOAD))[1].counter == c
    assert refusal(v, "ROBOT_TASK", auth.seal_counter(k, 11, "ROBOT_TASK", PAYLOAD)) == "replayed"


def test_a_full_window_raises_its_floor():
    f = auth.Fresh()
    assert all(f.take(c) for c in range(100, 100 + auth.WINDOW))
    assert f.take(50) and f.floor == 50          # older than the whole window: taken, the new floor
    assert not f.take(50) and not f.take(49)
    assert f.take(200) and f.floor == 100        # the lowest of the window drops to the floor
    assert not f.take(100) and not f.take(101) and f.take(150)


def test_the_sealer_counter_is_the_clock_and_rises_by_at_least_one(monkeypatch):
    """The realtime clock in microseconds; one more than the last when the clock stands still or goes back."""
    clock = iter([7_000_000_000, 7_000_000_000, 6_000_000_000, 9_000_000_000])
    monkeypatch.setattr(auth.time, "time_ns", lambda: next(clock))
    sealer = auth.Sealer(auth.Key("t", 1, bytes(32)))
    counters = [int.from_bytes(sealer.seal("ROBOT_TASK", b"")[8:16], "little") for _ in range(4)]
    assert counters == [7_000_000, 7_000_001, 7_000_002, 9_000_000]


# ---- key files --------------------------------------------------------------------------

def test_a_key_file_others_can_read_is_refused(cell):
    path = str(cell / "teacher.key")
    os.chmod(path, 0o640)
    with pytest.raises(auth.KeyFileError, match="mode 640 lets group or others read a secret key"):
        auth.Key.load(path)
    os.chmod(str(cell / "keyring"), 0o604)
    with pytest.raises(auth.KeyFileError, match="chmod 600"):
        auth.Keyring.load(str(cell / "keyring"))


def test_key_files_read_as_the_c_side_writes_them(cell):
    teacher = key(cell, "teacher")
    ring = auth.Keyring.load(str(cell / "keyring"))
    assert ring.by_id(teacher.id).key == teacher.key and ring.by_name("teacher").id == teacher.id
    assert ring.by_name("user").rights == frozenset({"ask", "teach", "task", "sim"})
    assert len(ring.principals) == 6


@pytest.mark.parametrize("text, why", [("name t\nid 0\nkey " + "00" * 32, ":2: expected"),
                                       ("name t\nid 3\nkey " + "0" * 63, ":3: expected"),
                                       ("name t\nid 3\n", "needs a name, an id and a key")])
def test_a_malformed_key_file_is_refused(tmp_path, text, why):
    path = tmp_path / "k.key"
    path.write_text(text)
    path.chmod(0o600)
    with pytest.raises(auth.KeyFileError, match=why):
        auth.Key.load(str(path))


def test_a_malformed_keyring_is_refused(tmp_path):
    path = tmp_path / "keyring"
    path.write_text("a 1 ask %s\nb 1 ask %s\n" % ("00" * 32, "11" * 32))
    path.chmod(0o600)
    with pytest.raises(auth.KeyFileError, match="listed twice"):
        auth.Keyring.load(str(path))
    path.write_text("a 1 ask,fly %s\n" % ("00" * 32))
    with pytest.raises(auth.KeyFileError, match=":1: expected"):
        auth.Keyring.load(str(path))


def test_key_paths_mirror_robot_auth_paths(monkeypatch):
    monkeypatch.delenv("HDP_KEY", raising=False)
    monkeypatch.delenv("HDP_KEYRING", raising=False)
    assert auth.key_paths() == (None, None)
    assert auth.key_paths("/c/t.key") == ("/c/t.key", "/c/keyring")
    assert auth.key_paths("t.key") == ("t.key", "keyring")
    monkeypatch.setenv("HDP_KEY", "/e/u.key")
    assert auth.key_paths() == ("/e/u.key", "/e/keyring")
    monkeypatch.setenv("HDP_KEYRING", "/r/ring")
    assert auth.key_paths() == ("/e/u.key", "/r/ring")
    assert auth.key_paths("/a/b.key", "/x/y") == ("/a/b.key", "/x/y")


def test_start_refuses_no_key_and_opens_a_cell(cell, monkeypatch):
    monkeypatch.delenv("HDP_KEY", raising=False)
    monkeypatch.delenv("HDP_KEYRING", raising=False)
    with pytest.raises(auth.KeyFileError, match="no key file: pass --key FILE or set HDP_KEY"):
        auth.start()
    monkeypatch.setenv("HDP_KEY", str(cell / "teacher.key"))
    sealer, v = auth.start()
    assert v.open("ROBOT_TASK", sealer.seal("ROBOT_TASK", PAYLOAD))[1].name == "teacher"
