#!/usr/bin/env python3
"""The nodes' inner loop against the single-rate loop (docs/control.md, "The
inner loop"): the bilateral pair with the thesis's 500 Hz (3141.6 rad/s)
observers at 1 ms alone and under a 0.1 ms inner loop, beside
default.yaml's 500 rad/s observers, as a table of position error RMS, force
error RMS (summary.json's position_error_rms_m and force_error_rms_N) and
control effort (each function's control_rms_A, and the RMS of the change
of the drive currents over 1 ms from trace.csv).

Runs teleop_sim on scenarios/bilateral_inner_loop.yaml and default.yaml and
on variants of them written beside the runs (the edits are listed in
CASES), each for its file's 60 s, then prints the table, or writes it into
docs/control.md between its markers (--write), or checks that
docs/control.md holds it (--check, exit 1 on a difference).

Usage: tools/compare_inner_loop.py BUILD_DIR [--write | --check] [--jobs N] [--keep DIR]
"""

import concurrent.futures
import csv
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from compare_observers import figure, parse_compare_args, update_doc, variant  # noqa: E402

BEGIN = "<!-- compare_inner_loop: begin (tools/compare_inner_loop.py --write) -->"
END = "<!-- compare_inner_loop: end -->"
SETTLE_S = 2.0  # both files' settle_s
STEP_S = 1e-3   # the current's change is taken over one coordinator tick

# Edits: (text, replacement, how many times the file holds the text); each
# replaces every occurrence.
SINGLE = ("inner_period_s: 0.0001\n", "", 1)
FAST = ("period_s: 0.001\n", "period_s: 0.0001\n", 1)
INNER = ("period_s: 0.001\n", "period_s: 0.001\ninner_period_s: 0.0001\n", 1)
SLOW_VELOCITY = ("velocity_cutoff_rad_s: 3141.6", "velocity_cutoff_rad_s: 500", 2)
ENCODER = ("    current_limit_A: 50.0\n",
           "    current_limit_A: 50.0\n    encoder_resolution_m: 1.0e-6\n", 2)
THESIS, DEFAULT = "bilateral_inner_loop", "default"

# (label, DOB cutoff rad/s, the nodes' step s, base scenario, edits).
CASES = [
    ("1 ms single-rate, 3141.6 rad/s", 3141.6, 1e-3, THESIS, [SINGLE]),
    ("1 ms, inner loop 0.1 ms, 3141.6 rad/s (bilateral_inner_loop.yaml)", 3141.6, 1e-4,
     THESIS, []),
    ("1 ms single-rate, 500 rad/s (default.yaml)", 500.0, 1e-3, DEFAULT, []),
    ("1 ms, inner loop 0.1 ms, 500 rad/s", 500.0, 1e-4, DEFAULT, [INNER]),
    ("0.1 ms single-rate (the coordinator too), 3141.6 rad/s", 3141.6, 1e-4, THESIS,
     [SINGLE, FAST]),
    ("1 ms, inner loop 0.1 ms, 3141.6 rad/s, velocity filter 500 rad/s", 3141.6, 1e-4, THESIS,
     [SLOW_VELOCITY]),
    ("1 ms single-rate, 3141.6 rad/s, 1 µm encoder", 3141.6, 1e-3, THESIS, [SINGLE, ENCODER]),
    ("1 ms, inner loop 0.1 ms, 3141.6 rad/s, 1 µm encoder", 3141.6, 1e-4, THESIS, [ENCODER]),
    ("1 ms single-rate, 500 rad/s, 1 µm encoder", 500.0, 1e-3, DEFAULT, [ENCODER]),
]


def current_step_rms(trace, period_s):
    """RMS over t >= SETTLE_S of i(t) − i(t − 1 ms), both drive currents: of
    every row of a 1 ms trace, of every tenth of a 0.1 ms one."""
    stride = round(STEP_S / period_s)
    with open(trace, encoding="utf-8") as f:
        header = f.readline().rstrip("\n").split(",")
        t_col, cols = header.index("t"), [header.index("i_m"), header.index("i_s")]
        width = max([t_col] + cols) + 1
        last, total, count = None, 0.0, 0
        for k, line in enumerate(f):
            if k % stride:
                continue
            row = line.split(",", width)
            now = [float(row[c]) for c in cols]
            if last is not None and float(row[t_col]) >= SETTLE_S:
                total += sum((a - b) ** 2 for a, b in zip(now, last))
                count += len(now)
            last = now
    return math.sqrt(total / count)


def run(sim, name, base, edits, out_root):
    """Runs one case in out_root/name: its summary.json and current step RMS."""
    scenario = variant(base, edits, out_root, name)
    out = os.path.join(out_root, name)
    subprocess.run([sim, scenario, "--out", out, "--force", "--no-plot", "--quiet"], check=True)
    with open(os.path.join(out, "summary.json"), encoding="utf-8") as f:
        summary = json.load(f)
    return summary, current_step_rms(os.path.join(out, "trace.csv"), summary["period_s"])


def table(results):
    lines = [
        "| loop, observers | DOB g·Ts | position error rms | force error rms | "
        "control rms, position difference / force sum (A) | current change over 1 ms, rms (A) |",
        "| --- | --- | --- | --- | --- | --- |",
    ]
    for (label, g, step, _, _), (m, di) in results:
        functions = m["functions"]
        lines.append("| %s | %s | %s µm = %s %% | %s N = %s %% | %s / %s | %s |" % (
            label, figure(g * step), figure(m["position_error_rms_m"] * 1e6),
            figure(m["position_error_ratio"] * 100), figure(m["force_error_rms_N"]),
            figure(m["force_error_ratio"] * 100),
            figure(functions["position_difference"]["control_rms_A"]),
            figure(functions["force_sum"]["control_rms_A"]), figure(di)))
    return "\n".join(lines) + "\n"


def main():
    args, sim = parse_compare_args("compare_inner_loop", __doc__.split("\n\n")[0])
    out_root = args.keep or tempfile.mkdtemp(prefix="compare_inner_loop_")
    os.makedirs(out_root, exist_ok=True)
    with concurrent.futures.ThreadPoolExecutor(max_workers=max(1, args.jobs)) as pool:
        futures = [pool.submit(run, sim, "inner%d" % k, c[3], c[4], out_root)
                   for k, c in enumerate(CASES)]
        try:
            results = [f.result() for f in futures]
        except subprocess.CalledProcessError as e:
            sys.exit("compare_inner_loop: a run failed: %s" % e)
    if not args.keep:
        shutil.rmtree(out_root, ignore_errors=True)
    for (label, *_), (m, _) in zip(CASES, results):
        if not m["finite"] or m["position_error_rms_m"] is None or m["force_error_rms_N"] is None:
            sys.exit("compare_inner_loop: %s: no finite figures" % label)
    text = table(list(zip(CASES, results)))
    if args.write or args.check:
        update_doc("compare_inner_loop", [(BEGIN, END, text)], args.write, args.check)
        if args.check:
            return
    sys.stdout.write(text)


if __name__ == "__main__":
    main()
