#!/usr/bin/env python3
"""Power cuts (issue 15, item 3), in the test guest of tools/guest.

The recognizer runs in the guest with its journal and snapshots on a virtio
disk (ext4, default mount options, made here by mkfs.ext4); a teacher in the
guest (tests/field/power_teacher) teaches over LCM, one request after the
other, and prints each acknowledgement on the console. At a random moment
after the teaching has started, this program SIGKILLs QEMU: the guest's page
cache is lost as in a power loss. The next boot mounts the disk again, the
recognizer reopens its model, and the teacher resends the request that was in
flight (same client and request id) and goes on. After the last cut, a final
boot resends every request ever sent and reads the model's status:

  * lost: an acknowledged request that comes back as new (it had been lost)
    or with another journal sequence than its acknowledgement's;
  * doubled: changes in the journal beyond the requests it holds;
  * half applied: the categories' taught counts must be exactly the
    requests' labels, and the model's hash must equal the hash of a fresh
    recognizer (in the same guest: the same CPU and libm) taught the same
    requests in the same order without a cut.

Security is on: the run makes a cell of its own (hdp-keys init) and gives
each boot the recognizer's and the teacher's key files (in /job); the
recognizer keeps each sender's counter with its journal, so the teacher's
resends after a cut are fresh messages of a retried request, not replays.

Prints PASS/FAIL lines; --json writes the figures.
Usage: power_cuts.py BUILD [--cuts N] [--seed N] [--json FILE]"""
import argparse
import json
import os
import random
import re
import signal
import subprocess
import sys
import tempfile
import threading
import time

URL = "udpm://239.255.76.69:7669?ttl=0"
CLIENT = 0x51
SNAPSHOT_EVERY = 2      # a snapshot (write, fsync, rename, directory fsync) every 2nd teach
REC_FLAGS = ["--lcm-url", URL, "--set", "recognizer.snapshot_every=%d" % SNAPSHOT_EVERY]
LABELS = 8
SKIP = 125              # tools/guest: the guest could not be made or booted
KEY_FILES = ("recognizer.key", "teacher.key", "keyring")  # of the cell, in the guest's /job


def job_script(first, last, final):
    """The guest's job: mount, start the recognizer, wait for it, teach."""
    rec = "build/runtime/hdp-recognizer --key /job/recognizer.key --model-dir /mnt/model " + \
        " ".join("'%s'" % f for f in REC_FLAGS)
    teach = "HDP_KEY=/job/teacher.key build/tests/field/power_teacher '%s' %d %d %d" % (URL, CLIENT, first, last)
    status = "build/runtime/hdp-teacher --key /job/teacher.key --lcm-url '%s' status" % URL
    lines = [
        "mount -t ext4 /dev/vda /mnt || { echo 'mount failed'; exit 1; }",
        "ls /mnt/model 2>/dev/null | sed 's/^/found: /'",
        rec + " 2>&1 | sed 's/^/rec: /' &",
        "n=0; until %s > /tmp/st 2>/dev/null; do n=$((n+1)); [ $n -gt 60 ] && { echo 'no recognizer'; exit 1; }; "
        "sleep 1; done" % status,
        "sed 's/^/status-before: /' /tmp/st",
        # the model directory as it changes, sampled every 20 ms: the last
        # listing the host saw before a cut says what the cut interrupted
        "(p=; while :; do l=$(ls /mnt/model | tr '\\n' ' '); [ \"$l\" != \"$p\" ] && echo \"dir: $l\"; "
        "p=$l; usleep 20000; done) &",
        "echo teaching",
        teach,
    ]
    if final:
        # the reference: a fresh recognizer in the same guest (same CPU, same
        # libm) taught the same requests in the same order, without a cut
        ref_url = URL.replace("7669", "7670")
        ref_status = status.replace(URL, ref_url)
        lines += [status + " | sed 's/^/status-after: /'",
                  "kill $(pidof hdp-recognizer); sleep 2; umount /mnt",
                  rec.replace("/mnt/model", "/tmp/ref").replace(URL, ref_url) + " 2>&1 | sed 's/^/ref: /' &",
                  "until %s >/dev/null 2>&1; do sleep 1; done" % ref_status,
                  teach.replace(URL, ref_url).replace(" %d %d" % (first, last), " 1 %d" % last) + " > /dev/null",
                  ref_status + " | sed 's/^/status-ref: /'",
                  "echo final-done"]
    return "\n".join(lines) + "\n"


