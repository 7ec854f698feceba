"""What a person does to a running recognizer's knowledge, from Python, over
LCM (issue 31, docs/fleet.md): forget a label, undo its last teach or correct,
rename it, list what the robot knows. The same requests as `hdp-teacher
forget|undo|rename|list`, sealed with the person's key (localhdp.auth) and
answered by the recognizer only after the change is journaled; the fleet then
shares it like a teach.

    from localhdp import fleet
    robot = fleet.Client(url="udpm://239.255.76.67:7701?ttl=0")   # $HDP_KEY
    robot.forget("cup")                       # raises fleet.Refused with the reason
    robot.rename("mug", "cup"); robot.undo("cup")
    for entry in robot.list(): print(entry["label"], entry["views_taught"])

Needs the generated message types (package hdpmsg, build/lcmtypes/python, on
sys.path) and only the standard library otherwise: a minimal LCM UDP
multicast peer for messages that fit one datagram ("LC02" framing).
"""
import socket
import struct
import time

try:
    from . import auth
except ImportError:  # loaded from a checkout's bindings/python/localhdp as a plain module
    import auth
import hdpmsg

__all__ = ["Client", "Refused", "NoReply"]

_MAGIC = 0x4C433032
OP_FORGET, OP_UNDO, OP_RENAME, OP_LIST = 1, 2, 3, 4


class Refused(Exception):
    """The recognizer refused the request: .status and .reason are its result's."""

    def __init__(self, status, reason):
        self.status, self.reason = status, reason
        super().__init__("refused (status %d): %s" % (status, reason))


class NoReply(Exception):
    """No answer from a recognizer within the timeout, after every try."""


def _text(int8s):
    return bytes(b & 0xFF for b in int8s).split(b"\0", 1)[0].decode()


def _fixed(text, n):
    raw = text.encode()
    if len(raw) >= n:
        raise ValueError("%r is longer than %d bytes" % (text, n - 1))
    return [b - 256 if b > 127 else b for b in raw + b"\0" * (n - len(raw))]


def _parse_url(url):
    """(group, port) of a udpm:// URL; LCM's default without one."""
    if not url:
        return "239.255.76.67", 7667
    if not url.startswith("udpm://"):
        raise ValueError("only udpm:// URLs: %r" % url)
    host, _, port = url[len("udpm://"):].split("?", 1)[0].partition(":")
    return host, int(port or 7667)


class Client:
    """One person's client of one recognizer (its request URL)."""

    def __init__(self, url="", key=None, keyring=None, timeout=2.0, tries=3, client_id=None):
        self.sealer, self.verifier = auth.start(key, keyring)
        self.group, self.port = _parse_url(url)
        self.timeout, self.tries = timeout, tries
        self.client_id = client_id or (int.from_bytes(struct.pack(">d", time.time()), "big") >> 2) | 1
        self.next_request, self.seq = 1, 0
        s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM, socket.IPPROTO_UDP)
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEPORT, 1)
        s.bind(("", self.port))
        s.setsockopt(socket.IPPROTO_IP, socket.IP_ADD_MEMBERSHIP,
                     socket.inet_aton(self.group) + socket.inet_aton("0.0.0.0"))
        s.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_TTL, 0)
        s.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_LOOP, 1)
        s.settimeout(0.1)
        self.sock = s

    def close(self):
        self.sock.close()

    def _send(self, channel, data):
        self.seq += 1
        self.sock.sendto(struct.pack(">II", _MAGIC, self.seq) + channel.encode() + b"\0" + data,
                         (self.group, self.port))

    def _wait(self, channel, decode, request_id):
        end = time.time() + self.timeout
        while time.time() < end:
            try:
                data = self.sock.recv(65536)
            except socket.timeout:
                continue
            if len(data) < 8 or struct.unpack(">I", data[:4])[0] != _MAGIC:
                continue
            name, _, data = data[8:].partition(b"\0")
            if name.decode(errors="replace") != channel:
                continue
            try:
                payload, _ = self.verifier.open(channel, data)
            except auth.Refused:
                continue
            m = decode(payload)
            if m.client_id == self.client_id and m.request_id == request_id:
                return m
        return None

    def _call(self, op, label="", new_label="", channel="HDP_RESULT", decode=hdpmsg.result_t.decode):
        q = hdpmsg.fleet_request_t()
        q.utime = int(time.time() * 1e6)
        q.client_id, q.request_id, q.op = self.client_id, self.next_request, op
        q.label, q.new_label = _fixed(label, 32), _fixed(new_label, 32)
        self.next_request += 1
        for _ in range(self.tries):  # a retry keeps its request id: answered again, applied once
            self._send("HDP_FLEET_REQUEST", self.sealer.seal("HDP_FLEET_REQUEST", q.encode()))
            got = self._wait(channel, decode, q.request_id)
            if got is not None:
                return got
        raise NoReply("no answer on %s from the recognizer at udpm://%s:%d" % (channel, self.group, self.port))

    def _change(self, op, label, new_label=""):
        r = self._call(op, label, new_label)
        if r.status != 0:
            raise Refused(r.status, _text(r.reason))
        return r.journal_seq

    def forget(self, label):
        """Forgets label here and in the fleet; the journal's change number."""
        return self._change(OP_FORGET, label)

    def undo(self, label):
        """Takes back the last teach or correct, when it was of label."""
        return self._change(OP_UNDO, label)

    def rename(self, label, new_label):
        return self._change(OP_RENAME, label, new_label)

    def list(self):
        """Every label, known or forgotten, as dicts (fleet_entry_t's fields)."""
        m = self._call(OP_LIST, channel="HDP_FLEET_LIST", decode=hdpmsg.fleet_list_t.decode)
        out = []
        for e in m.entries[:m.n]:
            out.append({"label": _text(e.label), "state": "known" if e.state == 1 else "forgotten",
                        "version": e.version, "origin": e.origin, "first_taught_by": _text(e.first_taught_by),
                        "renamed_to": _text(e.renamed_to), "views_taught": e.views_taught,
                        "corrections": e.corrections, "views_stored": e.views_stored,
                        "views_imported": e.views_imported, "imports": e.imports, "changed_ms": e.changed_ms})
        return out
