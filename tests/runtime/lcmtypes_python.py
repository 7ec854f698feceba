"""The generated Python types (build/lcmtypes/python) against the C recognizer.

A minimal LCM UDP-multicast peer (the udpm wire format for messages that fit
one datagram: "LC02" magic, sequence number, channel, NUL, payload), so that
no Python LCM binding is needed. Run by test_lcmtypes_python.sh inside a
private network namespace with a recognizer already listening. Prints one
PASS / FAIL line per test.
"""
import socket
import struct
import sys
import time

sys.path.insert(0, sys.argv[1])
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


SEQ = [0]


def publish(s, channel, payload):
    SEQ[0] += 1
    s.sendto(struct.pack(">II", MAGIC, SEQ[0]) + channel.encode() + b"\0" + payload, (GROUP, PORT))


def wait_for(s, channel, decode, match, seconds=2.0):
    end = time.time() + seconds
    while time.time() < end:
        try:
            data = s.recv(65536)
        except socket.timeout:
            continue
        if len(data) < 8 or struct.unpack(">I", data[:4])[0] != MAGIC:
            continue
        name, _, payload = data[8:].partition(b"\0")
        if name.decode() == channel:
            msg = decode(payload)
            if match(msg):
                return msg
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
    for i, (w, c) in enumerate(words):
        r.view.ids[i] = w
        r.view.counts[i] = float(c)
    return r.encode()


def call(s, op, label, request_id, words):
    for _ in range(3):
        publish(s, "HDP_REQUEST_BOW", request(op, label, request_id, words))
        got = wait_for(s, "HDP_RESULT", hdpmsg.result_t.decode,
                       lambda m: m.client_id == CLIENT and m.request_id == request_id)
        if got:
            return got
    return None


def check(name, ok, why):
    print(("PASS %s" % name) if ok else ("FAIL %s: %s" % (name, why)))
    sys.stdout.flush()
    return ok


def main():
    s = open_socket()
    mug = [(1, 4), (5, 2), (9, 7), (20, 1)]
    pan = [(40, 3), (41, 5), (60, 2), (77, 4)]
    ok = True
    r1 = call(s, hdpmsg.request_header_t.OP_TEACH, "mug", 1, mug)
    r2 = call(s, hdpmsg.request_header_t.OP_TEACH, "pan", 2, pan)
    ok &= check("python_teach_is_acknowledged",
                r1 is not None and r2 is not None and r1.status == hdpmsg.result_t.STATUS_OK
                and text(r1.label) == "mug" and r2.journal_seq == 2,
                "results %r %r" % (r1 and text(r1.reason), r2 and text(r2.reason)))
    a = call(s, hdpmsg.request_header_t.OP_ASK, "", 3, [(1, 3), (9, 6), (20, 1)])
    ok &= check("python_ask_gets_ranked_labels",
                a is not None and a.status == 0 and a.n_ranked == 2
                and text(a.label) == text(a.ranked_labels[0]) and a.scores[0] >= a.scores[1]
                and sorted(text(x) for x in a.ranked_labels[:2]) == ["mug", "pan"],
                "result %r" % ((a and (text(a.label), a.n_ranked, text(a.reason))),))
    bad = call(s, 9, "mug", 4, mug)
    ok &= check("python_bad_op_is_rejected_with_reason",
                bad is not None and bad.status == hdpmsg.result_t.STATUS_REJECTED
                and "op 9" in text(bad.reason), "result %r" % (bad and text(bad.reason)))
    q = hdpmsg.status_request_t()
    q.client_id, q.request_id = CLIENT, 5
    publish(s, "HDP_STATUS_REQUEST", q.encode())
    st = wait_for(s, "HDP_STATUS", hdpmsg.model_status_t.decode,
                  lambda m: m.client_id == CLIENT and m.request_id == 5)
    ok &= check("python_status_lists_the_categories",
                st is not None and st.n_categories == 2 and st.journal_seq == 2
                and sorted(text(c.label) for c in st.categories) == ["mug", "pan"],
                "status %r" % (st and st.n_categories))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
