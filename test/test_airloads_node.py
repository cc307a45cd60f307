# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""airloads_node in process: real rclpy and DDS, ticks driven by /clock (sim time)."""

import math
import re

from airfoil_ros.model import AirfoilParams, simulate
from airfoil_ros.stepping import CORRECTION_CAPACITY
import numpy as np
import pytest
from rclpy.parameter import Parameter
from rig import Rig, stamp_ns, START_NS

MACH = 0.4
CN_ALPHA = 2 * math.pi / math.sqrt(1 - MACH ** 2)


@pytest.fixture
def rig(request):
    overrides = getattr(request, 'param', {})
    made = Rig(**overrides)
    yield made
    made.close()


def test_ticks_follow_clock_and_match_simulate(rig):
    rate = rig.node.config.rate_hz
    t = np.arange(120) / rate
    alpha = math.radians(2.0) + math.radians(4.0) * np.sin(2 * math.pi * 25.0 * t)
    q = 0.01 * np.cos(2 * math.pi * 25.0 * t)
    outputs = []
    for a, b in zip(alpha, q):
        rig.send(alpha=a, q=b, mach=MACH)
        outputs.append(rig.tick())
    stamps = [m.header.stamp.sec * 10**9 + m.header.stamp.nanosec for m in rig.airloads]
    assert np.all(np.diff(stamps) == rig.node.config.period_ns)    # one tick per period
    expected = simulate(AirfoilParams(mach_min=0.05, mach_max=0.95), t, alpha, q, MACH)
    for name, values in zip(('cn', 'cm', 'cc', 'cd'), expected):
        got = np.array([out[name] for out in outputs])
        np.testing.assert_allclose(got, values, rtol=0, atol=1e-9)
    np.testing.assert_allclose([out['alpha'] for out in outputs], alpha, rtol=0, atol=0)


def test_nothing_is_published_until_every_input_arrived(rig):
    rig.send(alpha=0.05, mach=MACH)
    assert rig.tick(expect_output=False) is None
    assert rig.airloads == []
    rig.send(q=0.0)
    out = rig.tick()
    assert out['cn'] == pytest.approx(CN_ALPHA * 0.05, rel=1e-12)     # steady start


def test_clock_jump_is_one_exact_multi_period_step(rig):
    rig.send(alpha=0.0, q=0.0, mach=MACH)
    rig.tick()
    rig.send(alpha=0.05)
    jumped = rig.tick(periods=7)
    t = np.arange(8) / rig.node.config.rate_hz
    alpha = np.linspace(0.0, 0.05, 8)
    expected = simulate(AirfoilParams(mach_min=0.05, mach_max=0.95), t, alpha, 0.0, MACH)
    assert jumped['cn'] == pytest.approx(expected.cn[-1], abs=1e-12)
    _, values = rig.latest_diagnostics()
    assert int(values['missed_ticks_total']) >= 6


@pytest.mark.parametrize('name, value, reason', (
    ('alpha', math.nan, 'not finite'), ('q', math.inf, 'not finite'),
    ('mach', 1.2, 'outside the valid range'), ('mach', 0.01, 'outside the valid range')),
    ids=('alpha-nan', 'q-inf', 'mach-1.2', 'mach-0.01'))
def test_bad_inputs_are_rejected_and_the_last_valid_value_held(rig, name, value, reason):
    rig.send(alpha=0.05, q=0.0, mach=MACH)
    before = rig.tick()
    rig.send(**{name: value})
    after = rig.tick()
    assert after == pytest.approx(before, rel=1e-12, abs=1e-15)   # same inputs, steady
    status, values = rig.latest_diagnostics()
    assert values[f'{name}_rejected'] == '1'
    assert f'1 {name} rejected' in status.message


