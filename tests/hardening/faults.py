#!/usr/bin/env python3
"""Fault injection across the processes (issue 6, item 3).

Runs the recognizer, the controller and the sim together (inside the private
network namespace tests/hardening/faults makes) and, at random points,
SIGKILLs and restarts each of them, drops, duplicates and corrupts LCM
messages, and drops, duplicates and corrupts CAN frames on their way between
the controller and the sim. This program is the network and the users:

  * the teacher: a stream of teach requests to the recognizer, each retried
    (same client and request id) until acknowledged; on its socket, sent
    requests are dropped, duplicated or followed by a corrupted copy, and
    results are dropped;
  * the scene: a list with one object for the controller and a "clear" task,
    plus corrupted ROBOT_OBJECTS / ROBOT_TASK / ROBOT_SIM_CMD messages;
  * the CAN bus: a relay between the controller's local bus and the sim's.

Afterwards it checks: no acknowledged teach lost or doubled (the recognizer
is killed once more, restarted, and every request sent again must come back
as a duplicate with its original journal sequence, and the journal holds
exactly one change per request); the arm held position whenever commands
stopped (from the sim's own state stream: joint positions, velocities,
watchdog fault flag); no process died other than by our SIGKILL; every
rejected request came back with its reason.

Security is on (issue 28): the run makes a cell of its own (hdp-keys init),
gives every process its key, and seals what it publishes with the key of the
role it plays (teacher; scene for object lists; user for tasks and sim
commands), verifying what it hears (localhdp.auth). A corrupted copy is
corrupted first and sealed after, so the receiver's decoder still sees
corrupt bytes. A further share of sends is forged: unsealed, tampered with
after sealing, or sealed by a role without the right; these must be
refused: no forged teach is answered or journaled, no forged task is
started. Prints PASS/FAIL lines and writes the figures as JSON (--json).

Usage: faults.py BUILD [--seed N] [--teaches N] [--json FILE]
"""
import argparse
import json
import math
import os
import random
import select
import shutil
import signal
import socket
import struct
import subprocess
import sys
import tempfile
import threading
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "bindings", "python",
                                "localhdp"))
import auth  # noqa: E402  (localhdp.auth: the standard library only)

MAGIC = 0x4C433032  # "LC02": one-datagram LCM message
ROBOT = ("239.255.76.67", 7667)   # LCM's default URL: sim, controller
REC = ("239.255.76.69", 7669)     # the recognizer's own URL (76.68 carries the sim's clouds)
REC_URL = "udpm://239.255.76.69:7669?ttl=0"
CLIENT = 0x5EED
FORGER = 0xBAD                    # the client id of the forged teaches: no answer may name it
FORGERIES = ("unsealed", "tampered", "wrong role")
WATCHDOG_S = 0.100                # sim/sim.h SIM_WATCHDOG_NS
STATE_PERIOD_S = 0.100            # the sim publishes its state every 50 cycles
SPEED_LIMIT = math.pi             # rad/s: the UR5e's rated 180 deg/s (runtime/include/robot/ur5e.h); the
                                  # sim's drives cap their velocity loop at 0.85 of it (sim/world.c)
HOLD_SPEED = 0.02                 # rad/s: "not moving", mean over the hold so far
HOLD_SPEED_WINDOW_S = 0.1         # s: shortest span a mean speed is taken over; the
                                  # instantaneous joint speed jitters with contact noise
HOLD_DRIFT = 0.005                # rad: "held position"
MAX_TEACHES = 3000                # below the recognizer's dedup window (4096 request ids)


class Lcm:
    """LCM over UDP multicast, one-datagram messages only (all used here)."""

    def __init__(self, group):
        self.group, self.seq = group, 0
        s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM, socket.IPPROTO_UDP)
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEPORT, 1)
        s.bind(("", group[1]))
        s.setsockopt(socket.IPPROTO_IP, socket.IP_ADD_MEMBERSHIP,
                     socket.inet_aton(group[0]) + socket.inet_aton("0.0.0.0"))
        s.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_TTL, 0)
        s.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_LOOP, 1)
        self.sock = s

    def publish(self, channel, payload):
        self.seq += 1
        head = struct.pack(">II", MAGIC, self.seq) + channel.encode() + b"\0"
        self.sock.sendto(head + payload, self.group)

    def recv(self, timeout_s):
        """(channel, payload) or None after timeout_s."""
        if not select.select([self.sock], [], [], max(0.0, timeout_s))[0]:
            return None
        data = self.sock.recv(70000)
        if len(data) < 9 or struct.unpack(">I", data[:4])[0] != MAGIC:
            return ("", b"")
        end = data.index(b"\0", 8)
        return data[8:end].decode(errors="replace"), data[end + 1:]


