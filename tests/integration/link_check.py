#!/usr/bin/env python3
"""The delays a realtime run through teleop_link measured, against the
in-process run of the same link and seed (run.sh realtime_delayed,
two_host.sh's bridged part).

Each end measures its tick less the sample's: the delay plus (states) or
less (commands) the offset between the two sites' ticks, which start
aligned by the clock offset estimate through the jittered link (its error
is at most 3 jitter_s: the delays are clamped to 3 sigma). So the two
directions' mean median is the delay, and their half difference the
offset. A realtime end takes a sample at its first tick after it arrived:
the delay rounded up to ticks, where the in-process run rounds to the
nearest (half a tick less on average).
"""


def delay_checks(rt, sim, jitter_s, period_s, remote="s"):
    """[(ok, text)] for the summaries `rt` and `sim` (summary.json) of the
    manipulator whose trace suffix is `remote`."""
    p50 = {}
    for run, summary in (("rt", rt), ("sim", sim)):
        d = summary["link"]["manipulators"][remote]["delivered_delay_s"]
        p50[run] = (d["states"]["p50"], d["commands"]["p50"])
    mean = {k: (v[0] + v[1]) / 2 for k, v in p50.items()}
    offset = (p50["rt"][0] - p50["rt"][1]) / 2
    return [
        (abs(mean["rt"] - (mean["sim"] + 0.5 * period_s)) <= period_s + 1e-9,
         "one-way delay delivered, p50 %.1f ms (states %.1f, commands %.1f), in process %.1f ms "
         "+ half a tick (within a tick)"
         % (1e3 * mean["rt"], 1e3 * p50["rt"][0], 1e3 * p50["rt"][1], 1e3 * mean["sim"])),
        (abs(offset) <= 3 * jitter_s + period_s + 1e-9,
         "the sites' ticks %.1f ms apart (the coordinator's ahead), within 3 jitter_s + a tick"
         % (1e3 * offset)),
    ]
