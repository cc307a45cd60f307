# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The fidelity comparison: offline solutions of the commanded motion at ROS-time stamps."""

from airfoil_ros.model import AirfoilParams, simulate
from airfoil_ros.motion import build_motion
from airfoil_ros.tools import fidelity
from airfoil_ros.tools.processes import config_file
import numpy as np
import pytest

# A ROS time of late 2026 [ns]: in float64 it is resolved to 256 ns only.
START_NS = 1_797_298_000_123_456_789


def _demo_motion(origin_ns):
    return fidelity.motion_values(config_file('demo_motion.yaml'), time_origin_ns=origin_ns)


def _live(params, values, stamps_ns):
    """Return the node's loads: its model stepping since the first stamp, exact samples."""
    motion = build_motion(values['motion'], values)
    alpha, q, mach = motion((stamps_ns - values['time_origin_ns']) * 1e-9)
    return np.column_stack(simulate(params, (stamps_ns - stamps_ns[0]) * 1e-9, alpha, q, mach,
                                    hold='cubic'))


@pytest.mark.parametrize('period_ns', [1_000_000, 500_000], ids=['1kHz', '2kHz'])
def test_offline_at_ros_stamps_is_the_node_solution(period_ns):
    # Same start, same samples: the offline solution is the node's to rounding,
    # also with stamps of the size of a ROS time (the motion time is taken from
    # the integer stamps, not from their float64 rounding).
    params = AirfoilParams()
    stamps = START_NS + period_ns * np.arange(4000, dtype=np.int64)
    values = _demo_motion(START_NS - 2_000_000_000)
    offline = fidelity.offline_loads(params, values, stamps, warmup_ns=0)
    np.testing.assert_allclose(offline, _live(params, values, stamps), rtol=0, atol=1e-10)


@pytest.mark.parametrize('window_start', [0, 1, 1000], ids=['first', 'second', 'after-1s'])
def test_offline_has_forgotten_its_initial_condition(window_start):
    # The live model has run for seconds before the compared window; the offline
    # solution of the window must not show its own start-up transient (without a
    # warm-up: 11 % of C_N and 32 % of C_M at the first stamp).
    params = AirfoilParams()
    stamps = START_NS + 1_000_000 * np.arange(3000, dtype=np.int64)
    values = _demo_motion(START_NS - 2_000_000_000)
    live = _live(params, values, stamps)[1500 + window_start:]
    window = stamps[1500 + window_start:]
    offline = fidelity.offline_loads(params, values, window)
    np.testing.assert_allclose(offline, live, rtol=0, atol=1e-9)
    # So the live loads' error is the node's discretization alone, as offline's.
    reference = fidelity.reference_loads(params, values, window)
    live_errors = fidelity.errors_percent(live, reference)
    offline_errors = fidelity.errors_percent(offline, reference)
    for name in ('cn', 'cm'):
        assert live_errors[name][1] == pytest.approx(offline_errors[name][1], abs=1e-6)


def test_offline_steps_the_node_grid_across_loads_a_listener_missed():
    # Stamps with holes (messages a listener dropped): the offline solution still
    # steps every period, so it equals the complete run at the stamps it has.
    params = AirfoilParams()
    stamps = START_NS + 1_000_000 * np.arange(3000, dtype=np.int64)
    values = _demo_motion(START_NS - 2_000_000_000)
    complete = fidelity.offline_loads(params, values, stamps)
    kept = np.ones(stamps.size, dtype=bool)
    kept[[1200, 1201, 1202, 2000, 2500]] = False
    np.testing.assert_allclose(fidelity.offline_loads(params, values, stamps[kept]),
                               complete[kept], rtol=0, atol=1e-12)


def test_underruns_outside_stalls_count_late_samples_no_floor_stall_explains():
    from airfoil_ros.tools.bench.fidelity import underruns_outside_stalls
    ms = 1_000_000
    stamps = START_NS + ms * np.arange(100, dtype=np.int64)
    receives = stamps + 300_000
    # Held back and released at once, in order: 20 .. 27 ms at 28 ms (a floor stall
    # from 21 to 28 ms), 60 .. 63 ms at 64.5 ms (no stall there).
    receives[20:28] = stamps[28]
    receives[60:64] = stamps[64] + 500_000
    stalls = np.array([[stamps[21], stamps[28]], [stamps[90], stamps[95]]])
    instants = stamps[10:90] + 400_000             # between samples, delay 2 ms
    # Late: the instants whose next sample came after instant + 2 ms: 19.4 .. 25.4 ms
    # (7, in the stall) and 59.4 .. 62.4 ms (4, outside).
    assert underruns_outside_stalls(instants, stamps, receives, 2 * ms, stalls) == 4
    assert underruns_outside_stalls(instants, stamps, receives, 2 * ms,
                                    np.zeros((0, 2), dtype=np.int64)) == 11


def test_late_instants_tell_waited_from_missed_ticks():
    from airfoil_ros.tools.bench.fidelity import late_instants
    ms = 1_000_000
    delay = 2 * ms
    ticks = START_NS + ms * np.arange(10, 60, dtype=np.int64)
    log_ns, stamp_ns = ticks.copy(), ticks - delay          # on time: each at its own tick
    # The thread missed the ticks at 20 .. 22 ms: the tick at 23 ms steps their instants.
    log_ns[10:13] = ticks[13]
    # Instants 40 .. 41 ms waited for their samples: stepped at 45 ms, after 42 .. 44 ran.
    log_ns[30:32] = ticks[35]
    keep = np.ones(ticks.size, dtype=bool)
    assert late_instants(log_ns, stamp_ns, keep, delay) == '2/3'
    keep[:20] = False
    assert late_instants(log_ns, stamp_ns, keep, delay) == '2/0'
