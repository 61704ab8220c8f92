#!/usr/bin/env python3
"""Robot-space vs function-space disturbance observers on the three-legged
platform (thesis §5.6.2, Fig 5-25) as a table: error RMS and max per
function and the control RMS, for each observer placement, with the same
noise seeds.

Runs teleop_sim on scenarios/thesis_three_legged_robot_dob.yaml and
thesis_three_legged_function_dob.yaml, and on variants of them written
beside the runs (the edits are listed in CASES), then prints the table, or
writes it into docs/control.md between its markers (--write), or checks
that docs/control.md holds it (--check, exit 1 on a difference).

Usage: tools/compare_observers.py BUILD_DIR [--write | --check]
                                  [--duration S] [--jobs N] [--keep DIR]
"""

import argparse
import concurrent.futures
import csv
import json
import math
import os
import subprocess
import sys
import shutil
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
TOOL = "compare_observers"
DOC = os.path.join(ROOT, "docs", "control.md")
BEGIN = "<!-- compare_observers: begin (tools/compare_observers.py --write) -->"
END = "<!-- compare_observers: end -->"
BILATERAL_BEGIN = "<!-- compare_observers bilateral: begin (tools/compare_observers.py --write) -->"
BILATERAL_END = "<!-- compare_observers bilateral: end -->"
FUNCTIONS = ["translation", "rotation_12", "rotation_13"]
# Simulink's band-limited white noise of power 2e-6 sampled every 0.1 ms
# has the standard deviation sqrt(2e-6 / 1e-4) = 0.1414 N: the other
# reading of §5.6.2's "Amplitude: 2e-6".
STRONG = "0.1414"

# (label, observer placement, noise σ as written, base scenario, edits):
# each edit replaces the first occurrence of a text with another.
TRANSLATION_2000 = ("    coefficients: [1, 1, 1]\n",
                    "    coefficients: [1, 1, 1]\n    dob_cutoff_rad_s: 2000\n")
CASES = [
    ("robot space, g = 500", "robot", "2e-6", "thesis_three_legged_robot_dob", []),
    ("function space, g = 500", "function", "2e-6", "thesis_three_legged_function_dob", []),
    ("function space, translation g = 2000", "function", "2e-6",
     "thesis_three_legged_function_dob", [TRANSLATION_2000]),
    ("robot space, g = 500", "robot", STRONG, "thesis_three_legged_robot_dob",
     [("amplitude: 2.0e-6, bandwidth", "amplitude: %s, bandwidth" % STRONG)] * 3),
    ("function space, g = 500", "function", STRONG, "thesis_three_legged_function_dob",
     [("amplitude: 2.0e-6, bandwidth", "amplitude: %s, bandwidth" % STRONG)] * 3),
    ("function space, translation g = 2000", "function", STRONG,
     "thesis_three_legged_function_dob",
     [("amplitude: 2.0e-6, bandwidth", "amplitude: %s, bandwidth" % STRONG)] * 3 +
     [TRANSLATION_2000]),
]


# The bilateral pair (rk4, 60 s each): (label, base scenario, edits).
FORCE_2000 = "    dob_cutoff_rad_s: 2000   # the position difference keeps its legs' 500 rad/s\n"
BILATERAL_CASES = [
    ("robot space, 500 rad/s (default.yaml)", "default", []),
    ("function space, both rows 500 rad/s", "bilateral_function_dob", [(FORCE_2000, "")]),
    ("function space, force sum 2000 rad/s (bilateral_function_dob.yaml)",
     "bilateral_function_dob", []),
    ("function space, both rows 2000 rad/s", "bilateral_function_dob",
     [("    coefficients: [1, -1]\n", "    coefficients: [1, -1]\n    dob_cutoff_rad_s: 2000\n")]),
]


