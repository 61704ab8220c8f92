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
import json
import math
import os
import subprocess
import sys
import shutil
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DOC = os.path.join(ROOT, "docs", "control.md")
BEGIN = "<!-- compare_observers: begin (tools/compare_observers.py --write) -->"
END = "<!-- compare_observers: end -->"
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


def variant(base, edits, directory, index):
    """The scenario file of a case: the shipped one, or a copy with its edits
    in `directory` (its model path made absolute, so that it resolves)."""
    path = os.path.join(ROOT, "scenarios", base + ".yaml")
    if not edits:
        return path
    with open(path, encoding="utf-8") as f:
        text = f.read()
    model = "model: ../models/"
    edits = edits + [(model, "model: " + os.path.join(ROOT, "models") + "/")]
    for old, new in edits:
        if old not in text:
            sys.exit("compare_observers: %s.yaml no longer holds %r" % (base, old))
        text = text.replace(old, new, 1)
    copy = os.path.join(directory, "case%d.yaml" % index)
    with open(copy, "w", encoding="utf-8") as f:
        f.write(text)
    return copy


def run_case(sim, index, case, out_root, duration):
    label, placement, noise, base, edits = case
    scenario = variant(base, edits, out_root, index)
    out = os.path.join(out_root, "case%d" % index)
    cmd = [sim, scenario, "--out", out, "--force", "--no-plot", "--quiet"]
    if duration:
        cmd += ["--duration", str(duration)]
    subprocess.run(cmd, check=True)
    with open(os.path.join(out, "summary.json"), encoding="utf-8") as f:
        summary = json.load(f)
    return label, placement, noise, summary["functions"]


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


def with_table(doc, text):
    if BEGIN not in doc or END not in doc:
        sys.exit("compare_observers: %s has no %s ... %s markers" % (DOC, BEGIN, END))
    head, rest = doc.split(BEGIN, 1)
    _, tail = rest.split(END, 1)
    return head + BEGIN + "\n" + text + END + tail


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("build_dir", help="the build directory (holds tools/teleop_sim)")
    mode = parser.add_mutually_exclusive_group()
    mode.add_argument("--write", action="store_true", help="write the table into docs/control.md")
    mode.add_argument("--check", action="store_true",
                      help="exit 1 unless docs/control.md holds the table")
    parser.add_argument("--duration", type=float, default=None,
                        help="run each case this long (s) instead of its duration_s")
    parser.add_argument("--jobs", type=int, default=os.cpu_count() or 1,
                        help="cases run at once (default: the cores)")
    parser.add_argument("--keep", help="keep the runs in this directory")
    args = parser.parse_args()
    sim = os.path.join(args.build_dir, "tools", "teleop_sim", "teleop_sim")
    if not os.access(sim, os.X_OK):
        sys.exit("compare_observers: no teleop_sim at %s (build first)" % sim)
    if args.duration is not None and not (args.duration > 0 and math.isfinite(args.duration)):
        sys.exit("compare_observers: --duration must be a positive number of seconds")
    if (args.write or args.check) and args.duration is not None:
        sys.exit("compare_observers: --write and --check take the files' own durations")
    out_root = args.keep or tempfile.mkdtemp(prefix="compare_observers_")
    os.makedirs(out_root, exist_ok=True)
    with concurrent.futures.ThreadPoolExecutor(max_workers=max(1, args.jobs)) as pool:
        futures = [pool.submit(run_case, sim, k, c, out_root, args.duration)
                   for k, c in enumerate(CASES)]
        try:
            results = [f.result() for f in futures]
        except subprocess.CalledProcessError as e:
            sys.exit("compare_observers: a run failed: %s" % e)
    text = table(results)
    if not args.keep:
        shutil.rmtree(out_root, ignore_errors=True)
    if args.write or args.check:
        with open(DOC, encoding="utf-8") as f:
            doc = f.read()
        updated = with_table(doc, text)
        if args.check:
            if updated != doc:
                sys.stdout.write(text)
                sys.exit("compare_observers: docs/control.md does not hold this table")
            print("compare_observers: docs/control.md holds the table")
            return
        with open(DOC, "w", encoding="utf-8") as f:
            f.write(updated)
        print("compare_observers: wrote the table into docs/control.md")
    sys.stdout.write(text)


if __name__ == "__main__":
    main()
