#!/usr/bin/env python3
"""Control-quality figures of a recorded realtime run, taken while the control
is in charge.

A host stall longer than safety.hold_after_s makes the nodes' fail-safe
engage (HOLD, later SAFE) on a shared VM, in any topology: while a node is in
HOLD or SAFE the fail-safe, not the functions, moves the arms, and after it
the references ramp back in. Those rows say how the fail-safe behaves, not
how well the functions track, so the errors are taken over the other rows:
a row is "in charge" when no node is in HOLD or SAFE in it nor in the
RECOVERY_S before it (the ramp_s blend and the re-engagement).

The errors are those of summary.json (record/src/metrics.cpp), over the
settled rows (t >= settle_s) in charge: position x_m - x_s, and on the
contact rows force f_op + f_env. The RFOB error fhat_s - f_env is taken over
every settled contact row, or over those in charge when asked (after SAFE's
zero current and HOLD's rest the slave's observer sees a step in its
inputs, and its estimate settles with the control).

task_space_errors: the same for two planar mechanisms' tips (run.sh's
realtime_pantograph_bilateral).

Used by tests/integration/run.sh (realtime_default, one plant: rows taken by
tick) and two_host.sh (two plants on their own clocks: the slave site's
columns interpolated to the master site's release instants).

Command line (one plant; prints the figures as JSON, the RFOB error over the
rows in charge):
    trace_check.py TRACE_CSV PERIOD_S SETTLE_S [REENGAGE_RATE_M_PER_S]
"""
import csv
import json
import math
import sys

RECOVERY_S = 0.25  # after a node's fail-safe episode: its ramp_s blend and the re-engagement


def read_rows(trace):
    with open(trace, newline="") as f:
        return list(csv.DictReader(f))


def control_in_charge(rows, period_s, reengage_rate_m_per_s=None, gap=None):
    """Per row: no node in HOLD or SAFE in it or the RECOVERY_S before.

    Every mode_<suffix> column is a node's mode. reengage_rate_m_per_s
    (safety.reengage_rate_m_per_s): re-engaging, the position functions
    start from where the arms are and return to their reference at this
    rate; given it, the window after a row with a node in HOLD or SAFE is
    RECOVERY_S plus the time that return takes from the row's position
    difference gap(row), by default |x_m - x_s| (a SAFE episode can leave
    the arms centimetres apart)."""
    modes = [c for c in rows[0] if c.startswith("mode_")] if rows else []
    gap = gap or (lambda r: abs(float(r["x_m"]) - float(r["x_s"])))
    held_until = -1
    out = []
    for k, r in enumerate(rows):
        if any(r[c] != "active" for c in modes):
            window_s = RECOVERY_S
            if reengage_rate_m_per_s:
                window_s += gap(r) / reengage_rate_m_per_s
            held_until = max(held_until, k + round(window_s / period_s))
        out.append(k > held_until)
    return out


def task_space_errors(trace, period_s, settle_s, master, slave, reengage_rate_m_per_s=None):
    """The task-space pair's figures of summary.json (record/src/metrics.cpp)
    over the settled rows in charge, from the tip columns of mechanisms
    `master` (with the operator) and `slave` (with the wall): position
    |p_m - p_s|, on the rows the wall pushes force |F_op + F_env|; and the
    fraction of the settled rows left out. One plant: rows taken by tick."""
    rows = read_rows(trace)
    f = lambda r, c: float(r[c])
    gap = lambda r: math.hypot(f(r, "tip_x_" + master) - f(r, "tip_x_" + slave),
                               f(r, "tip_y_" + master) - f(r, "tip_y_" + slave))
    in_charge = control_in_charge(rows, period_s, reengage_rate_m_per_s, gap)
    pos, force = [], []
    settled = 0
    for k, r in enumerate(rows):
        if k * period_s < settle_s:
            continue
        settled += 1
        if not in_charge[k]:
            continue
        pos.append(gap(r))
        fenv = (f(r, "fenv_x_" + slave), f(r, "fenv_y_" + slave))
        if fenv != (0.0, 0.0):
            force.append(math.hypot(f(r, "fop_x_" + master) + fenv[0],
                                    f(r, "fop_y_" + master) + fenv[1]))
    rms = lambda v: math.sqrt(sum(e * e for e in v) / len(v)) if v else float("nan")
    left_out = 1.0 - len(pos) / settled if settled else 1.0
    return {"position_error_rms_m": rms(pos), "force_error_rms_N": rms(force)}, left_out