def corrupt(rng, payload, keep=(), span=None):
    """A copy of payload with 1-4 random bytes among its first span changed,
    or cut short, or grown; byte ranges in keep are left alone."""
    b = bytearray(payload)
    kind = rng.random()
    if kind < 0.15:
        return bytes(b[: rng.randrange(len(b))])
    if kind < 0.25:
        return bytes(b) + bytes(rng.randrange(1, 64))
    for _ in range(rng.randint(1, 4)):
        i = rng.randrange(min(len(b), span or len(b)))
        if any(lo <= i < hi for lo, hi in keep):
            continue
        b[i] = rng.randrange(256)
    return bytes(b)


class Cell:
    """The run's own cell (hdp-keys init): a key file per process, a sealer per role."""

    def __init__(self, build, tmp):
        self.dir = os.path.join(tmp, "cell")
        subprocess.run([os.path.join(build, "runtime", "hdp-keys"), "init", self.dir], check=True,
                       stdout=subprocess.DEVNULL)
        self.ring = auth.Keyring.load(os.path.join(self.dir, "keyring"))

    def key(self, name):
        return os.path.join(self.dir, name + ".key")

    def sealer(self, name):
        return auth.Sealer(auth.Key.load(self.key(name)))

    def verifier(self):
        return auth.Verifier(self.ring)


def forge(rng, kind, sealer, intruder, channel, payload):
    """payload as an attacker sends it: unsealed, sealed by sealer and then a
    bit changed, or sealed by intruder, a role without the channel's right."""
    if kind == "unsealed":
        return payload
    if kind == "wrong role":
        return intruder.seal(channel, payload)
    b = bytearray(sealer.seal(channel, payload))
    b[rng.randrange(len(b))] ^= 1 << rng.randrange(8)
    return bytes(b)


def opened(verifier, channel, data, sender):
    """The message of data when sender sealed it for channel, else None."""
    try:
        payload, who = verifier.open(channel, data)
    except auth.Refused:
        return None
    return payload if who.name == sender else None


class Proc:
    """One of our processes: started, SIGKILLed and restarted by pid."""

    def __init__(self, name, argv, log_dir):
        self.name, self.argv, self.log_dir = name, argv, log_dir
        self.p, self.lives, self.kills, self.crashes, self.down_since = None, 0, 0, [], None

    def start(self):
        self.lives += 1
        log = open(os.path.join(self.log_dir, "%s.%d.log" % (self.name, self.lives)), "w")
        self.p = subprocess.Popen(self.argv, stdout=log, stderr=subprocess.STDOUT)
        log.close()
        self.down_since = None

    def kill(self):
        self.p.send_signal(signal.SIGKILL)
        self.p.wait()
        self.kills += 1
        self.down_since = time.monotonic()

    def check(self):
        """Records a death we did not cause (a crash)."""
        if self.p and self.down_since is None and self.p.poll() is not None:
            self.crashes.append("%s life %d exited with %d" % (self.name, self.lives, self.p.returncode))
            self.down_since = time.monotonic()

    def stop(self):
        if self.p and self.p.poll() is None:
            self.p.send_signal(signal.SIGTERM)
            try:
                self.p.wait(5)
            except subprocess.TimeoutExpired:
                self.p.send_signal(signal.SIGKILL)
                self.p.wait()