@pytest.mark.parametrize('rig', [{'initial': 'rest'}], indirect=True)
def test_reset_returns_to_the_initial_condition(rig):
    alpha = 0.05
    rig.send(alpha=alpha, q=0.0, mach=MACH)
    first = rig.tick()
    assert first['cn'] == pytest.approx(4 * alpha / MACH, rel=1e-12)    # piston theory
    for _ in range(50):
        settled = rig.tick()
    assert settled['cn'] == pytest.approx(CN_ALPHA * alpha, rel=5e-3)   # lags settled
    assert rig.reset().success
    again = rig.tick()
    assert again['cn'] == pytest.approx(4 * alpha / MACH, rel=1e-12)
    assert again['cm'] == pytest.approx(-alpha / MACH, rel=1e-12)


@pytest.mark.parametrize('name, value, reason', (
    ('rate_hz', 0.0, 'rate_hz'),
    ('mach_max', 0.01, r'Mach limits \[0.05, 0.01\]'),
    ('cn_alpha_table', [0.3], r'cn_alpha_table = \[0.3\]: expected an empty list or a flat'),
    ('x_ac_table', [0.3, 0.25, 0.2, 0.24], r'strictly increasing: 0.2 follows 0.3'),
    ('initial', 'hot', r"initial = 'hot' is not one of"),
    ('cn_alpha', -1.0, r'cn_alpha out of range Min: 0.0, Max: 100.0, value: -1.0'),
    ('cn_alpha', [0.2, 6.3, 0.8, 10.6], r"Wrong parameter type, expected 'Type.DOUBLE'"),
    ('use_sim_time', False, r'use_sim_time is fixed at start-up'),
), ids=('rate', 'mach-limits', 'short-table', 'unsorted-table', 'initial', 'negative-slope',
        'table-for-number', 'sim-time-at-run-time'))
def test_bad_parameters_are_rejected_with_a_reason(rig, name, value, reason):
    result = rig.node.set_parameters([Parameter(name, value=value)])[0]
    assert not result.successful
    assert re.search(reason, result.reason), result.reason
    assert rig.node.get_parameter(name).value != value


def test_parameter_change_takes_effect_at_the_next_tick(rig):
    alpha = 0.05
    rig.send(alpha=alpha, q=0.0, mach=MACH)
    before = rig.tick()
    assert before['cm'] == pytest.approx(0.0, abs=1e-15)
    table = [0.3, 0.23, 0.5, 0.21]                       # x_ac = 0.22 at M = 0.4
    assert rig.node.set_parameters([Parameter('x_ac_table', value=table)])[0].successful
    after = rig.tick()
    assert after['cm'] == pytest.approx((0.25 - 0.22) * CN_ALPHA * alpha, rel=1e-9)
    assert rig.node.set_parameters([Parameter('cn_alpha', value=6.0)])[0].successful
    slope = rig.tick()
    # The lags carry over; the explicit slope changes at once.
    assert slope['cn'] == pytest.approx(6.0 * alpha, rel=1e-12)


@pytest.mark.parametrize('rig', [{'input_timeout': 0.05, 'stale_policy': 'stop'}],
                         indirect=True)
def test_stale_inputs_stop_publication_until_fresh(rig):
    rig.send(alpha=0.05, q=0.0, mach=MACH)
    assert rig.tick() is not None
    rig.spin_for(0.1)                                   # older than input_timeout
    assert rig.tick(expect_output=False) is None
    status, _ = rig.latest_diagnostics()
    assert status.level == status.WARN and 'stale: alpha, mach, q (stop)' in status.message
    rig.send(alpha=0.05, q=0.0, mach=MACH)
    assert rig.tick() is not None


@pytest.mark.parametrize('rig', [{'input_timeout': 0.05}], indirect=True)
def test_stale_inputs_are_held_by_default(rig):
    rig.send(alpha=0.05, q=0.0, mach=MACH)
    rig.tick()
    rig.spin_for(0.1)
    assert rig.tick()['alpha'] == 0.05
    status, _ = rig.latest_diagnostics()
    assert 'stale' in status.message and status.level == status.WARN


@pytest.mark.parametrize('rig', [{'q_source': 'derivative'}], indirect=True)
def test_pitch_rate_from_alpha_derivative(rig):
    rig.send(alpha=0.0, mach=MACH)
    assert rig.tick()['q'] == 0.0
    rig.send(alpha=0.001)
    q = rig.tick()['q']
    alpha_dot = 0.001 * rig.node.config.rate_hz
    assert q == pytest.approx(alpha_dot * 0.3 / (MACH * 340.3), rel=1e-12)


