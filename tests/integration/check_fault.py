#!/usr/bin/env python3
"""Checks a realtime fault run's trace.csv against the fail-safe requirements.

usage: check_fault.py CASE RUN_DIR [REFERENCE_RUN_DIR]
Prints every figure it checks; exits 1 if one fails.
"""
import csv
import json
import sys

case, run = sys.argv[1], sys.argv[2]
ref = sys.argv[3] if len(sys.argv) > 3 else None
rows = list(csv.DictReader(open(f"{run}/trace.csv")))
summary = json.load(open(f"{run}/summary.json"))
period = summary["period_s"]
hold_ticks = round(0.003 / period)  # safety.hold_after_s default
ok = True


def check(cond, what):
    global ok
    print(("  ok   " if cond else "  FAIL ") + what)
    ok = ok and bool(cond)


def f(r, k):
    return float(r[k])


t = [f(r, "t") for r in rows]
print(f"{case}: {len(rows)} rows, {summary['ticks']} ticks, faults: {summary.get('faults')}")
check(len(rows) == summary["ticks"], "every tick recorded")
limit = 50.0  # current_limit_A of default.yaml
check(max(max(abs(f(r, "i_m")), abs(f(r, "i_s"))) for r in rows) <= limit, "no current beyond the limit")


def first(pred, start=0):
    for i in range(start, len(rows)):
        if pred(rows[i]):
            return i
    return None


def max_step(key, lo, hi):
    return max((abs(f(rows[i], key) - f(rows[i - 1], key)) for i in range(max(lo, 1), hi)), default=0.0)


if case in ("coordinator_kill", "coordinator_restart"):
    # The coordinator died at the last tick whose command was still used
    # fresh by both nodes before the long gap.
    gap = first(lambda r: int(r["cmd_age_s"]) > 20 and int(r["cmd_age_m"]) > 20)
    check(gap is not None, "a coordinator outage is visible in the trace")
    dead = gap - int(rows[gap]["cmd_age_s"])  # the last fresh command's tick
    hold = first(lambda r: r["mode_m"] != "active" and r["mode_s"] != "active", dead)
    # A row shows the mode of the actuation the plant applied; one that came
    # late (act_age > 0: the node or its sample was held up by the host) shows
    # the decision of act_age ticks before. That lateness, as this run had it
    # between the last command and the HOLD, is allowed on top.
    late = max((max(int(r["act_age_m"]), int(r["act_age_s"])) for r in rows[dead:(hold or dead) + 1]), default=0)
    check(hold is not None and hold - dead <= hold_ticks + 2 + late,
          f"both nodes HOLD {hold - dead} ticks after the last command (<= hold_after + 2 = {hold_ticks + 2}"
          f" + {late} ticks of late actuations in this run)")
    safe = first(lambda r: r["mode_s"] == "safe", hold)
    end_hold = safe if safe is not None else len(rows)
    xs0 = f(rows[hold], "x_s")
    moved = max(abs(f(rows[i], "x_s") - xs0) for i in range(hold, end_hold))
    check(moved < 1e-3, f"slave moved {moved * 1e3:.3f} mm while holding (< 1 mm)")
    log = open(f"{run}/logs/slave_node.log").read()
    check(": braking" in log, "the slave braked (its node logged the brake stage)")
    check(any(r["contact"] == "1" for r in rows[dead - 200:dead]), "the outage began during contact")
    if case == "coordinator_restart":
        back = first(lambda r: r["mode_m"] == "active" and r["mode_s"] == "active", end_hold)
        check(back is not None, "the system re-engaged")
        n2 = round(2.0 / period)
        window = rows[back + n2 - round(0.5 / period):back + n2]
        p2p = summary["master_motion_p2p_m"]
        err = max(abs(f(r, "eps_x")) for r in window)
        check(err <= 0.005 * p2p, f"|eps_x| {err * 1e3:.4f} mm within 2 s of re-engaging (<= 0.5 % of {p2p * 1e3:.1f} mm)")
        before = max_step("a_s", dead - 2000, dead - 10)
        after = max_step("a_s", back, back + n2)
        check(after <= max(2.0 * before, 50.0), f"largest slave acceleration step after re-engaging {after:.2f} m/s^2 (normal running: {before:.2f})")
        cur_before = max_step("i_s", dead - 2000, dead - 10)
        cur_after = max_step("i_s", back, back + n2)
        check(cur_after <= max(2.0 * cur_before, 10.0), f"largest slave current step after re-engaging {cur_after:.3f} A (normal running: {cur_before:.3f})")

