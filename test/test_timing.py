# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Tick schedule and histograms (pure Python, no ROS)."""

import time

from airfoil_ros.timing import bound_catch_up, ClockGrid, ClockJump, Histogram, TickSchedule
from airfoil_ros.tools.bench.machine import bare_loop_figures
import numpy as np
import pytest

MS = 1_000_000


def test_on_time_ticks_advance_one_period():
    schedule = TickSchedule(MS, 0)
    assert schedule.deadline_ns == MS
    assert schedule.advance(MS + 30_000) == (1, 30_000)
    assert schedule.advance(2 * MS) == (1, 0)
    assert schedule.index == 2


def test_late_wake_skips_to_the_newest_due_tick_and_counts_the_missed():
    schedule = TickSchedule(MS, 0)
    periods, lateness = schedule.advance(4 * MS + 500_000)     # 3.5 periods late
    assert (periods, lateness) == (4, 500_000)
    assert schedule.deadline_ns == 5 * MS


def test_retime_keeps_the_current_tick_and_uses_the_new_period():
    schedule = TickSchedule(MS, 0)
    schedule.advance(3 * MS)
    schedule.retime(MS // 2, 3 * MS + 10)
    assert schedule.deadline_ns == 3 * MS + MS // 2
    assert schedule.advance(3 * MS + MS // 2) == (1, 0)


def test_wait_reaches_the_deadline():
    schedule = TickSchedule(2 * MS, time.monotonic_ns())
    schedule.wait(100_000)
    assert time.monotonic_ns() >= schedule.deadline_ns


def test_histogram_percentiles_match_numpy_to_the_bin():
    rng = np.random.default_rng(3)
    samples = rng.gamma(2.0, 40_000.0, 20_000).astype(np.int64)   # ns
    histogram = Histogram()
    for value in samples.tolist():
        histogram.add(value)
    for percent in (50, 99):
        expected = np.percentile(samples // 1000, percent, method='inverted_cdf')
        assert histogram.percentile_us(percent) == pytest.approx(expected, abs=1)
    assert histogram.max_ns == samples.max() and histogram.count == samples.size
    histogram.clear()
    assert histogram.count == 0 and np.isnan(histogram.percentile_us(50))


def test_bare_loop_reports_every_tick():
    figures = bare_loop_figures(1000.0, 0.2)
    # Every period is either a tick or counted missed, up to the last wake-up: a stall
    # between it and the end of the 200 ms (or past the end) moves the count by its
    # length; stalls of up to 50 ms happen on this shared 2-core VM.
    assert 150 <= figures['ticks'] + figures['missed'] <= 250
    assert figures['p50'] <= figures['p99'] <= figures['max']


def test_clock_grid_counts_periods_from_the_clock_and_keeps_the_grid_on_restart():
    grid = ClockGrid()
    assert grid.due(5_000, 1_000) == (1, 5_000, None)  # the first reading is tick 1
    assert grid.due(5_999, 1_000) is None               # not yet due
    assert grid.due(9_500, 1_000) == (4, 9_000, None)   # a clock jump: one 4-period tick
    grid.restart(9_000)                                 # new period from the last tick
    assert grid.due(9_400, 500) is None
    assert grid.due(10_000, 500) == (2, 10_000, None)


def test_defect17_03_clock_grid_restarts_where_the_clock_went_back():
    grid = ClockGrid()
    grid.due(1000 * MS, MS)
    grid.due(1003 * MS, MS)
    periods, tick_ns, jump = grid.due(400 * MS, MS)     # back 603 ms
    assert (periods, tick_ns) == (1, 400 * MS)
    assert jump == ClockJump(1003 * MS, 400 * MS, 0) and jump.seconds == pytest.approx(-0.603)
    assert 'clock jumped -0.603 s (back): the tick grid restarts at 0.400000 s' == jump.text()
    assert grid.due(401 * MS, MS) == (1, 401 * MS, None)   # the grid goes on from there


@pytest.mark.parametrize('periods, expected', (
    (1, (1, None)), (1001, (1001, None)),
    (1002, (1, ClockJump(0, 1002 * MS, 1001))),
    (3_600_000, (1, ClockJump(0, 3_600_000 * MS, 3_599_999))),
), ids=('on-time', 'at-the-bound', 'past-the-bound', 'an-hour'))
def test_defect17_02_catch_up_is_bounded_by_max_catch_up(periods, expected):
    # max_catch_up 1 s at 1 kHz: 1000 missed periods are caught up, 1001 are a jump.
    assert bound_catch_up(periods, MS, periods * MS, 1000 * MS) == expected


def test_defect17_02_a_jump_says_how_far_and_how_many_instants():
    assert ClockJump(0, 3600 * 10**9, 3_600_000).text() == (
        'clock jumped +3600 s: 3 600 000 instants skipped')
