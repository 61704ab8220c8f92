"""The deadline-miss bar of a realtime run, against the machine's floor
measured in the same run.

A site clock (plant_sim, or a node with a local drive) releases each tick from
a SCHED_FIFO timer and counts the ticks it woke for more than half a period
late (plant_overruns): the instants the host took its vCPU, as cyclictest
would measure them. That share f = plant_overruns / ticks is the floor seen
from one vCPU. A tick's path (sensor, node, coordinator, command) runs
processes on every vCPU, and the host takes the others as often, where the
site clock cannot see it: a tick the clock released on time misses when any
vCPU on its path is taken while the tick is on it. By the union bound that
is at most n·f, with n the vCPUs the path can use (the machine's count, at
most the processes on the path). So a run passes with

    deadline misses on ticks released on time <= allowed + n·f.

On a quiet machine f is about 0 and the bar is the allowed share alone. The
CI run of 2026-12-24, on a host that took 6 to 30 % of the plant's wake-ups,
gave on-time misses of allowed + 1.1 to 1.4 × f, above the one-vCPU bar
(allowed + f) and within this one.

Used by run.sh (realtime_default, realtime_local_drives, realtime_inner_loop,
realtime_pantograph_bilateral) and security.sh.
"""
import os


def vcpus_on_path(processes):
    """The vCPUs a tick's path of `processes` processes can run on."""
    return max(1, min(os.cpu_count() or 1, processes))


def deadline_bar(allowed, overruns, ticks, processes):
    """(bar, floor f, n): the most deadline misses on ticks released on time
    a run may have, as a share of its ticks."""
    floor = overruns / max(1, ticks)
    n = vcpus_on_path(processes)
    return allowed + n * floor, floor, n


def describe(allowed, floor, n):
    return "%g %% + %d vCPUs x the machine's floor %.3f %%" % (100 * allowed, n, 100 * floor)
