#!/usr/bin/env python3
"""runtime/can/ur5e.dbc against the project's codec (issue 15, item 4; issue 28, item 3).

1. Every frame `hdp-can frames` makes with the codec (every kind, every node,
   both ends of every range) is a CAN FD message of the DBC (cantools'
   is_fd), decoded by cantools signal by signal and compared with the
   codec's own values; its FreshnessValue is the FV's low 24 bits or all of
   it, its MAC the one docs/can-protocol.md defines, recomputed here with
   libsodium (ctypes: crypto_kdf_derive_from_key, crypto_shorthash) from the
   example keys, its CRC-8 the one computed here.
2. The same messages are encoded by cantools from their signals (FV bits,
   MAC and CRC-8 computed here), and `hdp-can decode --example`, a receiver
   with the example keys, must accept every frame and give back the values
   and the full FV; frames with a wrong CRC, length, MAC (a payload changed
   and its CRC made right), an out-of-range value sealed with the key, a
   replay, or an unknown id must be refused with the reason.
Usage: test_dbc.py ROBOT_CAN_BIN DBC_FILE"""
import ctypes
import ctypes.util
import struct
import subprocess
import sys

import cantools

KIND_PREFIX = {"sync": "SYNC", "command": "COMMAND_", "state": "STATE_", "heartbeat": "HEARTBEAT_",
               "emcy": "EMCY_"}
FULL_FV = {"sync", "heartbeat"}
PAYLOAD = {"sync": 0, "command": 6, "state": 6, "heartbeat": 1, "emcy": 2}
MASTER_NODE = 16
failures = 0
sodium = ctypes.CDLL(ctypes.util.find_library("sodium") or "libsodium.so.23")


def verdict(name, ok, why=""):
    global failures
    print("PASS %s" % name if ok else "FAIL %s: %s" % (name, why))
    failures += 0 if ok else 1


def can_key(byte):
    """The CAN key of a principal whose 32-byte key is `byte` repeated: KDF context "hdp-can1", subkey 1."""
    out = ctypes.create_string_buffer(16)
    if sodium.crypto_kdf_derive_from_key(out, ctypes.c_size_t(16), ctypes.c_uint64(1), b"hdp-can1",
                                         bytes([byte]) * 32) != 0:
        raise RuntimeError("crypto_kdf_derive_from_key failed")
    return out.raw


KEYS = {"master": can_key(0x11), "nodes": can_key(0x22)}


def key_for(kind, node):
    return KEYS["master" if kind in ("sync", "command") or node == MASTER_NODE else "nodes"]


def mac(key, can_id, payload, fv):
    tag = ctypes.create_string_buffer(8)
    data = struct.pack("<H", can_id) + bytes(payload) + struct.pack("<Q", fv)
    sodium.crypto_shorthash(tag, data, ctypes.c_ulonglong(len(data)), key)
    return tag.raw[:6]


def crc8(can_id, data):
    crc = 0xFF
    for b in bytes([can_id & 0xFF, can_id >> 8]) + bytes(data):
        crc ^= b
        for _ in range(8):
            crc = ((crc << 1) ^ 0x1D) & 0xFF if crc & 0x80 else (crc << 1) & 0xFF
    return crc ^ 0xFF


def carried(kind, fv):
    return fv if kind in FULL_FV else fv & 0xFFFFFF


def expected_signals(kind, fv, pos, vel, flags, nmt, emcy):
    """The DBC's signals for a codec message (physical values), but MAC and CRC."""
    f = {"FreshnessValue": carried(kind, fv)}
    if kind == "sync":
        return dict(f, Reserved=0)
    if kind == "heartbeat":
        return dict(f, NMTState=nmt)
    if kind == "emcy":
        return dict(f, ErrorCode=emcy)
    if kind == "command":
        return dict(f, TargetPosition=pos, FeedForwardVelocity=vel, CtlEnable=flags & 1,
                    CtlFaultReset=flags >> 1 & 1, CtlReserved=flags >> 2)
    return dict(f, ActualPosition=pos, ActualVelocity=vel, StEnabled=flags & 1, StFault=flags >> 1 & 1,
                StHolding=flags >> 2 & 1, StGrasped=flags >> 3 & 1, StReserved=flags >> 4)


def close(a, b):
    return abs(float(a) - float(b)) <= 1e-9 + 1e-12 * abs(float(b))


def split(frame):
    can_id, data = frame.split("#", 1)
    return int(can_id, 16), bytes.fromhex(data[2:] if data.startswith("#") else data)


def seal(msg, sig, kind, node, fv):
    """cantools' frame with the MAC and the CRC-8 written as docs/can-protocol.md says."""
    body = bytearray(msg.encode(dict(sig, MAC=0, CRC=0), strict=False))
    at = PAYLOAD[kind] + (8 if kind in FULL_FV else 3)
    body[at:at + 6] = mac(key_for(kind, node), msg.frame_id, body[:PAYLOAD[kind]], fv)
    body[-1] = crc8(msg.frame_id, body[:-1])
    return bytes(body)