def test_alpha_beyond_attached_flow_warns_but_computes(rig):
    alpha = math.radians(20.0)
    rig.send(alpha=alpha, q=0.0, mach=MACH)
    out = rig.tick()
    assert out['cn'] == pytest.approx(CN_ALPHA * alpha, rel=1e-12)
    _, values = rig.latest_diagnostics()
    assert int(values['alpha_beyond_attached_ticks']) >= 1


def test_diagnostics_report_rates_and_input_ages(rig):
    rig.send(alpha=0.0, q=0.0, mach=MACH)
    for _ in range(5):
        rig.tick()
    status, values = rig.latest_diagnostics()
    assert status.level == status.OK and status.message == 'ok'
    for key in ('rate_hz_achieved', 'tick_lateness_p99_us', 'missed_ticks_total',
                'alpha_age_s', 'mach_range', 'latency_p99_us_total'):
        assert key in values
    assert values['mach_range'] == '0.05 .. 0.95'
    assert float(values['alpha_age_s']) >= 0.0


@pytest.mark.parametrize('name', ('airloads_node.yaml', 'measured_tables.yaml'))
def test_shipped_parameter_files_load(name):
    import rclpy
    from airfoil_ros.nodes.airloads_node import AirloadsNode
    from airfoil_ros.tools.processes import config_file
    from airfoil_ros.nodes.parameters import defaults, node_config
    context = rclpy.Context()
    rclpy.init(context=context, args=['--ros-args', '--params-file', str(config_file(name))])
    node = AirloadsNode(context=context)
    try:
        if name == 'airloads_node.yaml':     # the default file states every default
            assert node.config == node_config(defaults())
        else:
            assert node.config.airfoil.mach_range == (0.2, 0.8)
            assert node.config.airfoil.lift_slope(0.45) == pytest.approx(7.175, rel=1e-12)
            assert node.config.airfoil.aerodynamic_centre(0.45) == pytest.approx(0.2325)
    finally:
        node.destroy_node()
        context.try_shutdown()


@pytest.mark.parametrize('rig', [{'sim_time': False}], indirect=True)
def test_tick_thread_follows_a_rate_change_at_run_time(rig):
    rig.send(alpha=0.05, q=0.0, mach=MACH)
    rig.spin_until(lambda: len(rig.airloads) > 50)
    assert rig.node.set_parameters([Parameter('rate_hz', value=250.0)])[0].successful
    # The tick after the change takes it; loads stamped 0.1 s later (past a stall of the
    # loaded machine, and past those still in the queue) are on the 4 ms grid.
    after = rig.node.get_clock().now().nanoseconds + 100_000_000

    def later():
        return np.array([stamp_ns(m) for m in rig.airloads if stamp_ns(m) > after])
    rig.spin_until(lambda: len(later()) > 30, timeout=10.0)
    steps = np.diff(later())
    assert np.all(steps % 4_000_000 == 0)            # whole 4 ms periods (missed included)
    assert steps.min() == 4_000_000
    assert rig.airloads[-1].position[3] == pytest.approx(CN_ALPHA * 0.05, rel=1e-12)


# --- stamped and joint_states inputs (sim time) -------------------------------------

DELAY_NS = 3_000_000     # longer than jitter plus the widest gap a refused sample leaves
CHORD, SOUND = AirfoilParams().chord, AirfoilParams().speed_of_sound


def arrivals(stamps, seed):
    """Arrival order of samples: jitter up to 0.5 ms, some swapped pairs and duplicates.

    Returns (arrival time, sample index) pairs in arrival order and the indices
    the node must refuse (any sample arriving after a newer one).
    """
    rng = np.random.default_rng(seed)
    arrival = stamps + rng.uniform(0.0, 5e5, stamps.size).astype(np.int64)
    order = list(np.argsort(arrival, kind='stable'))
    events = []
    i = 0
    while i < len(order):
        if rng.random() < 0.08 and i + 1 < len(order):       # reordered pair
            events += [(arrival[order[i + 1]], order[i + 1]), (arrival[order[i + 1]], order[i])]
            i += 2
            continue
        events.append((arrival[order[i]], order[i]))
        if rng.random() < 0.05:                             # duplicate
            events.append((arrival[order[i]], order[i]))
        i += 1
    refused, newest = set(), -1
    for _, index in events:
        if index < newest:               # older than one accepted (a duplicate is not)
            refused.add(index)
        newest = max(newest, index)
    return events, refused