class CanRelay(threading.Thread):
    """Between the controller's local bus (name A) and the sim's (name B),
    as runtime/can/can_transport.c addresses them: drops, duplicates and
    corrupts frames; holds its counts."""

    def __init__(self, a, b, rng, p_drop, p_dup, p_corrupt):
        super().__init__(daemon=True)
        self.rng, self.p = rng, (p_drop, p_dup, p_corrupt)
        self.to_drives = self._sock(a, "drives"), b"\0hdp-can.%s.drives" % b.encode()
        self.to_ctl = self._sock(b, "controller"), b"\0hdp-can.%s.controller" % a.encode()
        self.counts = {"frames": 0, "dropped": 0, "duplicated": 0, "corrupted": 0}
        self.last_from_ctl = 0.0
        self.stopping = False

    @staticmethod
    def _sock(name, side):
        s = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM)
        s.bind(b"\0hdp-can.%s.%s" % (name.encode(), side.encode()))
        return s

    def _forward(self, frame, out):
        sock, peer = out
        r = self.rng.random()
        self.counts["frames"] += 1
        copies = [frame]
        if r < self.p[0]:
            self.counts["dropped"] += 1
            copies = []
        elif r < self.p[0] + self.p[1]:
            self.counts["duplicated"] += 1
            copies = [frame, frame]
        elif r < self.p[0] + self.p[1] + self.p[2]:
            self.counts["corrupted"] += 1
            b = bytearray(frame)
            b[self.rng.choice([0, 1, 4] + list(range(8, 24)))] ^= 1 << self.rng.randrange(8)  # id, len, data
            copies = [bytes(b)]
        for c in copies:
            try:
                sock.sendto(c, peer)
            except OSError:
                pass  # the other side is down (killed): the frame is lost

    def run(self):
        a, b = self.to_drives[0], self.to_ctl[0]
        while not self.stopping:
            for s in select.select([a, b], [], [], 0.05)[0]:
                frame = s.recv(128)  # a struct canfd_frame: 72 bytes
                if s is a:
                    self.last_from_ctl = time.monotonic()
                    self._forward(frame, self.to_drives)
                else:
                    self._forward(frame, self.to_ctl)


class Robot(threading.Thread):
    """The scene and the observer on the robot's LCM: logs every sim state,
    publishes one object (as the scene) and a "clear" task (as the user) for
    the controller, and now and then a corrupted copy of what the controller
    and the sim accept, and a forged one (task n forged as task -n)."""

    def __init__(self, hdpmsg, rng, p_corrupt, p_forge, cell):
        super().__init__(daemon=True)
        self.m, self.rng, self.p_corrupt, self.p_forge = hdpmsg, rng, p_corrupt, p_forge
        self.lcm = Lcm(ROBOT)
        scene, user = cell.sealer("scene"), cell.sealer("user")
        self.sealers = {"ROBOT_OBJECTS": (scene, user), "ROBOT_TASK": (user, scene), "ROBOT_SIM_CMD": (user, scene)}
        self.verifier = cell.verifier()
        self.states = []          # (monotonic time, robot_sim_state_t)
        self.task_ids = set()     # ids of the controller's task status messages
        self.corrupt_sent = {}    # channel -> corrupted messages published
        self.forged_sent = {}     # "channel kind" -> forged messages published
        self.stopping = False
        self.frame = 0
        self.task_id = 0

    def _objects(self):
        o = self.m.robot_object_t()
        o.id, o.label, o.source, o.points = 1, "mug", 1, 500
        o.centroid, o.center, o.half_extent, o.yaw = [0.5, 0.1, 0.03], [0.5, 0.1, 0.03], [0.03, 0.03, 0.03], 0.2
        lst = self.m.robot_object_list_t()
        self.frame += 1
        now_us = int(time.time() * 1e6)  # a fresh capture: the controller waits for one after each move
        lst.utime, lst.capture_us, lst.published_us = now_us, now_us, now_us
        lst.frame, lst.n, lst.objects = self.frame, 1, [o]
        return lst.encode()

    def _task(self, task_id):
        t = self.m.robot_task_cmd_t()
        t.id, t.verb, t.label, t.target = task_id, "clear", "mug", "bin"
        return t.encode()

    def _sim_cmd(self):
        c = self.m.robot_sim_cmd_t()
        c.seq, c.op, c.name, c.pos, c.yaw, c.path = 1, 1, "none", [0.4, 0.0], 0.0, ""
        return c.encode()

    def _publish(self, channel, payload, forged=None):
        """payload sealed; now and then a corrupted copy, sealed after the
        corruption; now and then forged (default: payload) as forge() sends it."""
        sealer, intruder = self.sealers[channel]
        self.lcm.publish(channel, sealer.seal(channel, payload))
        if self.rng.random() < self.p_corrupt:
            self.lcm.publish(channel, sealer.seal(channel, corrupt(self.rng, payload)))
            self.corrupt_sent[channel] = self.corrupt_sent.get(channel, 0) + 1
        if self.rng.random() < self.p_forge:
            kind = self.rng.choice(FORGERIES)
            self.lcm.publish(channel, forge(self.rng, kind, sealer, intruder, channel, forged or payload))
            key = "%s %s" % (channel, kind)
            self.forged_sent[key] = self.forged_sent.get(key, 0) + 1

    def _heard(self, channel, data):
        if channel == "ROBOT_SIM_STATE":
            state = opened(self.verifier, channel, data, "sim")
            if state is not None:
                self.states.append((time.monotonic(), self.m.robot_sim_state_t.decode(state)))
        elif channel == "ROBOT_TASK_STATUS":
            status = opened(self.verifier, channel, data, "controller")
            if status is not None:
                self.task_ids.add(self.m.robot_task_status_t.decode(status).id)

    def run(self):
        next_pub, next_task = 0.0, 0.0
        while not self.stopping:
            now = time.monotonic()
            if now >= next_pub:
                self._publish("ROBOT_OBJECTS", self._objects())
                if self.rng.random() < 0.2:
                    self._publish("ROBOT_SIM_CMD", self._sim_cmd())
                next_pub = now + 0.2
            if now >= next_task:
                self.task_id += 1
                self._publish("ROBOT_TASK", self._task(self.task_id), self._task(-self.task_id))
                next_task = now + 1.0  # the controller queues one: it starts again soon after a failed one
            got = self.lcm.recv(0.02)
            if got:
                self._heard(*got)