elif case == "slave_kill":
    gap = first(lambda r: int(r["act_age_s"]) > 20)
    check(gap is not None, "the slave node's death is visible in the trace")
    dead = gap - int(rows[gap]["act_age_s"])
    hold = first(lambda r: r["mode_m"] == "hold", dead)
    # The coordinator notices (hold_after), its next command carries HOLD,
    # the master applies it on its next tick: hold_after + 4 periods.
    check(hold is not None and hold - dead <= hold_ticks + 4,
          f"master HOLD {hold - dead} ticks after the slave's last actuation (<= hold_after + 4 periods)")
    ramp = round(0.05 / period)  # safety.ramp_s default
    mass = 0.2
    dev = max(abs(f(r, "a_m") - f(r, "fhat_m") / mass) for r in rows[hold + ramp + 1:hold + ramp + 500])
    check(dev < 1e-9, f"after the ramp the master moves freely: |a_m - fhat_m/M| = {dev:.2e} (no force feedback)")

elif case == "stall":
    stalled = first(lambda r: r["mode_m"] == "hold" or r["mode_s"] != "active", round(1.0 / period))
    check(stalled is not None, "the others went to HOLD during the stall")
    back = first(lambda r: r["mode_m"] == "active" and r["mode_s"] == "active"
                 and int(r["act_age_s"]) == 0, stalled)
    check(back is not None, "the system resumed")
    tail = rows[back + round(2.0 / period):]
    check(len(tail) > 500, "the run went on after resuming")
    p2p = summary["master_motion_p2p_m"]
    err = max(abs(f(r, "eps_x")) for r in tail)
    check(err <= 0.005 * p2p, f"|eps_x| {err * 1e3:.4f} mm from 2 s after resuming (<= 0.5 % of master motion)")

elif case == "standby":
    at = int(sys.argv[3])  # about the tick at which the primary was killed
    window = rows[max(0, at - 50):min(len(rows), at + 1000)]
    held = [r["t"] for r in window if r["mode_m"] != "active" or r["mode_s"] != "active"]
    check(not held, f"no HOLD in the second after the primary died (ticks {at - 50}..{at + 1000}; held at {held[:3]})")
    check(summary["position_error_rms_m"] <= 0.005 * summary["master_motion_p2p_m"], "position bar over the run")
    check(summary["force_error_rms_N"] <= 0.05 * summary["peak_contact_force_N"], "force bar over the run")
    check(summary["rfob_error_rms_N"] <= 0.05 * summary["peak_contact_force_N"], "RFOB bar over the run")

elif case == "packet_loss":
    base = json.load(open(f"{ref}/summary.json"))
    check(summary["finite"], "finite")
    for k in ("position_error_rms_m", "force_error_rms_N", "rfob_error_rms_N"):
        check(summary[k] <= 3.0 * base[k], f"{k} {summary[k]:.3g} <= 3 x loss-free {base[k]:.3g}")
    check(summary["position_error_rms_m"] <= 0.005 * summary["master_motion_p2p_m"], "position bar")
    check(summary["force_error_rms_N"] <= 0.05 * summary["peak_contact_force_N"], "force bar")
    print(f"  deadline misses {summary['deadline_miss_fraction']:.4f}, no fresh command {summary['no_fresh_command_ticks']} ticks")
else:
    check(False, "unknown case")

sys.exit(0 if ok else 1)