def run_stamped(rig, stamps, messages, topic, ticks):
    """Send the samples as they arrive between ticks; return (tick stamps, outputs, refused)."""
    events, refused = arrivals(stamps, seed=7)
    period = rig.node.config.period_ns
    rig.set_clock(START_NS)
    outputs, pending = [], list(events)
    for k in range(1, ticks + 1):
        tick_ns = START_NS + k * period
        while pending and pending[0][0] <= tick_ns:
            _, index = pending.pop(0)
            rig.send_sample(topic, int(stamps[index]), *messages(index))
        outputs.append(rig.tick(expect_output=tick_ns - DELAY_NS >= stamps[0]))
    duplicates = len(events) - len(stamps)
    return outputs, refused, duplicates + len(refused)


@pytest.mark.parametrize('rig', [{'input_mode': 'stamped', 'input_delay': 3e-3,
                                  'interpolation': 'linear'}], indirect=True)
def test_stamped_inputs_give_the_offline_solution_of_the_samples(rig):
    stamps = START_NS + 300_000 + np.arange(150) * 1_000_000          # 1 kHz, offset
    t = (stamps - START_NS) * 1e-9
    alpha = 0.03 + 0.05 * np.sin(60.0 * t)
    q = 0.004 * np.cos(60.0 * t)
    mach = MACH + 0.01 * np.sin(20.0 * t)
    outputs, refused, bad = run_stamped(
        rig, stamps, lambda i: (['q', 'alpha', 'mach'], [q[i], alpha[i], mach[i]]),
        'inputs', 140)
    kept = np.array([i not in refused for i in range(stamps.size)])
    got = [(k, out) for k, out in enumerate(outputs, 1) if out is not None]
    evaluate = np.array([START_NS + k * 1_000_000 - DELAY_NS for k, _ in got])
    columns = [np.interp(evaluate, stamps[kept], v[kept]) for v in (alpha, q, mach)]
    expected = simulate(AirfoilParams(), evaluate * 1e-9, *columns)
    for name, values in zip(('alpha', 'q', 'mach'), columns):
        np.testing.assert_allclose([out[name] for _, out in got], values, rtol=0, atol=1e-12)
    for name, values in zip(('cn', 'cm', 'cc', 'cd'), expected):
        np.testing.assert_allclose([out[name] for _, out in got], values, rtol=0, atol=1e-9)
    assert rig.node._inputs.latches['inputs'].rejected == bad > 3
    assert rig.node._inputs.aligned.underruns == 0
    status, values = rig.latest_diagnostics()
    assert values['input_underruns'] == '0'
    # The run's count (a slow run may have had its rejections in an earlier report: the
    # steady clock watch reports when sim time stands still for 1.5 periods of wall time).
    assert values['inputs_rejected'] == str(bad)


@pytest.mark.parametrize('rig', [{'input_mode': 'joint_states', 'input_delay': 3e-3,
                                  'plunge_joint': 'plunge', 'pitch_axis': 0.5,
                                  'interpolation': 'linear'}], indirect=True)