class Teacher:
    """Teach requests to the recognizer through a faulty network, sealed
    with the teacher's key; now and then a forged copy as client FORGER."""

    def __init__(self, hdpmsg, rng, p_drop, p_dup, p_corrupt, p_forge, cell):
        self.m, self.rng, self.p, self.p_forge = hdpmsg, rng, (p_drop, p_dup, p_corrupt), p_forge
        self.lcm = Lcm(REC)
        self.sealer, self.intruder, self.verifier = cell.sealer("teacher"), cell.sealer("sim"), cell.verifier()
        self.forged_sent = dict.fromkeys(FORGERIES, 0)
        self.forged_answered = 0  # results naming FORGER: a forged request was acted on
        self.acked = {}           # request id -> journal_seq of its first OK
        self.refusals = {}        # reason prefix -> count (results not OK)
        self.unexplained = 0      # refusals without a reason
        self.faults = {"dropped": 0, "duplicated": 0, "corrupted": 0, "results_dropped": 0}

    def request(self, rid, words, label):
        r = self.m.request_bow_t()
        r.header.utime, r.header.client_id, r.header.request_id = int(time.time() * 1e6), CLIENT, rid
        r.header.op = 1
        r.header.label = [b for b in label.encode()] + [0] * (32 - len(label))
        r.view.n = len(words)
        r.view.ids = [w for w, _ in words]
        r.view.counts = [float(c) for _, c in words]
        return r.encode()

    def _seal(self, payload):
        return self.sealer.seal("HDP_REQUEST_BOW", payload)

    def _forge(self, payload):
        """A copy as client FORGER (bytes 16..24), forged."""
        kind = self.rng.choice(FORGERIES)
        self.forged_sent[kind] += 1
        mine = payload[:16] + struct.pack(">q", FORGER) + payload[24:]
        return forge(self.rng, kind, self.sealer, self.intruder, "HDP_REQUEST_BOW", mine)

    def _send(self, payload, faults=True):
        r = self.rng.random() if faults else 1.0
        if faults and self.rng.random() < self.p_forge:
            self.lcm.publish("HDP_REQUEST_BOW", self._forge(payload))
        if r < self.p[0]:
            self.faults["dropped"] += 1
            return
        sealed = self._seal(payload)
        self.lcm.publish("HDP_REQUEST_BOW", sealed)
        if r < self.p[0] + self.p[1]:
            self.faults["duplicated"] += 1  # the same datagram twice: the copy is a replay
            self.lcm.publish("HDP_REQUEST_BOW", sealed)
        elif r < self.p[0] + self.p[1] + self.p[2]:
            # the ids (bytes 16..32) are the key of exactly-once: a copy with
            # other ids would be another request, so they are kept; sealed
            # after the corruption, so the recognizer's decoder sees it
            self.faults["corrupted"] += 1
            self.lcm.publish("HDP_REQUEST_BOW", self._seal(corrupt(self.rng, payload, keep=[(16, 32)], span=400)))

    def _note(self, res):
        reason = bytes(b & 0xFF for b in res.reason).split(b"\0", 1)[0].decode(errors="replace")
        if not reason:
            self.unexplained += 1
        key = reason.split(":", 1)[0]
        self.refusals[key] = self.refusals.get(key, 0) + 1

    def call(self, rid, payload, timeout_s, faults=True):
        """Sends once and waits; the OK result for rid, or None."""
        self._send(payload, faults)
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            got = self.lcm.recv(end - time.monotonic())
            data = got and got[0] == "HDP_RESULT" and opened(self.verifier, "HDP_RESULT", got[1], "recognizer")
            if not data:
                continue
            res = self.m.result_t.decode(data)
            self.forged_answered += res.client_id == FORGER
            if faults and self.rng.random() < self.p[0]:
                self.faults["results_dropped"] += 1
                continue
            if res.status != 0:
                self._note(res)
            if res.client_id == CLIENT and res.request_id == rid and res.status == 0:
                return res
        return None

    def status(self, timeout_s=0.5):
        q = self.m.status_request_t()
        q.utime, q.client_id, q.request_id = 0, CLIENT, self.rng.randrange(1 << 40)
        self.lcm.publish("HDP_STATUS_REQUEST", self.sealer.seal("HDP_STATUS_REQUEST", q.encode()))
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            got = self.lcm.recv(end - time.monotonic())
            data = got and got[0] == "HDP_STATUS" and opened(self.verifier, "HDP_STATUS", got[1], "recognizer")
            if data:
                s = self.m.model_status_t.decode(data)
                if s.request_id == q.request_id:
                    return s
        return None

    def wait_ready(self, timeout_s=10.0):
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            s = self.status(0.3)
            if s:
                return s
        return None


