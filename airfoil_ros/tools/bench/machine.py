# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The machine's own figures for the benchmarks: the bare-loop floor, CPU and RSS of a pid.

``bare_loop_figures`` runs the tick schedule of ``airfoil_ros.timing`` with no ROS
and no work: the misses and lateness the machine alone causes, which a node's
figures are read against. ``start_bare_loop`` runs it in another process beside a
case. ``process_cpu_seconds``, ``alive_cpu_seconds``, ``child_pids`` and ``process_rss_bytes``
read /proc.
"""

import json
import os
import subprocess
import sys
import time

from airfoil_ros.timing import Histogram, set_timer_slack, TickSchedule


def bare_loop_figures(rate_hz, duration_s, wake_early_ns=100_000, stall_ns=None):
    """Run a bare tick loop (no ROS, no work) in this thread: the machine's floor.

    Returns a dict of ticks, missed ticks, miss events and lateness p50/p99/max [us];
    with ``stall_ns``, also ``stalls``: [due, woken] wall-clock times [ns]
    (``time.time_ns``, the clock of ROS time) of every wake-up later than that
    after the first tick it missed was due, and ``misses``: [woken, missed ticks]
    of every wake-up that missed ticks (to count them over a span of a run).
    """
    set_timer_slack(1)
    wall_offset = time.time_ns() - time.monotonic_ns()
    schedule = TickSchedule(round(1e9 / rate_hz), time.monotonic_ns())
    lateness = Histogram()
    ticks = missed = events = 0
    stalls, misses = [], []
    end = time.monotonic_ns() + int(duration_s * 1e9)
    while time.monotonic_ns() < end:
        schedule.wait(wake_early_ns)
        woken = time.monotonic_ns()
        due_ns = schedule.start_ns + (schedule.index + 1) * schedule.period_ns
        periods, late = schedule.advance(woken)
        lateness.add(late)
        ticks += 1
        if periods > 1:
            missed += periods - 1
            events += 1
            misses.append([woken + wall_offset, periods - 1])
        if stall_ns is not None and woken - due_ns > stall_ns:     # from the first missed
            stalls.append([due_ns + wall_offset, woken + wall_offset])
    figures = {'ticks': ticks, 'missed': missed, 'events': events,
               'p50': lateness.percentile_us(50), 'p99': lateness.percentile_us(99),
               'max': lateness.max_ns / 1000}
    if stall_ns is not None:
        figures['stalls'], figures['misses'] = stalls, misses
    return figures


def process_cpu_seconds(pid):
    """User plus system CPU time of process ``pid`` [s], from /proc."""
    with open(f'/proc/{pid}/stat') as stream:
        fields = stream.read().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


def alive_cpu_seconds(pids):
    """Return ``{pid: process_cpu_seconds(pid)}`` for those of ``pids`` still running."""
    seconds = {}
    for pid in pids:
        try:
            seconds[pid] = process_cpu_seconds(pid)
        except FileNotFoundError:           # ended since it was listed
            pass
    return seconds


def child_pids(pid):
    """Process ids of the children of ``pid`` (e.g. the MCAP writer process)."""
    children = []
    for task in os.listdir(f'/proc/{pid}/task'):
        try:
            with open(f'/proc/{pid}/task/{task}/children') as stream:
                children += [int(child) for child in stream.read().split()]
        except FileNotFoundError:           # a thread that ended since the listing
            pass
    return children


def process_rss_bytes(pid):
    """Resident set size of process ``pid`` [bytes], from /proc."""
    with open(f'/proc/{pid}/status') as stream:
        for line in stream:
            if line.startswith('VmRSS:'):
                return int(line.split()[1]) * 1024
    raise ValueError(f'no VmRSS for pid {pid}')


def bare_loop(rate_hz, duration_s):
    """Run ``bare_loop_figures`` in a fresh Python process; return its dict."""
    return finish_bare_loop(start_bare_loop(rate_hz, duration_s))


def start_bare_loop(rate_hz, duration_s, stall_ns=None):
    """Start ``bare_loop_figures`` in another process (``finish_bare_loop`` reads it)."""
    code = ('import json, sys; from airfoil_ros.tools.bench.machine import bare_loop_figures; '
            f'print(json.dumps(bare_loop_figures({float(rate_hz)}, {float(duration_s)}, '
            f'stall_ns={stall_ns!r})))')
    return subprocess.Popen([sys.executable, '-c', code], stdout=subprocess.PIPE, text=True)


def finish_bare_loop(process):
    """Wait for a ``start_bare_loop`` process; return its figures."""
    output, _ = process.communicate()
    if process.returncode != 0:
        raise RuntimeError(f'bare loop failed with exit code {process.returncode}')
    return json.loads(output)
