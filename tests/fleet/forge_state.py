"""Writes one fleet state (hdpmsg.fleet_category_t) sealed with the key file
$HDP_KEY, for the tests' forgeries: a category claimed by a principal that
may not share, or by one not in the fleet's keyring at all.

Usage: forge_state.py LCMTYPES_PYTHON_DIR OUT FLEET LABEL ORIGIN VERSION [BLOB_FILE]
(no BLOB_FILE: a tombstone). OUT "udpm://GROUP:PORT": sent there on HDP_FLEET
(one LCM datagram) instead of written to a file."""
import os
import socket
import struct
import sys

sys.path.insert(0, sys.argv[1])
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "bindings", "python",
                                "localhdp"))
import auth  # noqa: E402
import hdpmsg  # noqa: E402


def fixed(text, n=32):
    b = text.encode()[:n - 1]
    return list(b + b"\0" * (n - len(b)))


out, fleet, label, origin, version = sys.argv[2:7]
m = hdpmsg.fleet_category_t()
m.fleet, m.label, m.renamed_to = fixed(fleet), fixed(label), fixed("")
m.origin, m.version = int(origin), int(version)
blob = open(sys.argv[7], "rb").read() if len(sys.argv) > 7 else b""
m.state = m.STATE_KNOWN if blob else m.STATE_FORGOTTEN
m.blob_bytes, m.blob = len(blob), blob
sealer, _ = auth.start()
sealed = sealer.seal("HDP_FLEET", m.encode())
if out.startswith("udpm://"):
    group, port = out[len("udpm://"):].split("?")[0].split(":")
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM, socket.IPPROTO_UDP)
    s.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_TTL, 0)
    s.sendto(struct.pack(">II", 0x4C433032, 1) + b"HDP_FLEET\0" + sealed, (group, int(port)))
else:
    open(out, "wb").write(sealed)
