"""The cell's authenticated LCM envelope from Python (runtime/include/robot/auth.h).

    from localhdp import auth
    sealer, verifier = auth.start()                 # $HDP_KEY, the keyring beside it
    lcm_publish("HDP_REQUEST_BOW", sealer.seal("HDP_REQUEST_BOW", request.encode()))
    payload, sender = verifier.open("HDP_RESULT", data)  # raises auth.Refused

A sealed message is the encoded LCM message and a trailer of TRAILER_BYTES:
"HDA1" | u32 LE principal id | u64 LE counter | BLAKE2b-64 of the channel |
HMAC-SHA-512-256 (libsodium's crypto_auth) under the principal's key over
u8 len(channel) | channel | message | the trailer's first 24 bytes. The
checks, their order and the replay window are those of runtime/auth/auth.c,
byte for byte. Only the standard library (hmac, hashlib): this module
imports without localhdp's compiled core, so a script on a checkout can load
it from bindings/python/localhdp.
"""
import collections
import hashlib
import hmac
import os
import re
import struct
import threading
import time

__all__ = ["Key", "Keyring", "Principal", "Sender", "Sealer", "Verifier", "Fresh", "Refused", "KeyFileError",
           "RIGHTS", "CHANNELS", "channel_rights", "parse_rights", "seal_counter", "key_paths", "start"]

MAGIC = b"HDA1"
KEY_BYTES = 32
TAG_BYTES = 32
TRAILER_BYTES = 56
WINDOW = 32            # accepted counters remembered per principal
CHANNEL_MAX = 64       # bytes of a channel name, NUL included
MAX_PRINCIPALS = 64

RIGHTS = ("ask", "teach", "task", "sim", "look", "result", "objects", "sense", "status", "drive", "feedback", "share")

# Who may publish on each channel (CHANNELS[] in runtime/auth/auth.c).
CHANNELS = {
    "HDP_REQUEST_BOW": frozenset({"ask", "teach"}),
    "HDP_REQUEST_CLOUD": frozenset({"ask", "teach"}),
    "HDP_STATUS_REQUEST": frozenset({"ask"}),
    "HDP_RESULT": frozenset({"result"}),
    "HDP_STATUS": frozenset({"result"}),
    "ROBOT_TEACH": frozenset({"teach"}),
    "ROBOT_TASK": frozenset({"task"}),
    "ROBOT_SIM_CMD": frozenset({"sim"}),
    "ROBOT_LOOK": frozenset({"look"}),
    "ROBOT_OBJECTS": frozenset({"objects"}),
    "ROBOT_FUSION": frozenset({"objects"}),
    "ROBOT_SIM_STATE": frozenset({"sense"}),
    "ROBOT_SCENE_CLOUD": frozenset({"sense"}),
    "ROBOT_SCENE_CLOUD_SIDE": frozenset({"sense"}),
    "ROBOT_TASK_STATUS": frozenset({"status"}),
    "HDP_FLEET": frozenset({"share"}),
    "HDP_FLEET_SYNC": frozenset({"share"}),
    "HDP_FLEET_REQUEST": frozenset({"ask", "teach"}),
    "HDP_FLEET_LIST": frozenset({"result"}),
}

_NAME = re.compile(r"[-_.0-9A-Za-z]{1,31}\Z")
_HEX_KEY = re.compile(r"[0-9a-fA-F]{%d}\Z" % (2 * KEY_BYTES))
_ID = re.compile(r"[0-9]+\Z")

Principal = collections.namedtuple("Principal", "name id rights revoked key")
Principal.__doc__ = "One line of the keyring: rights a frozenset of RIGHTS, revoked a bool, key 32 bytes."
Sender = collections.namedtuple("Sender", "id name rights counter")
Sender.__doc__ = "Who sent a verified message; id 0 and name 'anyone' when unsigned and let through."


class KeyFileError(ValueError):
    """A key file or keyring refused: readable by group or others, or malformed."""


class Refused(Exception):
    """A message refused: .reason is the C side's verdict text (robot_auth_verdict_str)."""

    def __init__(self, reason, channel, sender):
        self.reason, self.channel, self.sender = reason, channel, sender
        super().__init__("refused a message on %s from %s: %s" % (channel, sender, reason))


def channel_rights(channel):
    """The rights of which one may publish on channel; empty for a channel the cell does not know."""
    return CHANNELS.get(channel, frozenset())