def view(rng, category):
    """A bag of words of the category: 12 of its 20 words plus 3 random ones (V = 90)."""
    own = [(category * 13 + k) % 90 for k in range(20)]
    words = set(rng.sample(own, 12)) | set(rng.sample(range(90), 3))
    return [(w, rng.randint(1, 6)) for w in sorted(words)]


class Chaos(threading.Thread):
    """SIGKILLs a random process every 0.3-1.2 s and restarts it after
    0.1-1 s; records (name, kill time, restart time)."""

    def __init__(self, procs, rng):
        super().__init__(daemon=True)
        self.procs, self.rng, self.events, self.stopping = procs, rng, [], False
        self.lock = threading.Lock()

    def run(self):
        while not self.stopping:
            time.sleep(self.rng.uniform(0.3, 1.2))
            if self.stopping:
                break
            p = self.rng.choice(self.procs)
            with self.lock:
                p.kill()
                t_kill = time.monotonic()
            time.sleep(self.rng.uniform(0.1, 1.0))
            with self.lock:
                p.start()
                self.events.append((p.name, t_kill, time.monotonic()))

    def down(self, name, t):
        """1 when process name was down (killed, not yet restarted) at t."""
        return any(n == name and a <= t <= b for n, a, b in self.events)


def held_violations(states, events):
    """Controller-down intervals during which the sim did not hold still once
    its watchdog had fired (the sim itself up throughout); with details."""
    bad, details = 0, []
    for name, t_kill, t_up in events:
        if name != "controller":
            continue
        sim_down = any(n == "sim" and a < t_up and b > t_kill for n, a, b in events)
        after = [(t, s) for t, s in states if t_kill + WATCHDOG_S + 2 * STATE_PERIOD_S + 0.05 < t < t_up]
        if sim_down or not after:
            continue
        t_ref, ref = after[0][0], after[0][1].q
        for t, s in after:
            drift = max(abs(a - b) for a, b in zip(s.q, ref))
            speed = drift / max(t - t_ref, HOLD_SPEED_WINDOW_S)
            if speed > HOLD_SPEED or drift > HOLD_DRIFT:
                bad += 1
                details.append("controller down at %.2f s: speed %.3f rad/s, drift %.4f rad, fault %d"
                               % (t_kill, speed, drift, s.fault))
                break
    return bad, details