class Boot:
    """One boot of the guest; reads its console in a thread."""

    def __init__(self, build, disk, job, cell, log):
        self.pidfile = tempfile.mktemp(suffix=".pid")
        self.jobfile = tempfile.mktemp(suffix=".sh")
        with open(self.jobfile, "w") as f:
            f.write(job)
        env = dict(os.environ, BUILD=build)
        argv = ["tools/guest/guest", "run", "--disk", disk, "--pidfile", self.pidfile, "--timeout", "900",
                self.jobfile] + [os.path.join(cell, f) for f in KEY_FILES]
        self.proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
        self.lines, self.acks, self.log = [], [], log
        self.teaching = threading.Event()
        self.reader = threading.Thread(target=self._read, daemon=True)
        self.reader.start()

    def _read(self):
        for line in self.proc.stdout:
            line = line.rstrip("\r\n")
            self.lines.append(line)
            self.log.write(line + "\n")
            m = re.match(r"^ack (\d+) (-?\d+) ([01])$", line)
            if m:
                self.acks.append(tuple(int(x) for x in m.groups()))
            if line == "teaching":
                self.teaching.set()

    def cut(self, after_s):
        """SIGKILL QEMU after_s seconds after the teaching started."""
        if not self.teaching.wait(600):
            return False
        time.sleep(after_s)
        with open(self.pidfile) as f:
            os.kill(int(f.read()), signal.SIGKILL)
        return True

    def wait(self):
        rc = self.proc.wait()
        self.reader.join()
        err = self.proc.stderr.read()
        for p in (self.pidfile, self.jobfile):
            if os.path.exists(p):
                os.unlink(p)
        return rc, err


def make_cell(build):
    """A fresh cell (hdp-keys init) in DIR/cell of a temporary DIR, removed at exit."""
    tmp = tempfile.TemporaryDirectory(prefix="hdp-power-cell-")
    subprocess.run([os.path.join(build, "runtime", "hdp-keys"), "init", os.path.join(tmp.name, "cell")],
                   check=True, stdout=subprocess.DEVNULL)
    return tmp