def parse_rights(text):
    """'ask,teach' (or '-' for none) as a frozenset; KeyFileError for an unknown word."""
    words = [] if text == "-" else text.split(",")
    bad = [w for w in words if w not in RIGHTS]
    if bad:
        raise KeyFileError("unknown right %r (rights: %s)" % (bad[0], ",".join(RIGHTS)))
    return frozenset(words)


def _read_private(path):
    """The lines of path, refused when group or others may read it."""
    with open(path, "rb") as f:
        mode = os.fstat(f.fileno()).st_mode
        if mode & 0o077:
            raise KeyFileError("%s: mode %03o lets group or others read a secret key; chmod 600 it"
                               % (path, mode & 0o777))
        return f.read().decode("utf-8", "replace").splitlines()


def _content(lines):
    """(line number, words) of each line that is not blank or a comment."""
    for n, line in enumerate(lines, 1):
        if line.strip() and not line.startswith("#"):
            yield n, line.split()


def _id(text):
    v = int(text) if _ID.match(text) else 0
    if not 0 < v < 1 << 32:
        raise ValueError(text)
    return v


def _key_bytes(text):
    if not _HEX_KEY.match(text):
        raise ValueError(text)
    return bytes.fromhex(text)


def _name(text):
    if not _NAME.match(text):
        raise ValueError(text)
    return text


class Key:
    """One principal's secret key, as its key file holds it."""
    _FIELDS = {"name": _name, "id": _id, "key": _key_bytes}

    def __init__(self, name, id, key):
        if len(key) != KEY_BYTES or not 0 < id < 1 << 32:
            raise ValueError("a key is %d bytes and an id 1..2^32-1" % KEY_BYTES)
        self.name, self.id, self.key = name, id, bytes(key)

    @classmethod
    def load(cls, path):
        """Reads a key file (`name N`, `id N`, `key <64 hex>`); refused when group or others may read it."""
        have = {}
        for n, words in _content(_read_private(path)):
            try:
                have[words[0]] = cls._FIELDS[words[0]](words[1])
            except (KeyError, IndexError, ValueError):
                raise KeyFileError("%s:%d: expected name, id (1..2^32-1) or key (64 hex digits)"
                                   % (path, n)) from None
        if len(have) != 3:
            raise KeyFileError("%s: a key file needs a name, an id and a key" % path)
        return cls(have["name"], have["id"], have["key"])

    def __repr__(self):
        return "<localhdp.auth.Key %s id %d>" % (self.name, self.id)


class Keyring:
    """The cell's keyring: each principal's id, rights and key."""

    def __init__(self, principals):
        self.principals = list(principals)
        self._by_id = {p.id: p for p in self.principals}
        names = {p.name for p in self.principals}
        if len(self._by_id) != len(self.principals) or len(names) != len(self.principals):
            raise KeyFileError("a name or an id is listed twice")
        if len(self.principals) > MAX_PRINCIPALS:
            raise KeyFileError("more than %d principals" % MAX_PRINCIPALS)

    @classmethod
    def load(cls, path):
        """Reads a keyring (lines `name id rights keyhex`, rights a comma list or `revoked`);
        refused when group or others may read it."""
        out = []
        for n, words in _content(_read_private(path)):
            try:
                out.append(_principal(words))
            except (IndexError, ValueError):
                raise KeyFileError("%s:%d: expected \"name id rights key\" (rights: ask,teach,... or revoked)"
                                   % (path, n)) from None
        try:
            return cls(out)
        except KeyFileError as e:
            raise KeyFileError("%s: %s" % (path, e)) from None

    def by_id(self, id):
        return self._by_id.get(id)

    def by_name(self, name):
        return next((p for p in self.principals if p.name == name), None)


def _principal(words):
    revoked = words[2] == "revoked"
    rights = frozenset() if revoked else parse_rights(words[2])
    return Principal(_name(words[0]), _id(words[1]), rights, revoked, _key_bytes(words[3]))


def _channel_id(channel):
    return hashlib.blake2b(channel, digest_size=8).digest()


def _tag(key, channel, message, head):
    mac = hmac.new(key, bytes([len(channel)]) + channel, hashlib.sha512)
    mac.update(message)
    mac.update(head)
    return mac.digest()[:TAG_BYTES]


def _channel_bytes(channel):
    raw = channel.encode()
    if len(raw) >= CHANNEL_MAX:
        raise ValueError("a channel name is at most %d bytes: %r" % (CHANNEL_MAX - 1, channel))
    return raw


def seal_counter(key, counter, channel, payload):
    """payload (an encoded LCM message) sealed by key with an explicit counter (tests, replays)."""
    raw = _channel_bytes(channel)
    head = MAGIC + struct.pack("<IQ", key.id, counter) + _channel_id(raw)
    return bytes(payload) + head + _tag(key.key, raw, payload, head)