def overspeed(states):
    """State samples with a joint faster than the UR5e's rated speed, and the top speed."""
    speeds = [max(abs(v) for v in s.qd) for _, s in states]
    return sum(v > SPEED_LIMIT for v in speeds), max(speeds, default=0.0)


def survived(events, teacher_acks, states, relay_last):
    """Kills after which the process came back and worked (the recognizer
    acknowledged a teach, the sim published its state, the controller sent
    CAN frames), by process."""
    n = {}
    for name, _, t_up in events:
        if name == "recognizer":
            ok = any(t > t_up for t in teacher_acks)
        elif name == "sim":
            ok = any(t > t_up for t, _ in states)
        else:
            ok = relay_last > t_up
        n[name] = n.get(name, 0) + int(ok)
    return n


def kills_while_moving(states, events):
    """Controller kills whose last sim state before the kill showed the arm moving."""
    n = 0
    for name, t_kill, _ in events:
        before = [s for t, s in states if t < t_kill][-1:]
        n += name == "controller" and bool(before) and max(abs(v) for v in before[0].qd) > 0.05
    return n


def wait_for_life(events, robot, relay, timeout_s=15.0):
    """Waits until the sim and the controller have shown life since their
    last restart (a state sample, a CAN frame)."""
    up = {n: b for n, _, b in events}
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        sim_ok = not robot.states or robot.states[-1][0] > up.get("sim", 0)
        if sim_ok and relay.last_from_ctl > up.get("controller", 0):
            return
        time.sleep(0.1)


def dump(tmp, states, events):
    """The sim's state stream and the kills, as text, for a failed run's logs."""
    with open(os.path.join(tmp, "states.tsv"), "w") as f:
        f.write("t\tsim_utime\tfault\twatchdog_faults\tq\tqd\n")
        for t, s in states:
            f.write("%.3f\t%d\t%d\t%d\t%s\t%s\n" % (t, s.utime, s.fault, s.watchdog_faults,
                    " ".join("%.4f" % x for x in s.q), " ".join("%.3f" % x for x in s.qd)))
    with open(os.path.join(tmp, "kills.tsv"), "w") as f:
        for n, a, b in events:
            f.write("%s\t%.3f\t%.3f\n" % (n, a, b))


def verdict(name, ok, why):
    print(("PASS %s" % name) if ok else ("FAIL %s: %s" % (name, why)), flush=True)
    return ok


def teach_all(teacher, rng, n, chaos, min_kills, deadline):
    """Teaches requests 1, 2, ..., each retried until acknowledged, until n
    are and chaos has made min_kills kills; returns (payloads, ack times)."""
    payloads, ack_times, rid = {}, [], 0
    while (rid < n or len(chaos.events) < min_kills) and rid < MAX_TEACHES and time.monotonic() < deadline:
        rid += 1
        cat = rng.randrange(6)
        payloads[rid] = teacher.request(rid, view(rng, cat), "cat%d" % cat)
        while rid not in teacher.acked and time.monotonic() < deadline:
            res = teacher.call(rid, payloads[rid], 0.25)
            if res:
                teacher.acked[rid] = res.journal_seq
                ack_times.append(time.monotonic())
    return payloads, ack_times


def exactly_once(teacher, payloads):
    """Every request again, without faults: (lost, doubled, final status)."""
    s = teacher.wait_ready()
    if not s:
        return len(payloads), 0, None
    lost = 0
    for rid, payload in payloads.items():
        res = None
        for _ in range(5):
            res = res or teacher.call(rid, payload, 0.5, faults=False)
        if not res or not res.duplicate or res.journal_seq != teacher.acked.get(rid):
            lost += 1
    after = teacher.status()
    doubled = max(0, s.journal_seq - len(payloads))
    if after and after.journal_seq != s.journal_seq:
        lost += after.journal_seq - s.journal_seq  # re-applied: it had been lost
    return lost, doubled, after or s