def status_of(lines, prefix):
    """(journal_seq, hash, {label: taught}) from hdp-teacher status lines."""
    seq = h = None
    taught = {}
    for line in lines:
        if not line.startswith(prefix):
            continue
        line = line[len(prefix):]
        m = re.search(r"change (\d+), snapshot", line)
        if m:
            seq = int(m.group(1))
        m = re.search(r"hash ([0-9a-f]{16})", line)
        if m:
            h = m.group(1)
        m = re.match(r"^\s+(\S+)\s+taught (\d+)", line)
        if m:
            taught[m.group(1)] = int(m.group(2))
    return seq, h, taught


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("build")
    ap.add_argument("--cuts", type=int, default=20)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--json")
    args = ap.parse_args()
    rng = random.Random(args.seed)
    os.makedirs(os.path.join(args.build, "field"), exist_ok=True)
    disk = os.path.join(args.build, "field", "power-disk.img")
    log = open(os.path.join(args.build, "field", "power-cuts.log"), "w")
    with open(disk, "wb") as f:
        f.truncate(64 << 20)
    subprocess.run(["mkfs.ext4", "-q", "-F", disk], check=True)
    cell_dir = make_cell(args.build)
    cell = os.path.join(cell_dir.name, "cell")
    acked = {}              # request id -> journal sequence of its acknowledgement
    doubled_acks = []       # an acknowledgement naming another sequence than an earlier one
    next_req, sent_max, cuts, cut_delays, acks_per_boot = 1, 0, 0, [], []
    found_by_boot = []      # each boot's console: what the next boot found tells where the cut fell
    t0 = time.monotonic()
    for k in range(args.cuts):
        log.write("=== boot %d: requests from %d\n" % (k + 1, next_req))
        boot = Boot(args.build, disk, job_script(next_req, 1 << 30, False), cell, log)
        delay = rng.uniform(0.0, 4.0)
        ok = boot.cut(delay)
        rc, err = boot.wait()
        if not ok:
            if rc == SKIP and not acked:
                print("SKIP power_cuts: %s" % err.strip().splitlines()[-1])
                return 0
            print("FAIL power_cuts_boot_%d: the teaching never started (exit %d): %s" % (k + 1, rc, err.strip()))
            return 1
        cuts += 1
        cut_delays.append(round(delay, 3))
        log.write("=== cut %d: %.3f s after the teaching started, %d acknowledgements in this boot\n"
                  % (cuts, delay, len(boot.acks)))
        acks_per_boot.append(len(boot.acks))
        found_by_boot.append(boot.lines)
        for r, seq, _dup in boot.acks:
            if r in acked and acked[r] != seq:
                doubled_acks.append((r, acked[r], seq))
            acked.setdefault(r, seq)
        # the request in flight at the cut is sent again, with the same id
        sent_max = max(sent_max, max((a[0] for a in boot.acks), default=next_req - 1) + 1)
        next_req = max((a[0] for a in boot.acks), default=next_req - 1) + 1
    log.write("=== final boot: requests 1..%d again\n" % sent_max)
    boot = Boot(args.build, disk, job_script(1, sent_max, True), cell, log)
    rc, err = boot.wait()
    seconds = time.monotonic() - t0
    found_by_boot.append(boot.lines)
    # where the cuts fell: the last listing seen before each cut (a snapshot
    # being written shows as snap-*.hdps.tmp), and what the next boot found
    where = {"during_snapshot_write": 0, "between_snapshots": 0, "tmp_found_after": 0, "torn_tail_cut_after": 0}
    for k, lines in enumerate(found_by_boot[:-1]):
        seen = [line for line in lines if line.startswith("dir: ")]
        where["during_snapshot_write" if seen and ".tmp" in seen[-1] else "between_snapshots"] += 1
        after = found_by_boot[k + 1]
        where["tmp_found_after"] += any(line.startswith("found: ") and line.endswith(".tmp") for line in after)
        where["torn_tail_cut_after"] += any(line.startswith("rec: ") and "cut to" in line for line in after)
    before_seq, _, _ = status_of(boot.lines, "status-before: ")
    after_seq, after_hash, taught = status_of(boot.lines, "status-after: ")
    final = {r: (seq, dup) for r, seq, dup in boot.acks}
    ok = rc == 0 and "final-done" in boot.lines and before_seq is not None and after_seq is not None \
        and len(final) == sent_max
    if not ok:
        print("FAIL power_cuts_final_boot: exit %d, %d of %d answers: %s" % (rc, len(final), sent_max,
                                                                         err.strip()[-300:]))
        return 1
    lost = sum(1 for r, seq in acked.items() if final[r] != (seq, 1))
    had = sum(1 for r in final if final[r][1] == 1)     # requests the model held before the final boot
    doubled = max(0, before_seq - had) + len(doubled_acks)
    want_taught = {}
    for r in range(1, sent_max + 1):
        want_taught["L%d" % (r % LABELS)] = want_taught.get("L%d" % (r % LABELS), 0) + 1
    ref_seq, ref_hash, _ = status_of(boot.lines, "status-ref: ")
    corrupt = [line for line in boot.lines if line.startswith("rec: ") and "corrupt" in line]
    figures = {
        "power_cuts": cuts, "power_cuts_survived": cuts if lost == 0 and doubled == 0 else None,
        "acked_teaches_power": len(acked), "acked_teaches_lost_power": lost,
        "acked_teaches_doubled_power": doubled, "requests_sent": sent_max, "journal_seq_before": before_seq,
        "journal_seq_after": after_seq, "model_hash": after_hash, "model_hash_fresh": ref_hash,
        "snapshot_every": SNAPSHOT_EVERY, "cut_delays_s": cut_delays, "acks_per_boot": acks_per_boot,
        "cuts_where": where, "wall_seconds": round(seconds, 1),
        "corrupt_files_found": len(corrupt),
    }
    if args.json:
        with open(args.json, "w") as f:
            json.dump(figures, f, indent=1)
    print("power cuts %d, acked teaches %d, lost %d, doubled %d, requests %d, %.0f s wall; after the cuts: %s"
          % (cuts, len(acked), lost, doubled, sent_max, seconds, where))

    def verdict(name, cond, why):
        print("PASS %s" % name if cond else "FAIL %s: %s" % (name, why))
        return cond

    good = verdict("power_cuts_acked_teaches_exactly_once (%d cuts, %d acked)" % (cuts, len(acked)),
                   lost == 0 and doubled == 0 and len(acked) > 0,
                   "lost %d, doubled %d (%s), acked %d" % (lost, doubled, doubled_acks[:3], len(acked)))
    good &= verdict("power_cuts_nothing_half_applied", after_seq == sent_max and taught == want_taught
                    and after_hash == ref_hash and not corrupt,
                    "journal at %s for %d requests, taught %s (want %s), hash %s vs fresh %s (at %s), %s"
                    % (after_seq, sent_max, taught, want_taught, after_hash, ref_hash, ref_seq, corrupt[:2]))
    return 0 if good else 1


if __name__ == "__main__":
    sys.exit(main())