class Sealer:
    """Seals messages as one principal; the counter is the realtime clock in
    microseconds, forced to rise by at least 1 per message. Thread-safe."""

    def __init__(self, key):
        self.key, self.last_counter = key, 0
        self._lock = threading.Lock()

    def _next(self):
        with self._lock:
            self.last_counter = max(time.time_ns() // 1000, self.last_counter + 1)
            return self.last_counter

    def seal(self, channel, payload):
        return seal_counter(self.key, self._next(), channel, payload)


class Fresh:
    """A receiver's freshness for one principal: a floor and the WINDOW
    highest counters accepted above it (robot_auth_fresh_take)."""

    def __init__(self):
        self.floor, self.seen = 0, []

    def fresh(self, counter):
        return counter > self.floor and counter not in self.seen

    def take(self, counter):
        """True when counter is fresh, and records it."""
        if not self.fresh(counter):
            return False
        if len(self.seen) < WINDOW:
            self.seen.append(counter)
            return True
        lo = self.seen.index(min(self.seen))
        if counter < self.seen[lo]:
            self.floor = counter  # older than the whole window: taken, and the window's new floor
        else:
            self.floor, self.seen[lo] = self.seen[lo], counter
        return True


class Verifier:
    """Opens sealed messages against a keyring: the checks of robot_auth_open_msg
    in its order. open_rights: rights granted to unsigned messages (none)."""

    def __init__(self, keyring, open_rights=()):
        self.keyring, self.open_rights = keyring, frozenset(open_rights)
        self.fresh = {}  # principal id -> Fresh

    def open(self, channel, data, need=None):
        """(payload, Sender) of a message that passes every check, else Refused.
        need: the rights of which one suffices (default: the channel's)."""
        need = channel_rights(channel) if need is None else frozenset(need)
        data = bytes(data)
        if len(data) < TRAILER_BYTES or data[-TRAILER_BYTES:-TRAILER_BYTES + 4] != MAGIC:
            return self._unsigned(channel, data, need)
        msg, head, tag = data[:-TRAILER_BYTES], data[-TRAILER_BYTES:-TAG_BYTES], data[-TAG_BYTES:]
        pid, counter = struct.unpack("<IQ", head[4:16])
        p = self.keyring.by_id(pid)
        if p is None:
            raise Refused("unknown key", channel, "an unknown principal")
        fresh = self.fresh.setdefault(pid, Fresh())
        reason = self._check(p, fresh, channel.encode(), need, msg, head, tag)
        if reason:
            raise Refused(reason, channel, p.name)
        fresh.take(counter)
        return msg, Sender(p.id, p.name, p.rights, counter)

    @staticmethod
    def _check(p, fresh, channel, need, msg, head, tag):
        """The first check a message of p fails, in robot_auth_open_msg's order, or None."""
        if p.revoked:
            return "revoked key"
        if not hmac.compare_digest(head[16:], _channel_id(channel)):
            return "sealed for another channel"
        if not p.rights & need:
            return "not allowed for this operation"
        if not fresh.fresh(struct.unpack("<Q", head[8:16])[0]):
            return "replayed"
        if not hmac.compare_digest(tag, _tag(p.key, channel, msg, head)):
            return "tampered with"
        return None

    def _unsigned(self, channel, data, need):
        if not self.open_rights & need:
            raise Refused("unsigned", channel, "an unsigned sender")
        return data, Sender(0, "anyone", self.open_rights, 0)


def key_paths(key=None, keyring=None):
    """(key file or None, keyring or None) as robot_auth_paths finds them: key,
    else $HDP_KEY; keyring, else $HDP_KEYRING, else `keyring` beside the key file."""
    key = key or os.environ.get("HDP_KEY") or None
    ring = keyring or os.environ.get("HDP_KEYRING") or None
    if not ring and key:
        ring = key[:key.rfind("/") + 1] + "keyring"
    return key, ring


def start(key=None, keyring=None, open_rights=()):
    """(Sealer, Verifier) of a client from --key / --keyring style arguments
    (either may be None: key_paths), as robot_auth_start: no key is refused."""
    key_path, ring_path = key_paths(key, keyring)
    if not key_path:
        raise KeyFileError("no key file: pass --key FILE or set HDP_KEY (`hdp-keys init DIR` makes a "
                           "cell's keys; docs/security.md)")
    return Sealer(Key.load(key_path)), Verifier(Keyring.load(ring_path), open_rights)