def variant(base, edits, directory, name):
    """The scenario file of a case: the shipped one, or a copy with its edits
    in `directory` (its model path made absolute, so that it resolves). An
    edit (old, new) replaces the first `old`; (old, new, count) replaces all
    of them and there must be exactly `count`."""
    path = os.path.join(ROOT, "scenarios", base + ".yaml")
    if not edits:
        return path
    with open(path, encoding="utf-8") as f:
        text = f.read()
    model = "model: ../models/"
    if model in text:
        edits = edits + [(model, "model: " + os.path.join(ROOT, "models") + "/")]
    for old, new, *count in edits:
        if count and text.count(old) != count[0]:
            sys.exit("%s: %s.yaml holds %r %d times, not %d" %
                     (TOOL, base, old, text.count(old), count[0]))
        if old not in text:
            sys.exit("%s: %s.yaml no longer holds %r" % (TOOL, base, old))
        text = text.replace(old, new, *([] if count else [1]))
    copy = os.path.join(directory, name + ".yaml")
    with open(copy, "w", encoding="utf-8") as f:
        f.write(text)
    return copy


def run(sim, name, base, edits, out_root, duration):
    """Runs one case in out_root/name; its summary.json and its directory."""
    scenario = variant(base, edits, out_root, name)
    out = os.path.join(out_root, name)
    cmd = [sim, scenario, "--out", out, "--force", "--no-plot", "--quiet"]
    if duration:
        cmd += ["--duration", str(duration)]
    subprocess.run(cmd, check=True)
    with open(os.path.join(out, "summary.json"), encoding="utf-8") as f:
        return json.load(f), out


def largest_differences(dir_a, dir_b):
    """The largest |Δx| (m) and |Δi| (A) of any leg between two runs' traces."""
    with open(os.path.join(dir_a, "trace.csv"), encoding="utf-8") as fa, \
            open(os.path.join(dir_b, "trace.csv"), encoding="utf-8") as fb:
        ra, rb = csv.reader(fa), csv.reader(fb)
        header = next(ra)
        next(rb)
        xs = [header.index("x_leg%d" % i) for i in (1, 2, 3)]
        cs = [header.index("i_leg%d" % i) for i in (1, 2, 3)]
        dx = di = 0.0
        for a, b in zip(ra, rb):
            dx = max([dx] + [abs(float(a[c]) - float(b[c])) for c in xs])
            di = max([di] + [abs(float(a[c]) - float(b[c])) for c in cs])
    return dx, di


def figure(value):
    """Three significant digits without an exponent (3760, 0.0807)."""
    return "%g" % float("%.3g" % value)


def nm(value):
    return figure(value * 1e9)


def table(results):
    lines = [
        "| observers | noise σ (N) | " +
        " | ".join("%s rms / max (nm)" % f for f in FUNCTIONS) +
        " | control rms, translation / rotations (mA) |",
        "| --- | --- | " + " | ".join("---" for _ in FUNCTIONS) + " | --- |",
    ]
    for label, _, noise, functions in results:
        cells = []
        for f in FUNCTIONS:
            m = functions[f]
            cells.append("%s / %s" % (nm(m["error_rms"]), nm(m["error_max"])))
        control = "%s / %s, %s" % tuple(
            figure(functions[f]["control_rms_A"] * 1e3) for f in FUNCTIONS)
        lines.append("| %s | %s | %s | %s |" % (label, noise, " | ".join(cells), control))
    return "\n".join(lines) + "\n"


def bilateral_table(summaries):
    lines = ["| observers | position error rms | force error rms |", "| --- | --- | --- |"]
    for label, m in summaries:
        lines.append("| %s | %s µm = %s %% | %s N = %s %% |" % (
            label, figure(m["position_error_rms_m"] * 1e6),
            figure(m["position_error_ratio"] * 100), figure(m["force_error_rms_N"]),
            figure(m["force_error_ratio"] * 100)))
    return "\n".join(lines) + "\n"


def with_table(doc, begin, end, text):
    if begin not in doc or end not in doc:
        sys.exit("compare_observers: %s has no %s ... %s markers" % (DOC, begin, end))
    head, rest = doc.split(begin, 1)
    _, tail = rest.split(end, 1)
    return head + begin + "\n" + text + end + tail


