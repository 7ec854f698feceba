"""The generated Python types (build/lcmtypes/python) against the C recognizer,
through the cell's authenticated envelope (localhdp.auth).

A minimal LCM UDP-multicast peer (the udpm wire format for messages that fit
one datagram: "LC02" magic, sequence number, channel, NUL, payload), so that
no Python LCM binding is needed. Run by test_lcmtypes_python.sh inside a
private network namespace with a recognizer already listening. Every request
is sealed with the client's key (--key FILE, else $HDP_KEY, as the C tools
take it) and every answer verified as the recognizer's. Prints one PASS /
FAIL line per test.

Usage: lcmtypes_python.py LCMTYPES_PYTHON_DIR [--key FILE] [--keyring FILE]
"""
import argparse
import os
import socket
import struct
import sys
import time

sys.path.insert(0, sys.argv[1])
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "bindings", "python",
                                "localhdp"))
import auth  # noqa: E402  (localhdp.auth: the standard library only, no compiled core needed)
import hdpmsg  # noqa: E402

GROUP, PORT, MAGIC = "239.255.76.67", 7667, 0x4C433032
CLIENT = 4242


def open_socket():
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM, socket.IPPROTO_UDP)
    s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEPORT, 1)
    s.bind(("", PORT))
    s.setsockopt(socket.IPPROTO_IP, socket.IP_ADD_MEMBERSHIP,
                 socket.inet_aton(GROUP) + socket.inet_aton("0.0.0.0"))
    s.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_TTL, 0)
    s.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_LOOP, 1)
    s.settimeout(0.2)
    return s


class Peer:
    """The client on LCM: sends sealed with its key, hears only what the recognizer sealed."""

    def __init__(self, sealer, verifier):
        self.s, self.sealer, self.verifier, self.seq = open_socket(), sealer, verifier, 0
        self.sent = []       # the sealed bytes of every publish, in order
        self.unverified = 0  # answers on our channels that failed verification

    def send(self, channel, data):
        self.seq += 1
        self.s.sendto(struct.pack(">II", MAGIC, self.seq) + channel.encode() + b"\0" + data, (GROUP, PORT))

    def publish(self, channel, payload):
        self.sent.append(self.sealer.seal(channel, payload))
        self.send(channel, self.sent[-1])

    def _verified(self, channel, data):
        try:
            payload, sender = self.verifier.open(channel, data)
        except auth.Refused:
            self.unverified += 1
            return None
        return payload if sender.name == "recognizer" else None

    def wait_for(self, channel, decode, match, seconds=2.0):
        end = time.time() + seconds
        while time.time() < end:
            try:
                data = self.s.recv(65536)
            except socket.timeout:
                continue
            if len(data) < 8 or struct.unpack(">I", data[:4])[0] != MAGIC:
                continue
            name, _, data = data[8:].partition(b"\0")
            payload = self._verified(channel, data) if name.decode() == channel else None
            if payload is not None and match(decode(payload)):
                return decode(payload)
        return None


def text(int8s):
    raw = bytes(b & 0xFF for b in int8s)
    return raw.split(b"\0", 1)[0].decode()


def label_bytes(label):
    raw = list(label.encode()) + [0] * (32 - len(label))
    return [b - 256 if b > 127 else b for b in raw]


def request(op, label, request_id, words):
    r = hdpmsg.request_bow_t()
    r.header.utime = int(time.time() * 1e6)
    r.header.client_id = CLIENT
    r.header.request_id = request_id
    r.header.op = op
    r.header.label = label_bytes(label)
    r.view.n = len(words)
    r.view.ids = [w for w, _ in words]
    r.view.counts = [float(c) for _, c in words]
    return r.encode()


def call(peer, op, label, request_id, words):
    for _ in range(3):
        peer.publish("HDP_REQUEST_BOW", request(op, label, request_id, words))
        got = peer.wait_for("HDP_RESULT", hdpmsg.result_t.decode,
                            lambda m: m.client_id == CLIENT and m.request_id == request_id)
        if got:
            return got
    return None


