#!/usr/bin/env python3
"""The delay study (docs/control.md, "The delay study"): the bilateral pair
of default_delayed.yaml over a link of one-way delay d = 0, 5, 10, 25, 50
and 100 ms (both directions, jitter 10 % of d, 1 % loss, the file's seed),
without delay compensation and with TDPA, each node correcting the
command for its own state (link.own_state_correction true, the default)
and applying it as sent (false): 24 runs of the file's 30 s, as a table.

Every run is default_delayed.yaml with safety.max_delay_s removed (the study
measures the control, not the disengage on delay) and these text edits
(edits()), everything else of the file byte for byte: link.delay_s = d,
link.jitter_s = 0.1·d, delay_compensation none or tdpa, and for "as sent"
a line `own_state_correction: false` under `link:`. Each run's variant
file and outputs are out_root/<name> (e.g. as_sent_025ms_none).

The columns: position error RMS (summary.json position_error_rms_m, and as
a % of master_motion_p2p_m), force error RMS (force_error_rms_N), peak
|ε_x−| (the largest |x_m − x_s| of trace.csv's rows with t ≥ settle_s,
2 s), the energy generated (link.energy_generated_J), the lowest observed
port energy (the least of link.manipulators.*.min_energy_J) and TDPA's
largest damping (the largest of link.manipulators.*.max_damping_Ns_per_m;
"—" without TDPA) and the ticks the nodes spent in HOLD (the sum of
link.manipulators.*.hold_ticks: the watchdog on gaps between arrivals), each
to three significant digits (energies below
1 nJ written 0: the ledgers' rounding). A run is stable when all of these hold:
  - summary.json's finite is true,
  - no SAFE tick: every link.manipulators.*.safe_ticks is 0,
  - both positions inside the workspace (the default walls): |x_m| < 1 m
    and |x_s| < 1 m in every row of trace.csv,
  - peak |ε_x−| ≤ 50 mm, half the operator's intended motion (the
    intent's 50 mm amplitude: 100 mm peak to peak; the master's own motion
    would grow with an oscillation that drags it along),
  - no drive at its current limit at t ≥ settle_s (bit 4 of limit_m,
    limit_s: an oscillation pinned at the limit is not stable).

Runs BUILD_DIR/tools/teleop_sim/teleop_sim on the variants, written beside
the runs, then prints the table, or writes it into docs/control.md between
its markers (--write), or checks that docs/control.md holds it (--check,
exit 1 on a difference).

Usage: tools/compare_delay.py BUILD_DIR [--write | --check] [--jobs N] [--keep DIR]
"""

import concurrent.futures
import difflib
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from compare_observers import DOC, parse_compare_args, update_doc, variant  # noqa: E402

TOOL = "compare_delay"
BEGIN = "<!-- compare_delay: begin (tools/compare_delay.py --write) -->"
END = "<!-- compare_delay: end -->"
BASE = "default_delayed"
SETTLE_S = 2.0     # the file's settle_s
WALL_M = 1.0       # the default workspace walls, ±1 m
MAX_EPS_M = 0.05   # stable: peak |ε_x−| at most half the intent's 100 mm
CURRENT_LIMIT_BIT = 4  # control::limit_current in the trace's limit_<i> columns
# Energies below 1 nJ are the ledgers' rounding (TDPA keeps each W_i ≥ 0 to
# within ~1e-16 J) and are written 0.
ENERGY_FLOOR_J = 1e-9

DELAYS_MS = [0, 5, 10, 25, 50, 100]
COMPENSATIONS = ["none", "tdpa"]
# (label, link.own_state_correction)
CORRECTIONS = [("own state", True), ("as sent", False)]

# Edits of default_delayed.yaml: (text, replacement, how many times the file
# holds the text); each replaces every occurrence.
NO_MAX_DELAY = ("  max_delay_s: 0.1\n", "", 1)
LINK_DELAY = "  delay_s: 0.025\n  jitter_s: 0.0025\n"
AS_SENT = ("link:\n", "link:\n  own_state_correction: false\n", 1)
COMPENSATION = "delay_compensation: tdpa\n"


def seconds(ms, scale=1.0):
    """ms·scale in seconds as a short decimal (0.025, 0.0025, 0)."""
    return "%g" % (ms * scale / 1000.0)


def edits(delay_ms, compensation, own_state):
    """The edits of default_delayed.yaml for one case."""
    result = [
        NO_MAX_DELAY,
        (LINK_DELAY, "  delay_s: %s\n  jitter_s: %s\n" % (seconds(delay_ms),
                                                          seconds(delay_ms, 0.1)), 1),
        (COMPENSATION, "delay_compensation: %s\n" % compensation, 1),
    ]
    if not own_state:
        result.append(AS_SENT)
    return result


CASES = [(label, own, d, c) for label, own in CORRECTIONS for d in DELAYS_MS
         for c in COMPENSATIONS]


def name_of(own, delay_ms, compensation):
    return "%s_%03dms_%s" % ("own_state" if own else "as_sent", delay_ms, compensation)


def trace_figures(path):
    """From trace.csv: the peak |x_m − x_s| over t ≥ SETTLE_S, whether both
    positions stayed inside the walls (|x| < WALL_M) in every row (nan or inf
    is outside and makes the peak nan or inf), and whether no drive was at
    its current limit at t ≥ SETTLE_S."""
    with open(path, encoding="utf-8") as f:
        header = f.readline().rstrip("\n").split(",")
        cols = [header.index(c) for c in ("t", "x_m", "x_s", "limit_m", "limit_s")]
        t_col, m_col, s_col, lm_col, ls_col = cols
        width = max(cols) + 1
        peak, inside, unsaturated = 0.0, True, True
        for line in f:
            row = line.split(",", width)
            x_m, x_s = float(row[m_col]), float(row[s_col])
            if not (abs(x_m) < WALL_M and abs(x_s) < WALL_M):
                inside = False
            if float(row[t_col]) >= SETTLE_S:
                e = abs(x_m - x_s)
                peak = e if math.isnan(e) else max(peak, e)  # a nan stays
                if (int(row[lm_col]) | int(row[ls_col])) & CURRENT_LIMIT_BIT:
                    unsaturated = False
    return peak, inside, unsaturated