def left_out_fraction(trace, period_s, settle_s, reengage_rate_m_per_s=None):
    """The share of the settled rows left out (the fail-safe engaged or
    less than RECOVERY_S after)."""
    rows = read_rows(trace)
    flags = [f for k, f in enumerate(control_in_charge(rows, period_s, reengage_rate_m_per_s))
             if k * period_s >= settle_s]
    return 1.0 - sum(flags) / len(flags) if flags else 1.0


def in_charge_errors(trace, period_s, settle_s, pm=None, ps=None, rfob_in_charge=False,
                     reengage_rate_m_per_s=None):
    """Position, force and RFOB error rms over the rows where the control was
    in charge, and the fraction of the settled rows left out.

    pm, ps: the master and slave sites' plant reports (clock_t0_ns,
    clock_skew_ppm) when the two manipulators run on plants of their own:
    the slave site's columns are then taken at the master site's release
    instants (linear interpolation between the slave's ticks). Without them
    (one plant) the rows are taken as they are, tick by tick.
    rfob_in_charge: the RFOB error over the rows in charge only, not over
    every settled contact row. reengage_rate_m_per_s: see control_in_charge."""
    rows = read_rows(trace)
    in_charge = control_in_charge(rows, period_s, reengage_rate_m_per_s)
    col = lambda name: [float(r[name]) for r in rows]
    xm, fop, xs, fenv, fhat_s = col("x_m"), col("f_op"), col("x_s"), col("f_env"), col("fhat_s")
    contact = [r["contact"] in ("1", "true") for r in rows]
    period_ns = period_s * 1e9
    pos, force, rfob = [], [], []
    settled = 0
    for k in range(len(rows)):
        if k * period_s < settle_s:
            continue
        settled += 1
        if not in_charge[k]:
            continue
        if pm is None:
            j, w = k, 0.0
        else:
            release = pm["clock_t0_ns"] + round(k * period_ns * (1 + pm["clock_skew_ppm"] * 1e-6))
            u = (release - ps["clock_t0_ns"]) / (period_ns * (1 + ps["clock_skew_ppm"] * 1e-6))
            j = math.floor(u)
            if j < 0 or j + 1 >= len(rows):
                continue
            w = u - j
        at = lambda c: c[j] if w == 0.0 else (1 - w) * c[j] + w * c[j + 1]
        pos.append(xm[k] - at(xs))
        if contact[j if w < 0.5 else j + 1]:
            force.append(fop[k] + at(fenv))
    for k in range(len(rows)):
        if k * period_s >= settle_s and contact[k] and (in_charge[k] or not rfob_in_charge):
            rfob.append(fhat_s[k] - fenv[k])
    rms = lambda v: math.sqrt(sum(e * e for e in v) / len(v)) if v else float("nan")
    left_out = 1.0 - len(pos) / settled if settled else 1.0
    return {"position_error_rms_m": rms(pos), "force_error_rms_N": rms(force),
            "rfob_error_rms_N": rms(rfob)}, left_out


if __name__ == "__main__":
    if len(sys.argv) not in (4, 5):
        sys.exit(__doc__)
    errors, left_out = in_charge_errors(sys.argv[1], float(sys.argv[2]), float(sys.argv[3]),
                                        rfob_in_charge=True,
                                        reengage_rate_m_per_s=float(sys.argv[4]) if len(sys.argv) == 5 else None)
    print(json.dumps(dict(errors, left_out_fraction=left_out)))
