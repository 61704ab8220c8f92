#!/usr/bin/env python3
"""The clock offsets each process estimated of its peers from the heartbeats'
round trips (the reports' "clock_offsets"; docs/architecture.md, "Clock
offsets"), judged where every process shares CLOCK_MONOTONIC (one machine,
network namespaces included), so every true offset is 0: each estimate must
satisfy |offset| <= uncertainty + SLACK_US, and every process must have an
estimate of every other process of the run.

Used by tests/integration/two_host.sh.

Command line: clock_check.py DIR NAME... (the reports DIR/NAME.json); exit 1
when a bar is missed.
"""
import json
import sys

SLACK_US = 20.0


def check_offsets(directory, names):
    """(ok, lines, largest uncertainty in us) over the reports of `names`."""
    ok = True
    lines = []
    largest = 0.0
    for name in names:
        offsets = json.load(open("%s/%s.json" % (directory, name))).get("clock_offsets", {})
        estimated = {peer: o for peer, o in offsets.items() if "offset_us" in o}
        good = len(estimated) >= len(names) - 1
        parts = []
        for peer, o in sorted(estimated.items()):
            within = abs(o["offset_us"]) <= o["uncertainty_us"] + SLACK_US
            good &= within
            largest = max(largest, o["uncertainty_us"])
            parts.append("%s %+.1f ± %.1f us (rtt min %.1f, median %.1f, %d samples)%s"
                         % (peer, o["offset_us"], o["uncertainty_us"], o["round_trip_min_us"],
                            o["round_trip_median_us"], o["samples"], "" if within else " OUT"))
        missing = sorted(set(offsets) - set(estimated))
        if missing:
            parts.append("no estimate of " + ", ".join(missing))
        lines.append("    %s clock offsets seen by %s (%d of %d peers): %s"
                     % ("ok  " if good else "FAIL", name, len(estimated), len(names) - 1, "; ".join(parts)))
        ok &= good
    lines.append("    %s every estimated offset |offset| <= uncertainty + %g us (true offset 0); "
                 "largest uncertainty %.1f us" % ("ok  " if ok else "FAIL", SLACK_US, largest))
    return ok, lines, largest


if __name__ == "__main__":
    good, text, _ = check_offsets(sys.argv[1], sys.argv[2:])
    print("\n".join(text))
    sys.exit(0 if good else 1)