def check(name, ok, why):
    print(("PASS %s" % name) if ok else ("FAIL %s: %s" % (name, why)))
    sys.stdout.flush()
    return ok


def forged_teaches(peer, words):
    """Teaches of "forged" unsealed (10), sealed by a key the cell does not
    know (11), tampered with (12), and a replay of the first teach sent (1):
    True when none of them is answered."""
    teach = hdpmsg.request_header_t.OP_TEACH
    stranger = auth.Sealer(auth.Key("stranger", 999, bytes(32)))
    tampered = bytearray(peer.sealer.seal("HDP_REQUEST_BOW", request(teach, "forged", 12, words)))
    tampered[60] ^= 1
    for data in (request(teach, "forged", 10, words),
                 stranger.seal("HDP_REQUEST_BOW", request(teach, "forged", 11, words)), bytes(tampered),
                 peer.sent[0]):
        peer.send("HDP_REQUEST_BOW", data)
    return peer.wait_for("HDP_RESULT", hdpmsg.result_t.decode,
                         lambda m: m.client_id == CLIENT and m.request_id in (1, 10, 11, 12), 1.0) is None


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("lcmtypes")
    ap.add_argument("--key", help="this client's key file (default $HDP_KEY)")
    ap.add_argument("--keyring", help="the cell's keyring (default $HDP_KEYRING, else beside the key)")
    args = ap.parse_args()
    peer = Peer(*auth.start(args.key, args.keyring))
    mug = [(1, 4), (5, 2), (9, 7), (20, 1)]
    pan = [(40, 3), (41, 5), (60, 2), (77, 4)]
    ok = True
    r1 = call(peer, hdpmsg.request_header_t.OP_TEACH, "mug", 1, mug)
    r2 = call(peer, hdpmsg.request_header_t.OP_TEACH, "pan", 2, pan)
    ok &= check("python_sealed_teach_is_acknowledged_by_the_recognizer",
                r1 is not None and r2 is not None and r1.status == hdpmsg.result_t.STATUS_OK
                and text(r1.label) == "mug" and r2.journal_seq == 2,
                "results %r %r" % (r1 and text(r1.reason), r2 and text(r2.reason)))
    a = call(peer, hdpmsg.request_header_t.OP_ASK, "", 3, [(1, 3), (9, 6), (20, 1)])
    ok &= check("python_ask_gets_ranked_labels",
                a is not None and a.status == 0 and a.n_ranked == 2
                and text(a.label) == text(a.ranked_labels[0]) and a.scores[0] >= a.scores[1]
                and sorted(text(x) for x in a.ranked_labels[:2]) == ["mug", "pan"],
                "result %r" % ((a and (text(a.label), a.n_ranked, text(a.reason))),))
    bad = call(peer, 9, "mug", 4, mug)
    ok &= check("python_bad_op_is_rejected_with_reason",
                bad is not None and bad.status == hdpmsg.result_t.STATUS_REJECTED
                and "op 9" in text(bad.reason), "result %r" % (bad and text(bad.reason)))
    ok &= check("python_forged_tampered_and_replayed_teaches_get_no_answer", forged_teaches(peer, pan),
                "the recognizer answered one")
    q = hdpmsg.status_request_t()
    q.client_id, q.request_id = CLIENT, 5
    peer.publish("HDP_STATUS_REQUEST", q.encode())
    st = peer.wait_for("HDP_STATUS", hdpmsg.model_status_t.decode,
                       lambda m: m.client_id == CLIENT and m.request_id == 5)
    ok &= check("python_status_lists_the_categories_and_nothing_forged",
                st is not None and st.n_categories == 2 and st.journal_seq == 2
                and sorted(text(c.label) for c in st.categories) == ["mug", "pan"],
                "status %r" % (st and st.n_categories))
    ok &= check("python_every_answer_verifies_as_the_recognizers", peer.unverified == 0,
                "%d answers failed verification" % peer.unverified)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