@pytest.mark.parametrize('velocities', (True, False), ids=('velocity', 'no-velocity'))
def test_joint_states_give_the_offline_solution_of_the_kinematics(rig, velocities):
    stamps = START_NS + 600_000 + np.arange(150) * 2_000_000 // 2      # 1 kHz
    t = (stamps - START_NS) * 1e-9
    theta, theta_dot = 0.05 * np.sin(60.0 * t), 3.0 * np.cos(60.0 * t)
    h, h_dot = 0.002 * np.cos(60.0 * t), -0.12 * np.sin(60.0 * t)
    rig.send(mach=MACH)

    def message(i):
        names = ['wheel', 'plunge', 'pitch']
        return names, [1.0, h[i], theta[i]], ([0.0, h_dot[i], theta_dot[i]]
                                              if velocities else [])
    outputs, refused, bad = run_stamped(rig, stamps, message, 'joint_states', 140)
    kept = np.array([i not in refused for i in range(stamps.size)])
    got = [(k, out) for k, out in enumerate(outputs, 1) if out is not None]
    evaluate = np.array([START_NS + k * 1_000_000 - DELAY_NS for k, _ in got])
    s = stamps[kept]
    theta_e = np.interp(evaluate, s, theta[kept])
    if velocities:
        theta_dot_e, h_dot_e = (np.interp(evaluate, s, v[kept]) for v in (theta_dot, h_dot))
    else:                              # slope of the interval holding the instant
        upper = np.searchsorted(s, evaluate, side='left').clip(1, s.size - 1)
        slope = [(v[kept][upper] - v[kept][upper - 1]) / ((s[upper] - s[upper - 1]) * 1e-9)
                 for v in (theta, h)]
        theta_dot_e, h_dot_e = slope
    speed = MACH * SOUND
    alpha = theta_e - (h_dot_e + 0.25 * CHORD * theta_dot_e) / speed
    q = theta_dot_e * CHORD / speed
    expected = simulate(AirfoilParams(), evaluate * 1e-9, alpha, q, MACH)
    np.testing.assert_allclose([out['alpha'] for _, out in got], alpha, rtol=0, atol=1e-12)
    np.testing.assert_allclose([out['q'] for _, out in got], q, rtol=0, atol=1e-12)
    for name, values in zip(('cn', 'cm', 'cc', 'cd'), expected):
        np.testing.assert_allclose([out[name] for _, out in got], values, rtol=0, atol=1e-9)
    assert rig.node._inputs.latches['joint_states'].rejected == bad > 3
    assert rig.node._inputs.aligned.underruns == 0


OUTAGE_NS = (START_NS + 40_000_000, START_NS + 55_000_000)   # samples from, released at


def run_outage(rig):
    """1 kHz samples with a 15 ms transport outage and a tick 3 periods late.

    Samples stamped from ``OUTAGE_NS[0]`` on are held back until the tick at
    ``OUTAGE_NS[1]`` (then arrive at once, in order); the tick at 80 ms comes
    three periods late. Returns the samples and the published (stamp, values) pairs.
    """
    stamps = START_NS + 300_000 + np.arange(120) * 1_000_000
    t = (stamps - START_NS) * 1e-9
    samples = np.column_stack([0.03 + 0.05 * np.sin(60.0 * t), 0.004 * np.cos(60.0 * t),
                               MACH + 0.01 * np.sin(20.0 * t)])
    period = rig.node.config.period_ns
    rig.set_clock(START_NS)
    sent, k = 0, 0
    while k < 100:
        k += 3 if k == 77 else 1
        tick_ns = START_NS + k * period
        while sent < stamps.size and stamps[sent] + 500_000 <= tick_ns and (
                stamps[sent] < OUTAGE_NS[0] or tick_ns >= OUTAGE_NS[1]):
            rig.send_sample('inputs', int(stamps[sent]), ['alpha', 'q', 'mach'], samples[sent])
            sent += 1
        rig.set_clock(tick_ns)
        rig.spin_until(lambda: rig.node._counts['ticks'] == k - (2 if k >= 80 else 0))
    rig.spin_until(lambda: rig.airloads and stamp_ns(rig.airloads[-1]) == tick_ns - DELAY_NS)
    published = [(stamp_ns(m), np.array(m.position)) for m in rig.airloads]
    return stamps, samples, published


