# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Fixed-rate tick scheduling and timing statistics (no ROS).

A tick loop runs on an absolute schedule ``t_k = t_0 + k T``: it sleeps to a
little before each deadline, spins to it, and when it wakes more than a period
late it skips to the newest due tick and reports how many it missed, so that a
model advanced by the skipped periods stays on the clock. A catch-up longer
than a bound is a ``ClockJump``: not stepped period by period, but reported.
"""

import ctypes
import ctypes.util
from dataclasses import dataclass
import os
import time

import numpy as np

_PR_SET_TIMERSLACK = 29


class Histogram:
    """Counts of durations in 1 us bins up to ``limit_us`` (fixed memory).

    Percentiles are exact to the bin width; the maximum is exact.
    """

    def __init__(self, limit_us=50_000):
        self._bins = np.zeros(limit_us + 1, dtype=np.int64)
        self._limit = limit_us
        self.count = 0
        self.max_ns = 0

    def add(self, duration_ns):
        """Count one duration [ns] (negative values count as zero)."""
        self._bins[min(max(duration_ns, 0) // 1000, self._limit)] += 1
        self.count += 1
        if duration_ns > self.max_ns:
            self.max_ns = duration_ns

    @property
    def limit_us(self):
        """Return the top bin [us]: a percentile there is only known to be at least this."""
        return self._limit

    def percentile_us(self, percent):
        """Return the ``percent`` percentile [us], or NaN when empty."""
        if self.count == 0:
            return float('nan')
        rank = int(np.ceil(percent / 100.0 * self.count))
        return float(np.searchsorted(np.cumsum(self._bins), max(rank, 1)))

    def clear(self):
        """Forget every count."""
        self._bins[:] = 0
        self.count = 0
        self.max_ns = 0


class TickSchedule:
    """The absolute schedule of a fixed-rate loop on ``time.monotonic_ns``.

    Parameters
    ----------
    period_ns : int
        Tick period [ns], > 0.
    start_ns : int
        Monotonic time of tick 0 [ns].
    """

    def __init__(self, period_ns, start_ns):
        if period_ns <= 0:
            raise ValueError(f'period_ns = {period_ns} must be > 0')
        self.period_ns = int(period_ns)
        self.start_ns = int(start_ns)
        self.index = 0

    @property
    def deadline_ns(self):
        """Monotonic time of the next tick [ns]."""
        return self.start_ns + (self.index + 1) * self.period_ns

    def wait(self, wake_early_ns):
        """Sleep to ``wake_early_ns`` before the next deadline, then spin to it."""
        deadline = self.deadline_ns
        remaining = deadline - time.monotonic_ns() - wake_early_ns
        if remaining > 0:
            time.sleep(remaining * 1e-9)
        while time.monotonic_ns() < deadline:
            pass

    def advance(self, now_ns):
        """Move to the newest tick due at ``now_ns``.

        Returns
        -------
        periods : int
            Periods since the previous tick (1 on time; 1 + missed when late).
        lateness_ns : int
            ``now_ns`` minus the scheduled time of the tick moved to.
        """
        due = (now_ns - self.start_ns) // self.period_ns
        periods = max(due - self.index, 1)
        self.index += periods
        return periods, now_ns - (self.start_ns + self.index * self.period_ns)

    def retime(self, period_ns, now_ns):
        """Change the period: the next tick is one new period after the current one.

        The grid of new periods starts at the current tick even when ``now_ns``
        is past its first deadline (late ticks count as missed): the model steps
        whole new periods, as a replay of the log does.
        """
        current = self.start_ns + self.index * self.period_ns
        self.period_ns = int(period_ns)
        self.start_ns = current - self.index * self.period_ns


@dataclass(frozen=True)
class ClockJump:
    """A clock step the tick source does not catch up period by period.

    Forward (a stall or a /clock jump longer than ``max_catch_up``): the grid goes
    on from the newest due tick and the ``skipped`` instants between are not
    stepped; backward (/clock set back): the grid restarts at the new time.
    """

    from_ns: int        # the last tick before the jump [ns]
    to_ns: int          # the first tick after it [ns]
    skipped: int        # instants of the grid not stepped (0 backwards)

    @property
    def seconds(self):
        """Size of the jump [s] (negative backwards)."""
        return (self.to_ns - self.from_ns) * 1e-9

    def text(self):
        """e.g. ``clock jumped +3600 s: 3 600 000 instants skipped``."""
        if self.to_ns < self.from_ns:
            return (f'clock jumped {self.seconds:+.6g} s (back): the tick grid restarts '
                    f'at {self.to_ns * 1e-9:.6f} s')
        return (f'clock jumped {self.seconds:+.6g} s: '
                f'{self.skipped:,} instants skipped'.replace(',', ' '))


def bound_catch_up(periods, period_ns, tick_ns, max_catch_up_ns):
    """Bound a late tick's catch-up: beyond ``max_catch_up_ns`` it steps one period.

    Returns (periods, jump): the periods the tick steps and the ``ClockJump``
    (None when the ``periods - 1`` missed ones are within the bound).
    """
    if (periods - 1) * period_ns <= max_catch_up_ns:
        return periods, None
    return 1, ClockJump(tick_ns - periods * period_ns, tick_ns, periods - 1)


class ClockGrid:
    """Ticks on a clock that a timer samples (ROS time, which follows /clock in sim time).

    The tick index comes from the clock reading, so a clock jump of several
    periods is one multi-period tick. ``restart(origin_ns)`` keeps the grid
    across a rate change: the next tick is one new period after ``origin_ns``;
    without an origin the first reading is tick 1. A reading before the last
    tick (the clock went back) restarts the grid there.
    """

    def __init__(self):
        self.origin_ns, self.index = None, 0

    def restart(self, origin_ns=None):
        """Start a new grid at ``origin_ns`` [ns] (None: at the next reading)."""
        self.origin_ns, self.index = origin_ns, 0

    def due(self, now_ns, period_ns):
        """Return (periods, tick_ns, jump) of the newest tick due at ``now_ns``, or None.

        ``jump`` is the backward ``ClockJump`` when the clock went back (the tick
        is then at ``now_ns``, one period), else None.
        """
        jump = None
        if self.origin_ns is not None and now_ns < self.origin_ns + self.index * period_ns:
            last = self.origin_ns + self.index * period_ns
            jump = ClockJump(last, now_ns, 0)
            self.origin_ns = None
        if self.origin_ns is None:
            self.origin_ns, self.index = now_ns - period_ns, 0
        due = (now_ns - self.origin_ns) // period_ns
        if due <= self.index:
            return None
        periods, self.index = due - self.index, due
        return periods, self.origin_ns + due * period_ns, jump


def run_schedule(period_ns, stop, wake_early_ns, tick, tick_time_ns, max_catch_up_ns=None,
                 on_jump=None):
    """Run ``tick`` on an absolute ``TickSchedule`` until ``stop`` is set.

    ``tick(periods, lateness_ns, tick_ns)`` returns a new period [ns] or None;
    ``tick_time_ns(monotonic_ns)`` maps a scheduled tick to the caller's clock;
    ``wake_early_ns()`` is read before each sleep (it may change at run time), so
    is ``max_catch_up_ns()`` (None: no bound): a wake-up later than that steps
    one period and ``on_jump(ClockJump)`` is called first.
    """
    schedule = TickSchedule(period_ns, time.monotonic_ns())
    while not stop.is_set():
        schedule.wait(wake_early_ns())
        periods, lateness = schedule.advance(time.monotonic_ns())
        tick_ns = tick_time_ns(schedule.start_ns + schedule.index * schedule.period_ns)
        if max_catch_up_ns is not None:
            periods, jump = bound_catch_up(periods, schedule.period_ns, tick_ns,
                                           max_catch_up_ns())
            if jump is not None and on_jump is not None:
                on_jump(jump)
        new_period = tick(periods, lateness, tick_ns)
        if new_period:
            schedule.retime(new_period, time.monotonic_ns())


def set_timer_slack(slack_ns=1):
    """Set this thread's timer slack (Linux prctl); return an error text or None."""
    libc_name = ctypes.util.find_library('c')
    if libc_name is None:
        return 'no C library found'
    libc = ctypes.CDLL(libc_name, use_errno=True)
    if libc.prctl(_PR_SET_TIMERSLACK, ctypes.c_ulong(slack_ns), 0, 0, 0) != 0:
        return os.strerror(ctypes.get_errno())
    return None


def set_fifo_priority(priority):
    """Put this thread under SCHED_FIFO at ``priority``; return an error text or None."""
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
    except (AttributeError, OSError) as error:
        return str(error)
    return None