def run(sim, name, case_edits, out_root):
    """Runs one case in out_root/name: its summary.json and trace figures."""
    scenario = variant(BASE, case_edits, out_root, name)
    out = os.path.join(out_root, name)
    done = subprocess.run([sim, scenario, "--out", out, "--force", "--no-plot", "-q"],
                          stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    if done.returncode != 0:
        raise RuntimeError("variant %s (%s): teleop_sim exited %d%s" % (
            name, scenario, done.returncode,
            (":\n" + done.stdout.rstrip()) if done.stdout.strip() else ""))
    with open(os.path.join(out, "summary.json"), encoding="utf-8") as f:
        summary = json.load(f)
    return (summary,) + trace_figures(os.path.join(out, "trace.csv"))


def number(value, scale=1.0, floor=0.0):
    """value·scale to three significant digits, trailing zeros kept and
    without an exponent (0.0171, 0.400, 377000), "−" for a minus; "0" when
    |value| < floor (before scaling); "—" when there is none or it is not
    finite. (figure() would drop the zeros and write 1.49e+06.)"""
    if value is None or not math.isfinite(value * scale):
        return "—"
    if value == 0 or abs(value) < floor:
        return "0"
    value *= scale
    exponent = math.floor(math.log10(abs(value)))
    rounded = round(value, 2 - exponent)
    if abs(rounded) >= 10.0 ** (exponent + 1):  # 99.96 became 100.0
        exponent += 1
        rounded = round(value, 2 - exponent)
    return ("%.*f" % (max(0, 2 - exponent), rounded)).replace("-", "−")


def least(values):
    values = [v for v in values if v is not None]
    return min(values) if values else None


def most(values):
    values = [v for v in values if v is not None]
    return max(values) if values else None


def stable(summary, peak, inside, unsaturated):
    manipulators = summary["link"]["manipulators"].values()
    return (summary["finite"] is True
            and all(m["safe_ticks"] == 0 for m in manipulators)
            and inside and unsaturated
            and math.isfinite(peak) and peak <= MAX_EPS_M)


def row(case, result):
    label, _, delay_ms, compensation = case
    summary, peak, inside, unsaturated = result
    link = summary["link"]
    manipulators = list(link["manipulators"].values())
    rms, p2p = summary["position_error_rms_m"], summary["master_motion_p2p_m"]
    share = rms / p2p if rms is not None and p2p else None
    min_energy = least(m["min_energy_J"] for m in manipulators)
    damping = (number(most(m["max_damping_Ns_per_m"] for m in manipulators))
               if compensation == "tdpa" else "—")
    holds = sum(m["hold_ticks"] for m in manipulators)
    return "| %s | %d | %s | %s | %s = %s %% | %s | %s | %s | %s | %s | %d |" % (
        label, delay_ms, compensation, "yes" if stable(summary, peak, inside, unsaturated) else "no",
        number(rms, 1e3), number(share, 100), number(summary["force_error_rms_N"]),
        number(peak, 1e3), number(link["energy_generated_J"], 1e3, ENERGY_FLOOR_J),
        number(min_energy, 1e3, ENERGY_FLOOR_J), damping, holds)


def table(results):
    lines = [
        "| correction | one-way delay (ms) | compensation | stable | position error rms (mm) "
        "| force error rms (N) | peak \\|ε_x−\\| (mm) | energy generated (mJ) "
        "| lowest port energy (mJ) | TDPA's largest damping (N·s/m) | HOLD ticks |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    lines += [row(case, result) for case, result in zip(CASES, results)]
    return "\n".join(lines) + "\n"


def show_difference(text):
    """Prints how docs/control.md's table differs from `text` (a unified diff
    of the lines between the markers), if it does."""
    with open(DOC, encoding="utf-8") as f:
        doc = f.read()
    if BEGIN not in doc or END not in doc:
        return  # update_doc says so
    held = doc.split(BEGIN, 1)[1].split(END, 1)[0].lstrip("\n")
    if held != text:
        sys.stdout.writelines(difflib.unified_diff(
            held.splitlines(True), text.splitlines(True),
            "docs/control.md", "compare_delay.py"))
        sys.stdout.write("\n")


def main():
    args, sim = parse_compare_args(TOOL, __doc__.split("\n\n")[0])
    out_root = args.keep or tempfile.mkdtemp(prefix=TOOL + "_")
    os.makedirs(out_root, exist_ok=True)
    failures = []
    with concurrent.futures.ThreadPoolExecutor(max_workers=max(1, args.jobs)) as pool:
        futures = [pool.submit(run, sim, name_of(own, d, c), edits(d, c, own), out_root)
                   for _, own, d, c in CASES]
        results = []
        for future in futures:
            try:
                results.append(future.result())
            except RuntimeError as e:
                failures.append(str(e))
    if failures:
        sys.exit("%s: %d run(s) failed (the runs are kept in %s):\n%s" % (
            TOOL, len(failures), out_root, "\n".join(failures)))
    if not args.keep:
        shutil.rmtree(out_root, ignore_errors=True)
    text = table(results)
    if args.check:
        show_difference(text)
    if args.write or args.check:
        update_doc(TOOL, [(BEGIN, END, text)], args.write, args.check)
        if args.check:
            return
    sys.stdout.write(text)


if __name__ == "__main__":
    main()