@pytest.mark.parametrize('rig', [
    {'input_mode': 'stamped', 'input_delay': 3e-3, 'underrun_policy': policy,
     'interpolation': 'linear'} for policy in ('hold', 'wait', 'extrapolate')
], indirect=True, ids=('hold', 'wait', 'extrapolate'))
def test_every_instant_is_stepped_once_through_outages_and_late_ticks(rig):
    stamps, samples, published = run_outage(rig)
    aligned = rig.node._inputs.aligned
    instants = np.array([stamp for stamp, _ in published])
    values = np.array([v for _, v in published])
    # One step per period of the grid, in order, the late tick's missed periods included.
    assert np.all(np.diff(instants) == 1_000_000)
    assert instants[0] == START_NS + 4 * 1_000_000 - DELAY_NS      # the first sample's tick
    interpolated = np.column_stack([np.interp(instants, stamps, samples[:, i])
                                    for i in range(3)])
    uncovered = instants >= OUTAGE_NS[0] - 1_000_000 + 300_000    # newest sample before them
    assert aligned.underruns == np.count_nonzero(uncovered & (instants < OUTAGE_NS[1]
                                                              - DELAY_NS)) > 10
    expected = simulate(AirfoilParams(), instants * 1e-9, *values[:, :3].T)
    if aligned.underrun_policy == 'wait':      # every instant with its own samples, some late
        np.testing.assert_allclose(values[:, :3], interpolated, rtol=0, atol=1e-12)
        assert aligned.waited == aligned.underruns
        assert aligned.wait_max_ns >= 10_000_000
    elif aligned.underrun_policy == 'extrapolate':   # on time; corrected once samples came
        extrapolated = uncovered & (instants < OUTAGE_NS[1] - DELAY_NS)
        np.testing.assert_allclose(values[~extrapolated, :3], interpolated[~extrapolated],
                                   rtol=0, atol=1e-12)
        counts = rig.node.stepper.counts
        assert counts['extrapolated'] == np.count_nonzero(extrapolated)
        assert counts['corrections'] >= 1 and counts['corrected_instants'] == np.count_nonzero(
            extrapolated)
        # After the correction the state is that of the true inputs at every instant:
        # the loads from then on are the solution of the interpolated samples.
        expected = simulate(AirfoilParams(), instants * 1e-9, *interpolated.T)
        after = instants >= OUTAGE_NS[1] - DELAY_NS
        for column, load in enumerate(expected, 3):
            np.testing.assert_allclose(values[after, column], load[after], rtol=0, atol=1e-9)
        return
    else:                        # held: the newest sample before the outage
        held = uncovered & (instants < OUTAGE_NS[1] - DELAY_NS)
        np.testing.assert_array_equal(values[held, 0], samples[39, 0])
        np.testing.assert_allclose(values[~held, :3], interpolated[~held], rtol=0, atol=1e-12)
    # The loads are the solution of the stepped inputs at the stepped instants.
    for column, load in enumerate(expected, 3):
        np.testing.assert_allclose(values[:, column], load, rtol=0, atol=1e-9)


@pytest.mark.parametrize('rig', [{'input_mode': 'stamped', 'input_delay': 3e-3,
                                  'underrun_policy': 'hold'}], indirect=True)
def test_late_samples_are_underruns_and_future_stamps_are_refused(rig):
    names = ['alpha', 'mach', 'q']
    rig.set_clock(START_NS)
    rig.send_sample('inputs', START_NS - 6_000_000, names, [0.01, MACH, 0.0])
    rig.send_sample('inputs', START_NS, names, [0.02, MACH, 0.0])
    rig.send_sample('inputs', START_NS + 10**9, names, [0.5, MACH, 0.0])    # 1 s ahead
    out = rig.tick(4)                        # wants START + 1 ms: holds the newest
    assert out['alpha'] == 0.02
    assert rig.node._inputs.aligned.underruns == 1
    status, values = rig.latest_diagnostics()
    assert values['input_stamps_in_future'] == '1'
    assert 'clocks out of sync' in status.message
    assert float(values['input_underrun_max_ms']) >= 1.0


def _level(status):
    return status.level[0] if isinstance(status.level, bytes) else status.level


@pytest.mark.parametrize('rig', [{'input_mode': 'stamped', 'diagnostics_period': 0.05}],
                         indirect=True)
