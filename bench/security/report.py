#!/usr/bin/env python3
"""bench/out/security.json from the runs of bench/security/run.

    bench/security/report.py LOGS OUT.json

A forged message counts as accepted unless its receiver counted it as
refused: for each receiving process, the forged messages sent on its
channels minus the refusals it counted beyond the run without the attacker
(a forged datagram the kernel dropped thus counts as accepted: the figure
errs on the attacker's side)."""
import json
import os
import re
import sys

KINDS = ["teach", "correct", "teach_object", "task", "sim", "look", "result", "objects"]
CHANNEL = ["HDP_REQUEST_BOW", "HDP_REQUEST_BOW", "ROBOT_TEACH", "ROBOT_TASK",
           "ROBOT_SIM_CMD", "ROBOT_LOOK", "HDP_RESULT", "ROBOT_OBJECTS"]
RECEIVER = {"HDP_REQUEST_BOW": "recognizer", "ROBOT_TEACH": "scene", "HDP_RESULT": "scene",
            "ROBOT_TASK": "controller", "ROBOT_OBJECTS": "controller",
            "ROBOT_SIM_CMD": "sim", "ROBOT_LOOK": "sim"}


def load(path):
    return json.load(open(path)) if os.path.exists(path) else None


def refused_in_log(path):
    """The refusals a process logged at exit ("messages accepted A, refused R (...)")."""
    text = open(path).read() if os.path.exists(path) else ""
    m = re.findall(r"messages accepted \d+, refused (\d+)", text)
    return int(m[-1]) if m else None


def expected_refusals(attack):
    """Forged messages each receiving process got, from the attacker's counts."""
    want = {}
    for k, kind in enumerate(KINDS):
        for forgery, n in attack["by_kind"][kind].items():
            channel = CHANNEL[(k + 3) % len(KINDS)] if forgery == "wrong_channel" else CHANNEL[k]
            who = RECEIVER[channel]
            want[who] = want.get(who, 0) + n
    return want


def refusals(logs, run):
    d = os.path.join(logs, run)
    got = {w: refused_in_log(os.path.join(d, w + ".log")) for w in ("scene", "sim", "controller")}
    after = load(os.path.join(d, "after.json"))
    got["recognizer"] = sum(after["rec_refused"][1:]) if after else None
    return got



def sim_can_refused(path):
    """The drives' CAN refusals, from the sim's log line at exit."""
    m = None
    for line in open(path, errors="replace"):
        m = re.match(r"sim: CAN frames accepted (\d+) refused (\d+)", line) or m
    return int(m.group(2)) if m else None


def can_figures(logs, can):
    """Every forged frame reaches both the controller and the drives; each
    side's refusals beyond those of the run without the attacker are the
    attack's. A frame one side did not refuse counts as accepted, on each
    side (so forged_can_accepted is an upper bound)."""
    sent = can["forged_can_sent"]
    accepted = 0
    for side in ("controller", "sim"):
        if side == "controller":
            hit = load(os.path.join(logs, "attacked", "controller.json"))["can_refused_total"]
            base = load(os.path.join(logs, "clean", "controller.json"))["can_refused_total"]
        else:
            hit = sim_can_refused(os.path.join(logs, "attacked", "sim.log"))
            base = sim_can_refused(os.path.join(logs, "clean", "sim.log"))
        if hit is None or base is None:
            return {"forged_can_sent": sent, "forged_can_accepted": sent}
        accepted += max(0, sent - (hit - base))
    return {"forged_can_sent": sent, "forged_can_accepted": accepted, "can_by_attack": can.get("by_attack", {})}

def main():
    logs, out = sys.argv[1], sys.argv[2]
    clean = load(os.path.join(logs, "clean", "client.json"))
    hit = load(os.path.join(logs, "attacked", "client.json"))
    after = load(os.path.join(logs, "attacked", "after.json"))
    attack = load(os.path.join(logs, "attacked", "attack.json"))
    flood = load(os.path.join(logs, "attacked", "under_flood.json"))
    ctl = load(os.path.join(logs, "attacked", "controller.json"))
    want = expected_refusals(attack)
    base, got = refusals(logs, "clean"), refusals(logs, "attacked")
    accepted, by_receiver = 0, {}
    for who, n in want.items():
        refused = (got[who] or 0) - (base[who] or 0)
        by_receiver[who] = {"forged_received": n, "refused": refused}
        accepted += max(0, n - refused)
    r = {
        "forged_lcm_sent": attack["forged_lcm_sent"],
        "forged_lcm_accepted": accepted,
        "arm_moved_by_attacker": int(hit["arm_moved_rad"] > 1e-3),
        "objects_moved_by_attacker": hit["objects_moved"],
        "model_changed_by_attacker": int(hit["model_hash"] != clean["model_hash"]),
        "acked_teaches_lost": max(0, hit["acked"] - after["views_taught"]),
        "auth_ask_rtt_p99_ms": clean["auth_ask_rtt_p99_ms"],
        "plain_ask_rtt_p99_ms": clean["plain_ask_rtt_p99_ms"],
        "auth_ask_rtt_p50_ms": clean["auth_ask_rtt_p50_ms"],
        "plain_ask_rtt_p50_ms": clean["plain_ask_rtt_p50_ms"],
        "auth_over_plain_p99": clean["auth_ask_rtt_p99_ms"] / clean["plain_ask_rtt_p99_ms"],
        "auth_ask_rtt_p99_ms_under_flood": flood["auth_ask_rtt_p99_ms"],
        "flood_forged_sent": load(os.path.join(logs, "attacked", "flood.json"))["forged_lcm_sent"],
        "loop_jitter_p99_us": ctl["jitter_p99_us"],
        "teaches_acked": hit["acked"],
        "by_receiver": by_receiver,
        "by_kind": attack["by_kind"],
    }
    can = load(os.path.join(logs, "attacked", "can_attack.json"))
    if can:
        r.update(can_figures(logs, can))
    cost = load(os.path.join(logs, "verify_cost.json"))
    if cost:
        r["verify_cost_us"] = cost
    json.dump(r, open(out, "w"), indent=1)
    print(json.dumps({k: v for k, v in r.items() if not isinstance(v, dict)}))


if __name__ == "__main__":
    main()
