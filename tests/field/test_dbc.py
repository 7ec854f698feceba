#!/usr/bin/env python3
"""runtime/can/ur5e.dbc against the project's codec (issue 15, item 4).

1. Every frame `hdp-can frames` makes with the codec (every kind, every node,
   both ends of every range) is decoded by cantools with the DBC, and every
   signal is compared with the codec's own values.
2. The same messages are encoded by cantools from their signals (the CRC-8
   computed here from docs/can-protocol.md), and `hdp-can decode` must accept
   every frame and give back the values; frames with a wrong CRC, length or
   an out-of-range value made by cantools must be refused with the reason.
Usage: test_dbc.py ROBOT_CAN_BIN DBC_FILE"""
import subprocess
import sys

import cantools

KIND_PREFIX = {"sync": "SYNC", "command": "COMMAND_", "state": "STATE_", "heartbeat": "HEARTBEAT_",
               "emcy": "EMCY_"}
failures = 0


def verdict(name, ok, why=""):
    global failures
    print("PASS %s" % name if ok else "FAIL %s: %s" % (name, why))
    failures += 0 if ok else 1


def crc8(can_id, data):
    crc = 0xFF
    for b in bytes([can_id & 0xFF, can_id >> 8]) + bytes(data):
        crc ^= b
        for _ in range(8):
            crc = ((crc << 1) ^ 0x1D) & 0xFF if crc & 0x80 else (crc << 1) & 0xFF
    return crc ^ 0xFF


def expected_signals(kind, seq, pos, vel, flags, nmt, emcy):
    """The DBC's signals for a codec message (physical values)."""
    if kind == "sync":
        return {"Seq": seq}
    if kind == "heartbeat":
        return {"NMTState": nmt}
    if kind == "emcy":
        return {"ErrorCode": emcy, "Seq": seq}
    if kind == "command":
        return {"TargetPosition": pos, "FeedForwardVelocity": vel, "CtlEnable": flags & 1,
                "CtlFaultReset": flags >> 1 & 1, "CtlReserved": flags >> 2, "Seq": seq}
    return {"ActualPosition": pos, "ActualVelocity": vel, "StEnabled": flags & 1, "StFault": flags >> 1 & 1,
            "StHolding": flags >> 2 & 1, "StGrasped": flags >> 3 & 1, "StReserved": flags >> 4, "Seq": seq}


def close(a, b):
    return abs(float(a) - float(b)) <= 1e-9 + 1e-12 * abs(float(b))


def main():
    tool, dbc_path = sys.argv[1], sys.argv[2]
    db = cantools.database.load_file(dbc_path)
    rows = []
    for line in subprocess.run([tool, "frames"], check=True, capture_output=True, text=True).stdout.splitlines():
        frame, fields = line.split("\t")
        f = fields.split()
        rows.append((frame, f[0], int(f[1]), int(f[2]), float(f[3]), float(f[4]), int(f[5]), int(f[6]), int(f[7])))
    kinds = {r[1] for r in rows}
    verdict("dbc_codec_makes_every_kind", kinds == set(KIND_PREFIX) and len(rows) >= 30,
            "kinds %s, %d frames" % (sorted(kinds), len(rows)))
    covered, bad = set(), []
    for frame, kind, node, seq, pos, vel, flags, nmt, emcy in rows:
        can_id, data = int(frame.split("#")[0], 16), bytes.fromhex(frame.split("#")[1])
        msg = db.get_message_by_frame_id(can_id)
        covered.add(msg.name)
        if not msg.name.startswith(KIND_PREFIX[kind]) or msg.length != len(data):
            bad.append("%s is %s (%d bytes) in the DBC" % (frame, msg.name, msg.length))
            continue
        got = msg.decode(data, decode_choices=False)
        want = dict(expected_signals(kind, seq, pos, vel, flags, nmt, emcy), CRC=data[-1])
        if set(got) != set(want):
            bad.append("%s: signals %s, want %s" % (frame, sorted(got), sorted(want)))
        bad += ["%s %s: dbc %r codec %r" % (frame, k, got.get(k), v) for k, v in want.items()
                if k in got and not close(got[k], v)]
        if crc8(can_id, data[:-1]) != data[-1]:
            bad.append("%s: CRC-8 of docs/can-protocol.md is %02X" % (frame, crc8(can_id, data[:-1])))
    verdict("dbc_decodes_codec_frames_signal_by_signal (%d frames)" % len(rows), not bad, "; ".join(bad[:5]))
    missing = sorted(m.name for m in db.messages if m.name not in covered)
    verdict("dbc_every_message_seen_from_the_codec (%d messages)" % len(db.messages), not missing,
            "never made by the codec: %s" % missing)

    # cantools encodes, the codec decodes
    lines, want = [], []
    for frame, kind, node, seq, pos, vel, flags, nmt, emcy in rows:
        msg = db.get_message_by_frame_id(int(frame.split("#")[0], 16))
        sig = expected_signals(kind, seq, pos, vel, flags, nmt, emcy)
        body = msg.encode(dict(sig, CRC=0))[:-1]
        data = body + bytes([crc8(msg.frame_id, body)])
        lines.append("%03X#%s" % (msg.frame_id, data.hex().upper()))
        want.append("ok %s %d %d" % (kind, node, seq))
    # refusals: wrong CRC, too short, a position beyond the range (cantools with strict=False)
    shoulder = db.get_message_by_name("COMMAND_SHOULDER")
    good = shoulder.encode({"TargetPosition": 1.0, "FeedForwardVelocity": 0.5, "CtlEnable": 1, "CtlFaultReset": 0,
                            "CtlReserved": 0, "Seq": 9, "CRC": 0})[:-1]
    far = shoulder.encode({"TargetPosition": 8.0, "FeedForwardVelocity": 0, "CtlEnable": 1, "CtlFaultReset": 0,
                           "CtlReserved": 0, "Seq": 9, "CRC": 0}, strict=False)[:-1]
    refusals = [("%03X#%s%02X" % (shoulder.frame_id, good.hex(), crc8(shoulder.frame_id, good) ^ 1), "CRC-8 mismatch"),
                ("%03X#%s" % (shoulder.frame_id, good[:5].hex()), "wrong data length"),
                ("%03X#%s%02X" % (shoulder.frame_id, far.hex(), crc8(shoulder.frame_id, far)), "value out of range"),
                ("%03X#0000" % 0x7FF, "unknown frame id")]
    lines += [r[0] for r in refusals]
    out = subprocess.run([tool, "decode"], input="\n".join(lines) + "\n", check=True, capture_output=True,
                         text=True).stdout.splitlines()
    got = out[:-1]
    wrong = []
    for i, (frame, kind, node, seq, pos, vel, flags, nmt, emcy) in enumerate(rows):
        g = got[i].split() if i < len(got) else []
        if g[:4] != want[i].split() or not close(g[4], pos) or not close(g[5], vel) or \
                [int(x) for x in g[6:9]] != [flags, nmt, emcy]:
            wrong.append("%s -> %s" % (lines[i], got[i] if i < len(got) else "nothing"))
    verdict("codec_accepts_cantools_frames (%d frames)" % len(rows), not wrong and len(got) == len(lines),
            "; ".join(wrong[:5]) or "%d answers for %d frames" % (len(got), len(lines)))
    reasons = got[len(rows):]
    verdict("codec_refuses_bad_cantools_frames_with_reasons",
            reasons == ["refused " + r[1] for r in refusals], "got %s" % reasons)
    verdict("decode_summary_counts", out[-1] == "frames %d ok %d refused %d" % (len(lines), len(rows), len(refusals)),
            out[-1])
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