def update_doc(tool, tables, write, check):
    """Writes `tables` ((begin, end, text) each) between their markers in
    docs/control.md (`write`), or exits 1 unless it holds them (`check`)."""
    with open(DOC, encoding="utf-8") as f:
        doc = f.read()
    updated = doc
    for begin, end, text in tables:
        updated = with_table(updated, begin, end, text)
    if check:
        if updated != doc:
            sys.stdout.write("\n".join(text for _, _, text in tables))
            sys.exit("%s: docs/control.md does not hold %s" %
                     (tool, "these tables" if len(tables) > 1 else "this table"))
        print("%s: docs/control.md holds the %s" % (tool, "tables" if len(tables) > 1 else "table"))
        return
    if write:
        with open(DOC, "w", encoding="utf-8") as f:
            f.write(updated)
        print("%s: wrote the %s into docs/control.md" %
              (tool, "tables" if len(tables) > 1 else "table"))


def parse_compare_args(tool, description, more=None):
    """The compare tools' command line (BUILD_DIR, --write | --check,
    --jobs, --keep, and what `more(parser)` adds): (args, the teleop_sim
    to run). Exits naming `tool` when there is no teleop_sim."""
    parser = argparse.ArgumentParser(description=description)
    parser.add_argument("build_dir", help="the build directory (holds tools/teleop_sim)")
    mode = parser.add_mutually_exclusive_group()
    mode.add_argument("--write", action="store_true", help="write the table into docs/control.md")
    mode.add_argument("--check", action="store_true",
                      help="exit 1 unless docs/control.md holds the table")
    if more:
        more(parser)
    parser.add_argument("--jobs", type=int, default=os.cpu_count() or 1,
                        help="cases run at once (default: the cores)")
    parser.add_argument("--keep", help="keep the runs in this directory")
    args = parser.parse_args()
    sim = os.path.join(args.build_dir, "tools", "teleop_sim", "teleop_sim")
    if not os.access(sim, os.X_OK):
        sys.exit("%s: no teleop_sim at %s (build first)" % (tool, sim))
    return args, sim


def main():
    args, sim = parse_compare_args(
        "compare_observers", __doc__.split("\n\n")[0],
        lambda p: p.add_argument("--duration", type=float, default=None,
                                 help="run each case this long (s) instead of its duration_s"))
    if args.duration is not None and not (args.duration > 0 and math.isfinite(args.duration)):
        sys.exit("compare_observers: --duration must be a positive number of seconds")
    if (args.write or args.check) and args.duration is not None:
        sys.exit("compare_observers: --write and --check take the files' own durations")
    out_root = args.keep or tempfile.mkdtemp(prefix="compare_observers_")
    os.makedirs(out_root, exist_ok=True)
    with concurrent.futures.ThreadPoolExecutor(max_workers=max(1, args.jobs)) as pool:
        platform = [pool.submit(run, sim, "platform%d" % k, c[3], c[4], out_root, args.duration)
                    for k, c in enumerate(CASES)]
        bilateral = [pool.submit(run, sim, "bilateral%d" % k, c[1], c[2], out_root, args.duration)
                     for k, c in enumerate(BILATERAL_CASES)]
        try:
            runs = [f.result() for f in platform]
            bilateral_runs = [f.result() for f in bilateral]
        except subprocess.CalledProcessError as e:
            sys.exit("compare_observers: a run failed: %s" % e)
    results = [(c[0], c[1], c[2], summary["functions"]) for c, (summary, _) in zip(CASES, runs)]
    dx, di = largest_differences(runs[0][1], runs[1][1])
    text = table(results) + (
        "\nBetween the two g = 500 runs at 2e-6 N, trace for trace: at most %.1e m in a leg "
        "and %.1e A in a current.\n" % (dx, di))
    bilateral_text = bilateral_table(
        [(c[0], summary) for c, (summary, _) in zip(BILATERAL_CASES, bilateral_runs)])
    if not args.keep:
        shutil.rmtree(out_root, ignore_errors=True)
    if args.write or args.check:
        update_doc(TOOL, [(BEGIN, END, text), (BILATERAL_BEGIN, BILATERAL_END, bilateral_text)],
                   args.write, args.check)
        if args.check:
            return
    sys.stdout.write(text + "\n" + bilateral_text)


if __name__ == "__main__":
    main()