def check_codec_frames(db, rows):
    covered, bad = set(), []
    for frame, kind, node, fv, pos, vel, flags, nmt, emcy in rows:
        can_id, data = split(frame)
        msg = db.get_message_by_frame_id(can_id)
        covered.add(msg.name)
        if not msg.name.startswith(KIND_PREFIX[kind]) or msg.length != len(data) or not msg.is_fd:
            bad.append("%s is %s (%d bytes, fd %s) in the DBC" % (frame, msg.name, msg.length, msg.is_fd))
            continue
        got = msg.decode(data, decode_choices=False)
        want = expected_signals(kind, fv, pos, vel, flags, nmt, emcy)
        at = PAYLOAD[kind] + (8 if kind in FULL_FV else 3)
        want.update(MAC=int.from_bytes(mac(key_for(kind, node), can_id, data[:PAYLOAD[kind]], fv), "little"),
                    CRC=crc8(can_id, data[:-1]))
        if set(got) != set(want):
            bad.append("%s: signals %s, want %s" % (frame, sorted(got), sorted(want)))
        bad += ["%s %s: dbc %r want %r" % (frame, k, got.get(k), v) for k, v in want.items()
                if k in got and not close(got[k], v)]
        if data[at:at + 6] != mac(key_for(kind, node), can_id, data[:PAYLOAD[kind]], fv):
            bad.append("%s: MAC of docs/can-protocol.md differs" % frame)
    return covered, bad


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
    covered, bad = check_codec_frames(db, rows)
    verdict("dbc_decodes_codec_frames_signal_by_signal_fd_fv_mac_crc (%d frames)" % len(rows), not bad,
            "; ".join(bad[:5]))
    missing = sorted(m.name for m in db.messages if m.name not in covered)
    verdict("dbc_every_message_seen_from_the_codec (%d messages)" % len(db.messages), not missing,
            "never made by the codec: %s" % missing)

    # cantools encodes, the codec (a receiver with the example keys) decodes
    lines, want = [], []
    for frame, kind, node, fv, pos, vel, flags, nmt, emcy in rows:
        msg = db.get_message_by_frame_id(split(frame)[0])
        data = seal(msg, expected_signals(kind, fv, pos, vel, flags, nmt, emcy), kind, node, fv)
        lines.append("%03X##0%s" % (msg.frame_id, data.hex().upper()))
        want.append("ok %s %d %d" % (kind, node, fv))
    # refusals, after the last frame: its FV is the newest
    last_fv = max(r[3] for r in rows)
    shoulder = db.get_message_by_name("COMMAND_SHOULDER")
    good_sig = {"TargetPosition": 1.0, "FeedForwardVelocity": 0.5, "CtlEnable": 1, "CtlFaultReset": 0,
                "CtlReserved": 0}
    good_fv = last_fv + 100
    good = seal(shoulder, dict(good_sig, FreshnessValue=good_fv & 0xFFFFFF), "command", 2, good_fv)
    far_fv = last_fv + 101
    far = seal(shoulder, dict(good_sig, TargetPosition=8.0, FreshnessValue=far_fv & 0xFFFFFF), "command", 2, far_fv)
    tampered = bytearray(good)
    tampered[1] ^= 0x40
    tampered[-1] = crc8(shoulder.frame_id, tampered[:-1])
    fd = lambda data: "%03X##0%s" % (shoulder.frame_id, bytes(data).hex())
    refusals = [(fd(good[:-1] + bytes([good[-1] ^ 1])), "CRC-8 mismatch"),
                (fd(good[:12]), "wrong data length"),
                ("%03X#%s" % (shoulder.frame_id, good[:8].hex()), "wrong data length"),
                (fd(far), "value out of range"),
                (fd(tampered), "MAC mismatch"),
                (fd(good), None), (fd(good), "stale freshness value"),
                ("%03X##00000" % 0x7FF, "unknown frame id")]
    lines += [r[0] for r in refusals]
    out = subprocess.run([tool, "decode", "--example"], input="\n".join(lines) + "\n", check=True,
                         capture_output=True, text=True).stdout.splitlines()
    got = out[:-1]
    wrong = []
    for i, (frame, kind, node, fv, pos, vel, flags, nmt, emcy) in enumerate(rows):
        g = got[i].split() if i < len(got) else []
        if g[:4] != want[i].split() or not close(g[4], pos) or not close(g[5], vel) or \
                [int(x) for x in g[6:9]] != [flags, nmt, emcy]:
            wrong.append("%s -> %s" % (lines[i], got[i] if i < len(got) else "nothing"))
    verdict("codec_accepts_cantools_frames_with_the_fv_rebuilt (%d frames)" % len(rows),
            not wrong and len(got) == len(lines), "; ".join(wrong[:5]) or "%d answers for %d frames" % (len(got), len(lines)))
    reasons = got[len(rows):]
    expect = ["refused " + r[1] if r[1] else "ok command 2 %d" % good_fv for r in refusals]
    short = [" ".join(r.split()[:4]) if r.startswith("ok ") else r for r in reasons]
    verdict("codec_refuses_bad_cantools_frames_with_reasons", short == expect, "got %s" % reasons)
    n_ok = len(rows) + 1
    verdict("decode_summary_counts", out[-1] == "frames %d ok %d refused %d" % (len(lines), n_ok, len(lines) - n_ok),
            out[-1])
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