def test_defect17_16_stamped_mode_with_the_default_delay_is_ok(rig):
    # Samples received as they are stamped: the default input_delay (2 ms) covers
    # them, so no tick underruns and the diagnostics are OK (with delay 0: WARN forever).
    rig.set_clock(START_NS)
    names = ['alpha', 'mach', 'q']
    for k in range(1, 160):
        tick = START_NS + k * 1_000_000
        rig.send_sample('inputs', tick - 1_000_000, names, [0.02 + 1e-4 * k, MACH, 0.001])
        rig.tick(expect_output=k > 3)
    rig.spin_until(lambda: len(rig.diagnostics) >= 2)
    assert rig.node._inputs.aligned.underruns == 0
    status = rig.diagnostics[-1].status[0]
    values = {kv.key: kv.value for kv in status.values}
    assert _level(status) == 0, status.message
    assert values['input_extrapolated'] == '0'
    assert float(values['input_later_than_delay_percent_total']) == 0.0


@pytest.mark.parametrize('rig', [{'input_mode': 'stamped'}], indirect=True)
def test_a_sender_that_stops_is_extrapolated_then_held_with_a_warning(rig):
    rig.set_clock(START_NS)
    names = ['alpha', 'mach', 'q']
    for k in range(1, 20):
        tick = START_NS + k * 1_000_000
        rig.send_sample('inputs', tick - 1_000_000, names, [0.02 + 1e-3 * k, MACH, 0.001])
        rig.tick(expect_output=k > 3)
    stopped = CORRECTION_CAPACITY + 100
    for _ in range(stopped):                        # the sender stopped: 1.1 s, on time
        assert rig.tick() is not None
    counts = rig.node.stepper.counts
    assert counts['extrapolated'] == stopped - 1             # 18 ms is the newest sample
    assert counts['extrapolated_held'] == stopped - 1 - 10  # past the 10 ms limit
    assert len(rig.node.stepper._provisional) <= CORRECTION_CAPACITY
    assert counts['corrections_abandoned'] >= 1
    status, values = rig.latest_diagnostics()
    assert _level(status) >= 1 and re.search(
        r'\d+ instants further than extrapolation_limit past the newest sample, inputs held '
        r'\(up to \d+ ms past it since start\)',
        status.message), status.message
    assert float(values['extrapolation_max_ms']) >= stopped - 1.0


@pytest.mark.parametrize('rig', [{'input_mode': 'joint_states', 'mach': MACH}], indirect=True)
def test_defect17_04_a_joint_angle_beyond_alpha_limit_is_rejected(rig):
    # theta = 100 rad gives alpha = 100 rad: refused at receive like NaN (today: published,
    # C_N 684); the valid samples around it are stepped with alpha within the limit.
    rig.set_clock(START_NS)
    for k in range(1, 30):
        tick = START_NS + k * 1_000_000
        theta = 100.0 if k == 12 else 0.02 + 1e-4 * k
        rig.send_sample('joint_states', tick - 1_000_000, ['pitch'], [theta], [0.1])
        out = rig.tick(expect_output=k > 3)
        if out is not None:
            assert abs(out['alpha']) <= math.pi and abs(out['cn']) < 1.0
    latch = rig.node._inputs.latches['joint_states']
    assert latch.rejected == 1 and latch.received == 28


@pytest.mark.parametrize('rig', [{'input_mode': 'stamped'}], indirect=True)
def test_after_the_clock_goes_back_the_sender_s_new_samples_are_taken_at_once(rig):
    # /clock from 1000 s back to 400 s: the samples in the ring are from the future
    # now; the first sample on the new clock restarts the ring (no lock-out).
    names = ['alpha', 'mach', 'q']
    for base, alpha in ((1000 * 10**9, 0.02), (400 * 10**9, 0.05)):
        rig.set_clock(base)
        rig.spin_for(0.05)
        outputs = []
        for k in range(1, 30):
            tick = base + k * 1_000_000
            rig.send_sample('inputs', tick - 1_000_000, names, [alpha, MACH, 0.0])
            outputs.append(rig.tick(expect_output=k > 3))
        assert all(out['alpha'] == pytest.approx(alpha, abs=1e-12) for out in outputs[4:])
    # At most the first sample on the new clock, if it came before the jump was seen.
    assert rig.node._inputs.latches['inputs'].rejected <= 1