def start_all(args, tmp, cell):
    """Starts copies of the three programs (a rebuild of the tree during the
    run must not change or hide them between two lives), each with its key."""
    b = args.build
    for path in ("runtime/hdp-recognizer", "sim/hdp_sim", "runtime/hdp_controller"):
        shutil.copy2(os.path.join(b, path), tmp)
    model = os.path.join(tmp, "model")
    rec = Proc("recognizer", [tmp + "/hdp-recognizer", "--model-dir", model, "--lcm-url", REC_URL,
                              "--set", "core.max_categories=8", "--set", "core.max_topics=10",
                              "--set", "core.max_view_topics=4", "--set", "recognizer.snapshot_every=20",
                              "--key", cell.key("recognizer")], tmp)
    sim = Proc("sim", [tmp + "/hdp_sim", "--inventory", b + "/sim/meshes/inventory.tsv", "--can", "local:fiS",
                       "--camera-hz", "0.5", "--size", "16x12", "--key", cell.key("sim")], tmp)
    ctl = Proc("controller", [tmp + "/hdp_controller", "--can", "local:fiC", "--key", cell.key("controller")], tmp)
    for p in (rec, sim, ctl):
        p.start()
    return rec, sim, ctl


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("build")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--teaches", type=int, default=300)
    ap.add_argument("--min-kills", type=int, default=60)
    ap.add_argument("--json", default="")
    args = ap.parse_args()
    sys.path.insert(0, os.path.join(args.build, "lcmtypes", "python"))
    import hdpmsg
    rng = random.Random(args.seed)
    thread_errors = []
    threading.excepthook = lambda a: thread_errors.append("%s: %r" % (a.thread.name, a.exc_value))
    tmp = tempfile.mkdtemp(prefix="hdp-faults-")
    cell = Cell(args.build, tmp)
    relay = CanRelay("fiC", "fiS", random.Random(args.seed + 1), 0.01, 0.01, 0.002)
    relay.start()
    robot = Robot(hdpmsg, random.Random(args.seed + 2), 0.2, 0.2, cell)
    robot.start()
    teacher = Teacher(hdpmsg, random.Random(args.seed + 3), 0.1, 0.1, 0.15, 0.15, cell)
    procs = start_all(args, tmp, cell)
    rec = procs[0]
    ready = teacher.wait_ready()
    chaos = Chaos(list(procs), random.Random(args.seed + 4))
    chaos.start()
    t0 = time.monotonic()
    payloads, ack_times = teach_all(teacher, rng, args.teaches, chaos, args.min_kills, t0 + 300)
    chaos.stopping = True
    chaos.join()
    for p in procs:
        p.check()
    with chaos.lock:
        rec.kill()   # the last kill, then the check of every acknowledged teach
        t_kill = time.monotonic()
        rec.start()
        chaos.events.append(("recognizer", t_kill, time.monotonic()))
    if teacher.wait_ready():  # its answer is the last kill's proof of life
        ack_times.append(time.monotonic())
    lost, doubled, final = exactly_once(teacher, payloads)
    wait_for_life(chaos.events, robot, relay)
    robot.stopping = relay.stopping = True
    for p in procs:
        p.check()
        p.stop()
    robot.join(2)
    relay.join(2)
    unsafe, unsafe_details = held_violations(robot.states, chaos.events)
    fast = overspeed(robot.states)
    dump(tmp, robot.states, chaos.events)
    crashes = [c for p in procs for c in p.crashes]
    back = survived(chaos.events, ack_times, robot.states, relay.last_from_ctl)
    kills = {p.name: p.kills for p in procs}
    lives_rejected_can = 0
    last = {}
    for t, s in robot.states:  # the sim's counter restarts with each life: sum the lives' last values
        if last and s.can_frames_rx < last.get("rx", 0):
            lives_rejected_can += last["rej"]
        last = {"rx": s.can_frames_rx, "rej": s.can_frames_rejected}
    lives_rejected_can += last.get("rej", 0)
    decode_errors = 0
    for name in os.listdir(tmp):
        if name.endswith(".log") and not name.startswith("recognizer"):
            with open(os.path.join(tmp, name), errors="replace") as f:
                decode_errors += sum("decoding" in line for line in f)
    figures = {
        "teaches": len(payloads),
        "teaches_acked": len(teacher.acked),
        "kills": kills,
        "kills_survived": sum(back.values()),
        "kills_survived_by_process": back,
        "crashes": crashes,
        "acked_teaches_lost": lost,
        "acked_teaches_doubled": doubled,
        "final_journal_seq": final.journal_seq if final else None,
        "unsafe_motion_events": unsafe,
        "unsafe_motion_details": unsafe_details[:10],
        "overspeed_samples": fast[0],
        "max_joint_speed_rad_s": round(fast[1], 2),
        "lcm_faults_injected": dict(teacher.faults, robot_corrupted=robot.corrupt_sent),
        "lcm_forged_sent": dict(teacher=teacher.forged_sent, robot=robot.forged_sent),
        "lcm_forged_teaches_answered": teacher.forged_answered,
        "lcm_forged_tasks_started": sorted(i for i in robot.task_ids if -robot.task_id <= i < 0),
        "tasks_started": len([i for i in robot.task_ids if 0 < i <= robot.task_id]),
        "can_faults_injected": relay.counts,
        "corrupt_inputs_rejected": {
            "recognizer_by_reason": teacher.refusals,
            "recognizer_without_reason": teacher.unexplained,
            "sim_can_frames_rejected": lives_rejected_can,
            "robot_lcm_decode_errors_logged": decode_errors,
        },
        "sim_state_samples": len(robot.states),
        "sim_state_samples_moving": sum(max(abs(v) for v in s.qd) > 0.05 for _, s in robot.states),
        "controller_kills_while_moving": kills_while_moving(robot.states, chaos.events),
        "sim_watchdog_faults": sum(s.watchdog_faults for _, s in robot.states[-1:]),
        "seconds": round(time.monotonic() - t0, 1),
    }
    if args.json:
        with open(args.json, "w") as f:
            json.dump(figures, f, indent=1)
    ok = verdict("faults_processes_start", ready is not None, "the recognizer did not answer a status request")
    ok &= verdict("faults_no_crash_on_corrupt_input", not crashes, "; ".join(crashes))
    ok &= verdict("faults_harness_threads", not thread_errors, "; ".join(thread_errors))
    ok &= verdict("faults_kills_survived (%d of %d: %s)" % (figures["kills_survived"], sum(kills.values()), kills),
                  figures["kills_survived"] == sum(kills.values()) and sum(kills.values()) >= 50,
                  "a process did not come back, or fewer than 50 kills")
    ok &= verdict("faults_acked_teaches_exactly_once (%d acked)" % len(teacher.acked),
                  lost == 0 and doubled == 0 and len(teacher.acked) == len(payloads),
                  "lost %d, doubled %d, acked %d of %d" % (lost, doubled, len(teacher.acked), len(payloads)))
    ok &= verdict("faults_arm_held_when_commands_stopped", unsafe == 0 and len(robot.states) > 0,
                  "; ".join(unsafe_details[:3]) or "no sim state received")
    ok &= verdict("faults_every_reject_has_a_reason", teacher.unexplained == 0,
                  "%d refusals without a reason" % teacher.unexplained)
    forged_teaches = sum(teacher.forged_sent.values())
    ok &= verdict("faults_forged_teaches_refused (%d forged)" % forged_teaches,
                  teacher.forged_answered == 0 and forged_teaches > 0,
                  "%d results answered client %#x" % (teacher.forged_answered, FORGER))
    forged_tasks = figures["lcm_forged_tasks_started"]
    forged_task_sends = sum(n for k, n in robot.forged_sent.items() if k.startswith("ROBOT_TASK "))
    ok &= verdict("faults_forged_tasks_refused (%d forged, %d sealed tasks started)"
                  % (forged_task_sends, figures["tasks_started"]),
                  not forged_tasks and figures["tasks_started"] > 0 and forged_task_sends > 0,
                  "forged tasks started: %s" % forged_tasks[:10])
    ok &= verdict("faults_joint_speed_within_rating (max %.2f rad/s over %d sim states)"
                  % (fast[1], len(robot.states)), fast[0] == 0 and len(robot.states) > 0,
                  "%d of %d sim states above %.3f rad/s (max %.2f)"
                  % (fast[0], len(robot.states), SPEED_LIMIT, fast[1]))
    print("# figures: %s" % json.dumps(figures))
    if ok:
        subprocess.run(["rm", "-rf", tmp])
    else:
        print("# logs kept in %s" % tmp)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
