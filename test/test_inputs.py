# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Stamped samples aligned in time: interpolation, underruns, receive rule, bad samples."""

import math

from airfoil_ros.inputs import (
    AlignedInputs, CLOCK_STEP_SAMPLES, ClockError, HeldValue, InputConfig, InputConfigError,
    InputError, joint_sample, SampleBuffer, stamped_sample, WAIT_CAPACITY,
)
from airfoil_ros.model import AirfoilParams, joint_inputs
import numpy as np
import pytest

MS = 1_000_000
PARAMS = AirfoilParams(chord=0.3, speed_of_sound=340.3)
MACH = 0.4
TOLERANCE = 50 * MS
HORIZON = 2_000 * MS


def config(mode='stamped', delay_ms=2.0, **overrides):
    """Build an InputConfig with every value given (the node's come from its parameters)."""
    values = {'mode': mode, 'delay_ns': int(delay_ms * MS), 'clock_tolerance_ns': TOLERANCE,
              'underrun_policy': 'hold', 'wait_limit_ns': 500 * MS, 'interpolation': 'linear',
              'extrapolation_limit_ns': 10 * MS, 'derivative_q': False, 'pitch_joint': 'pitch',
              'plunge_joint': '', 'pitch_axis': 0.25, 'alpha_offset': 0.0, 'fixed_mach': 0.0,
              'alpha_limit': math.pi, 'q_limit': 1.0}
    values.update(overrides)
    return InputConfig(**values)


def aligned_inputs(mode='stamped', delay_ms=2.0, **overrides):
    return AlignedInputs(config(mode, delay_ms, **overrides), PARAMS)


def evaluate(aligned, tick_ns):
    """Return the inputs a tick at ``tick_ns`` steps on (alpha, q, mach), counting its underrun."""
    instants = aligned.due(tick_ns)
    return aligned.inputs_at(instants[-1], tick_ns)[:3] if instants else None


def alpha_of(t_ns):
    return 0.05 * math.sin(60.0 * t_ns * 1e-9) + 0.01


def filled(mode='stamped', delay_ms=2.0, period_ms=1.0, count=50, lag_ms=0.3, **kwargs):
    """Build AlignedInputs with ``count`` samples of alpha_of, each received ``lag_ms`` late."""
    aligned = aligned_inputs(mode, delay_ms, **kwargs)
    for i in range(count):
        stamp = int(i * period_ms * MS)
        alpha = alpha_of(stamp)
        values = (alpha, MACH, 0.01 * alpha) if mode == 'stamped' else (
            alpha, 2.0 * alpha, 0.0, 0.0)
        aligned.samples.push(stamp, stamp + int(lag_ms * MS), values, TOLERANCE)
    return aligned


@pytest.mark.parametrize('tick_ms', (10.0, 10.5, 10.25, 12.0), ids=str)
def test_interpolates_linearly_between_the_samples_around_t_minus_delay(tick_ms):
    aligned = filled()
    t = int((tick_ms - 2.0) * MS)
    alpha, q, mach = evaluate(aligned, int(tick_ms * MS))
    lower = int(math.floor(t / MS)) * MS
    weight = (t - lower) / MS
    expected = alpha_of(lower) + weight * (alpha_of(lower + MS) - alpha_of(lower))
    assert alpha == pytest.approx(expected, abs=1e-15)
    assert q == pytest.approx(0.01 * expected, abs=1e-15)
    assert mach == MACH
    assert aligned.underruns == 0


def test_holds_the_newest_and_counts_an_underrun_when_nothing_is_new_enough():
    aligned = filled(count=10)                     # samples up to 9 ms
    alpha, _, _ = evaluate(aligned, 13 * MS)        # wants 11 ms
    assert alpha == alpha_of(9 * MS)
    evaluate(aligned, 14 * MS)
    assert aligned.underruns == 2
    assert aligned.underrun_max_ns == 3 * MS


def test_a_tick_uses_only_the_samples_received_by_its_time():
    # Sample 9 ms arrives 0.3 ms late: ticks at 9.2 and 9.3 ms (delay 0) do not see it.
    aligned = filled(delay_ms=0.0, count=10)
    alpha, _, _ = evaluate(aligned, int(9.2 * MS))
    assert alpha == alpha_of(8 * MS)
    assert aligned.underruns == 1
    assert evaluate(aligned, int(9.3 * MS))[0] == alpha_of(8 * MS)
    alpha, _, _ = evaluate(aligned, int(9.3 * MS) + 1)
    assert alpha == alpha_of(9 * MS)


def test_waits_until_t_minus_delay_reaches_the_first_sample():
    aligned = filled(count=3)
    assert evaluate(aligned, int(1.9 * MS)) is None
    assert evaluate(aligned, 2 * MS) == pytest.approx((alpha_of(0), 0.01 * alpha_of(0), MACH))


def test_derivative_q_is_the_slope_of_the_stamped_alpha():
    aligned = filled(derivative_q=True)
    _, q, _ = evaluate(aligned, int(10.4 * MS))
    slope = (alpha_of(9 * MS) - alpha_of(8 * MS)) / 1e-3
    assert q == pytest.approx(slope * PARAMS.chord / (MACH * PARAMS.speed_of_sound),
                              rel=1e-12)


def test_joint_velocity_from_the_message_or_from_the_stamped_positions():
    given = filled('joint_states', fixed_mach=MACH, pitch_axis=0.5, q_limit=10.0)
    alpha, q, _ = evaluate(given, 10 * MS)
    theta = alpha_of(8 * MS)
    assert (alpha, q) == pytest.approx(joint_inputs(
        theta, 2.0 * theta, 0.0, MACH, PARAMS.chord, PARAMS.speed_of_sound, 0.5), abs=1e-15)
    derived = aligned_inputs('joint_states', fixed_mach=MACH, plunge_joint='plunge')
    for i in range(20):
        derived.samples.push(i * MS, i * MS, joint_sample(
            ['plunge', 'pitch'], [0.001 * i, alpha_of(i * MS)], [], 'pitch', 'plunge'),
            TOLERANCE)
    alpha, q = evaluate(derived, int(10.5 * MS))[:2]
    theta_dot = (alpha_of(9 * MS) - alpha_of(8 * MS)) / 1e-3
    theta = 0.5 * (alpha_of(9 * MS) + alpha_of(8 * MS))
    assert (alpha, q) == pytest.approx(joint_inputs(
        theta, theta_dot, 1.0, MACH, PARAMS.chord, PARAMS.speed_of_sound), rel=1e-9)


def test_joint_states_mach_topic_is_taken_by_receive_time():
    aligned = filled('joint_states')
    assert evaluate(aligned, 10 * MS) is None               # no Mach yet
    aligned.mach.push(5 * MS, 0.4)
    aligned.mach.push(11 * MS, 0.5)
    assert evaluate(aligned, 10 * MS)[2] == 0.4
    assert evaluate(aligned, 11 * MS)[2] == 0.4
    assert evaluate(aligned, 11 * MS + 1)[2] == 0.5


@pytest.mark.parametrize('stamp_ms, receive_ms, error, pattern', (
    (9.0, 10.0, InputError, 'not later than the previous sample'),
    (8.0, 10.0, InputError, 'duplicate or out of order'),
    (70.0, 10.0, ClockError, 'beyond clock_tolerance'),
), ids=('duplicate', 'reordered', 'future'))
def test_bad_stamps_are_refused_and_leave_the_ring_unchanged(stamp_ms, receive_ms, error,
                                                             pattern):
    buffer = SampleBuffer(HORIZON)
    buffer.push(9 * MS, 9 * MS, (1.0,), TOLERANCE)
    with pytest.raises(error, match=pattern):
        buffer.push(int(stamp_ms * MS), int(receive_ms * MS), (2.0,), TOLERANCE)
    assert list(buffer.values) == [(1.0,)]


@pytest.mark.parametrize('names, positions, derivative, pattern', (
    (['alpha', 'mach'], [0.1, 0.4], False, r"lack \['q'\]"),
    (['alpha', 'mach', 'q'], [0.1, 0.4], False, '3 names but 2 positions'),
    (['alpha', 'mach'], [math.nan, 0.4], True, 'alpha = nan: not finite'),
), ids=('no-q', 'lengths', 'nan'))
def test_bad_stamped_messages_name_the_problem(names, positions, derivative, pattern):
    with pytest.raises(InputError, match=pattern):
        stamped_sample(names, positions, [], derivative)


@pytest.mark.parametrize('names, velocities, pattern', (
    (['alpha', 'mach', 'q'], [0.0], '3 names but 1 velocities'),
    (['alpha', 'mach', 'alpha'], [], r"repeat \['alpha'\]"),
), ids=('velocities', 'duplicate'))
def test_defect17_15_stamped_arrays_of_the_wrong_length_and_repeated_names(
        names, velocities, pattern):
    with pytest.raises(InputError, match=pattern):
        stamped_sample(names, [0.1, 0.4, 0.2], velocities, False)


def test_defect17_15_repeated_joint_names_are_refused():
    with pytest.raises(InputError, match=r"repeat \['pitch'\]"):
        joint_sample(['pitch', 'pitch'], [0.1, 0.2], [], 'pitch', '')


def test_stamped_names_in_any_order():
    assert stamped_sample(['q', 'mach', 'alpha'], [0.3, 0.4, 0.1], [], False) == (0.1, 0.4, 0.3)
    assert stamped_sample(['mach', 'alpha'], [0.4, 0.1], [0.0, 0.0], True) == (0.1, 0.4)


@pytest.mark.parametrize('names, positions, velocities, pattern', (
    (['shoulder'], [0.1], [0.0], r"lack \['pitch', 'plunge'\]"),
    (['pitch', 'plunge'], [0.1, 0.0], [0.0], '2 names but 1 velocities'),
    (['pitch', 'plunge'], [0.1], [], '2 names but 1 positions'),
    (['pitch', 'plunge'], [0.1, 0.0], [math.inf, 0.0], 'velocity = inf'),
), ids=('no-joint', 'velocities', 'positions', 'inf'))
def test_bad_joint_states_name_the_problem(names, positions, velocities, pattern):
    with pytest.raises(InputError, match=pattern):
        joint_sample(names, positions, velocities, 'pitch', 'plunge')


def test_other_joints_are_ignored_and_missing_velocities_are_nan():
    sample = joint_sample(['wheel', 'plunge', 'pitch'], [9.0, -0.01, 0.1], [], 'pitch',
                          'plunge')
    assert sample[0::2] == (0.1, -0.01)
    assert all(np.isnan(sample[1::2]))
    assert joint_sample(['pitch'], [0.1], [0.2], 'pitch', '') == (0.1, 0.2, 0.0, 0.0)


@pytest.mark.parametrize('periods', (1, 3), ids=('on-time', 'late-tick'))
def test_due_steps_each_missed_period_at_its_own_instant(periods):
    aligned = filled(count=30)
    due = aligned.due(20 * MS, periods, MS)
    assert due == [(18 - j) * MS for j in range(periods - 1, -1, -1)]
    for instant in due:
        assert aligned.inputs_at(instant, 20 * MS)[0] == pytest.approx(alpha_of(instant),
                                                                       abs=1e-15)
    assert aligned.underruns == 0


def test_wait_steps_pending_instants_when_their_samples_arrive_and_drops_old_ones():
    aligned = filled(count=10, underrun_policy='wait', wait_limit_ns=5 * MS)  # to 9 ms
    for tick_ms in range(12, 21):                  # instants 10 .. 18 ms: not received
        assert aligned.due(tick_ms * MS, 1, MS) == []
    # Pending longer than 5 ms at tick 20 ms: the instants of ticks 12, 13, 14 ms.
    assert aligned.wait_dropped == 3
    assert aligned.underruns == 9
    for i in range(10, 30):
        aligned.samples.push(i * MS, 20 * MS, (alpha_of(i * MS), MACH, 0.0), TOLERANCE)
    due = aligned.due(21 * MS, 1, MS)
    assert due == [i * MS for i in range(13, 20)]
    for instant in due:
        assert aligned.inputs_at(instant, 21 * MS)[0] == alpha_of(instant)
    assert aligned.waited == 6                     # the 21 ms tick's own instant was on time
    assert aligned.wait_max_ns == 6 * MS           # instant 13 ms, due at the 15 ms tick
    assert aligned.underruns == 9


def test_an_unknown_underrun_policy_is_refused_by_name():
    with pytest.raises(InputConfigError, match="underrun_policy = 'skip' is not one of"):
        config(underrun_policy='skip')


def _cubic(t):
    """Return a cubic motion [rad] and its rate [rad/s]: Hermite interpolation is exact for it."""
    return 0.02 + 3.0 * t - 400.0 * t ** 2 + 9000.0 * t ** 3, 3.0 - 800.0 * t + 27000.0 * t ** 2


@pytest.mark.parametrize('mode', ('stamped', 'joint_states'))
def test_hermite_interpolation_is_exact_for_a_cubic_motion(mode):
    aligned = aligned_inputs(mode, interpolation='hermite', fixed_mach=MACH, q_limit=10.0)
    scale = PARAMS.chord / (MACH * PARAMS.speed_of_sound)         # q = alpha_dot c / V
    for i in range(20):
        position, rate = _cubic(i * 2e-3)                          # 500 Hz samples
        values = (position, MACH, rate * scale) if mode == 'stamped' else (
            position, rate, 0.0, 0.0)
        aligned.samples.push(i * 2 * MS, i * 2 * MS, values, TOLERANCE)
    for tick_ms in (12.3, 13.0, 20.9):
        alpha, q, _ = evaluate(aligned, int(tick_ms * MS))
        position, rate = _cubic((tick_ms - 2.0) * 1e-3)
        assert alpha == pytest.approx(position, abs=1e-14)
        assert q == pytest.approx(rate * scale, abs=1e-13)


def test_hermite_error_falls_with_the_fourth_power_of_the_sample_period():
    errors = []
    for period_ms in (2.0, 1.0):
        aligned = filled(period_ms=period_ms, count=int(40 / period_ms),
                         interpolation='hermite')
        # filled() gives q = 0.01 alpha, not alpha_dot c / V: build consistent samples.
        aligned.samples = SampleBuffer(HORIZON)
        scale = PARAMS.chord / (MACH * PARAMS.speed_of_sound)
        for i in range(int(40 / period_ms)):
            stamp = int(i * period_ms * MS)
            rate = 0.05 * 60.0 * math.cos(60.0 * stamp * 1e-9)
            aligned.samples.push(stamp, stamp, (alpha_of(stamp), MACH, rate * scale),
                                 TOLERANCE)
        instants = np.arange(5.1, 30.0, 0.37)
        errors.append(max(abs(evaluate(aligned, int((t + 2.0) * MS))[0] - alpha_of(t * MS))
                          for t in instants))
    assert errors[0] / errors[1] == pytest.approx(16.0, rel=0.15)


def test_an_unknown_interpolation_is_refused_by_name():
    with pytest.raises(InputConfigError, match="interpolation = 'spline' is not one of"):
        config(interpolation='spline')


# --- issue 17: bounded ring and queue, lock-out recovery, limits on every path ---------

def test_defect17_05_ring_shorter_than_delay():
    # A 2 kHz sender with input_delay 1 s: the inputs are those of t - 1 s, not of the
    # oldest sample a 1024-sample ring kept (488 ms newer).
    aligned = aligned_inputs(delay_ms=1000.0)
    period = MS // 2
    for i in range(3000):                                      # 1.5 s of samples
        stamp = i * period
        aligned.samples.push(stamp, stamp + 100_000, (alpha_of(stamp), MACH, 0.0), TOLERANCE)
    tick = 1_499 * MS
    alpha = evaluate(aligned, tick)[0]
    assert alpha == pytest.approx(alpha_of(tick - 1000 * MS), abs=1e-15)
    assert aligned.underruns == 0


def test_ring_drops_samples_past_its_horizon_and_refuses_beyond_its_capacity():
    buffer = SampleBuffer(10 * MS, capacity=200)
    for i in range(400):                                       # 10 kHz, 40 ms
        buffer.push(i * 100_000, i * 100_000, (0.0,), TOLERANCE)
    assert 102 >= len(buffer) >= 100 and buffer.pruned
    crowded = SampleBuffer(HORIZON, capacity=50)
    for i in range(50):
        crowded.push(i * 1000, i * 1000, (0.0,), TOLERANCE)
    with pytest.raises(InputError, match='50 samples within 2000 ms of the newest'):
        crowded.push(50_000, 50_000, (0.0,), TOLERANCE)


@pytest.mark.parametrize('bad_stamp', (30 * 60_000 * MS, -3_600_000 * MS),
                         ids=('one-future-stamp', 'sender-clock-back-1h'))
def test_defect17_07_one_bad_stamp_locks_the_input_out(bad_stamp):
    # clock_tolerance 3600 s: a sample stamped +30 min is accepted; the sender's
    # later (correct) samples are "not later than the previous". After
    # CLOCK_STEP_SAMPLES of them the ring restarts (counted).
    tolerance = 3_600_000 * MS
    buffer = SampleBuffer(HORIZON)
    now = 10_000 * MS
    for i in range(5):
        buffer.push(now + i * MS, now + i * MS, (0.0,), tolerance)
    if bad_stamp > 0:
        buffer.push(now + bad_stamp, now + 5 * MS, (1.0,), tolerance)
        start = now + 6 * MS
    else:                                       # the sender's clock steps back 1 h
        start = now + bad_stamp + 6 * MS
    refused = 0
    for i in range(CLOCK_STEP_SAMPLES + 5):
        stamp = start + i * MS
        try:
            buffer.push(stamp, now + 6 * MS + i * MS, (2.0,), tolerance)
        except InputError:
            refused += 1
    assert refused == CLOCK_STEP_SAMPLES - 1
    assert buffer.clock_steps == 1
    assert buffer.stamps[buffer.start:] == [start + i * MS for i in range(
        CLOCK_STEP_SAMPLES - 1, CLOCK_STEP_SAMPLES + 5)]


def test_defect17_07_a_reset_clears_the_lock_out():
    buffer = SampleBuffer(HORIZON)
    buffer.push(100 * MS, 1 * MS, (0.0,), 3_600_000 * MS)     # stamped 99 ms ahead
    with pytest.raises(InputError, match='not later than the previous'):
        buffer.push(2 * MS, 2 * MS, (0.0,), 3_600_000 * MS)
    buffer.restart_next = True                                 # what a reset sets
    buffer.push(3 * MS, 3 * MS, (0.0,), 3_600_000 * MS)
    assert buffer.stamps[buffer.start:] == [3 * MS]


def test_defect17_08_the_wait_queue_is_bounded_by_count():
    aligned = filled(count=10, underrun_policy='wait', wait_limit_ns=10_000_000 * MS)
    for tick in range(12, 12 + WAIT_CAPACITY + 500):            # the sender stopped
        assert aligned.due(tick * MS, 1, MS) == []
    assert len(aligned.pending) == WAIT_CAPACITY
    assert aligned.wait_dropped == 500


@pytest.mark.parametrize('mode', ('stamped', 'joint_states'))
def test_defect17_04_interpolated_inputs_are_clipped_to_the_limits(mode):
    # 10 Hz samples, each valid, whose rates make the Hermite cubic overshoot.
    aligned = aligned_inputs(mode, interpolation='hermite', fixed_mach=MACH,
                             alpha_limit=0.2, q_limit=1.0)
    scale = PARAMS.chord / (MACH * PARAMS.speed_of_sound)
    for i in range(4):
        sign = 1.0 if i % 2 else -1.0
        position, rate = 0.19 * sign, 40.0 * sign              # rad, rad/s
        values = (position, MACH, rate * scale) if mode == 'stamped' else (
            position, rate, 0.0, 0.0)
        aligned.samples.push(i * 100 * MS, i * 100 * MS, values, TOLERANCE)
    alphas, qs = [], []
    for tick in range(2, 300, 3):
        alpha, q, _, _, _, _ = aligned.inputs_at(tick * MS, 400 * MS)
        alphas.append(alpha)
        qs.append(q)
    assert max(map(abs, alphas)) == pytest.approx(0.2, abs=1e-15)    # the cubic: > 1 rad
    assert max(map(abs, qs)) <= 1.0
    clipped = [aligned.inputs_at(tick * MS, 400 * MS)[4] for tick in range(2, 300, 3)]
    assert 0 < sum(clipped) < len(clipped)


# --- extrapolation (issue 15 item 1) ---------------------------------------------------

def test_extrapolation_continues_the_hermite_cubic_up_to_the_limit_then_holds():
    aligned = aligned_inputs('joint_states', interpolation='hermite', fixed_mach=MACH,
                             underrun_policy='extrapolate', extrapolation_limit_ns=4 * MS,
                             q_limit=10.0)
    for i in range(10):
        position, rate = _cubic(i * 2e-3)
        aligned.samples.push(i * 2 * MS, i * 2 * MS, (position, rate, 0.0, 0.0), TOLERANCE)
    newest = 18 * MS
    for past_ms in (0.5, 1.0, 3.9, 4.0):                    # a cubic: exact extrapolation
        alpha, _, _, beyond, _, _ = aligned.inputs_at(newest + int(past_ms * MS), 30 * MS)
        theta, theta_dot = _cubic((18 + past_ms) * 1e-3)
        assert beyond == int(past_ms * MS)
        assert alpha == pytest.approx(joint_inputs(theta, theta_dot, 0.0, MACH, PARAMS.chord,
                                                   PARAMS.speed_of_sound)[0], abs=1e-13)
    at_limit = aligned.inputs_at(newest + 4 * MS, 30 * MS)[:3]
    for past_ms in (5, 50, 5000):                            # beyond the limit: held
        held = aligned.inputs_at(newest + past_ms * MS, 30 * MS)
        assert held[:3] == at_limit and held[3] == past_ms * MS


def test_extrapolation_with_absurd_rates_is_clipped_not_run_away():
    aligned = aligned_inputs('joint_states', interpolation='hermite', fixed_mach=MACH,
                             underrun_policy='extrapolate', q_limit=1.0, alpha_limit=0.5)
    aligned.samples.push(0, 0, (0.0, 1e6, 0.0, 0.0), TOLERANCE)       # 10^6 rad/s
    aligned.samples.push(MS, MS, (0.01, -1e6, 0.0, 0.0), TOLERANCE)
    for past_ms in (1, 5, 10, 1000):
        alpha, q, _, _, clipped, _ = aligned.inputs_at(MS + past_ms * MS, 2 * MS)
        assert abs(alpha) <= 0.5 and abs(q) <= 1.0 and clipped


OVER_CASES = {      # InputConfig overrides: each path of the alignment
    'joint_states hermite': {'mode': 'joint_states', 'interpolation': 'hermite'},
    'joint_states plunge, pitch axis': {'mode': 'joint_states', 'interpolation': 'hermite',
                                        'plunge_joint': 'plunge', 'pitch_axis': 0.4,
                                        'alpha_offset': 0.01},
    'joint_states linear, mach topic': {'mode': 'joint_states', 'fixed_mach': 0.0},
    'joint_states clipped': {'mode': 'joint_states', 'interpolation': 'hermite',
                             'alpha_limit': 0.05},
    'stamped hermite': {'mode': 'stamped', 'interpolation': 'hermite'},
    'stamped derivative q': {'mode': 'stamped', 'derivative_q': True},
    'stamped hold': {'mode': 'stamped', 'interpolation': 'hermite', 'underrun_policy': 'hold'},
}


@pytest.mark.parametrize('overrides', OVER_CASES.values(), ids=OVER_CASES.keys())
def test_inputs_over_instants_are_inputs_at_each(overrides):
    # Before the first sample, interpolated, extrapolated up to the limit and held
    # past it; samples with and without velocities, stamps off the tick grid.
    values = {'underrun_policy': 'extrapolate', 'fixed_mach': MACH, **overrides}
    aligned = AlignedInputs(config(**values), PARAMS)
    aligned.mach.push(MS, 0.5)
    aligned.mach.push(55 * MS, 0.45)
    plunge = bool(values.get('plunge_joint'))
    for i in range(100):
        t, stamp = i * 1e-3, i * MS + (i % 3) * 100
        alpha, rate = 0.1 * math.sin(68.0 * t), 6.8 * math.cos(68.0 * t)
        sample = (alpha, MACH + 0.01 * t, 0.1 * rate) if values['mode'] == 'stamped' else (
            alpha, rate if i % 17 else math.nan, 0.01 * math.sin(30.0 * t) * plunge,
            0.3 * math.cos(30.0 * t) * plunge)
        aligned.samples.push(stamp, i * MS + 1, sample, TOLERANCE)
    instants = list(range(-5 * MS, 0, 333_333)) + list(range(50 * MS, 120 * MS, 777_777))
    for known_ns in (5 * MS, 60 * MS, 200 * MS):
        each = [aligned.inputs_at(t_ns, known_ns) for t_ns in instants]
        assert aligned.inputs_over(instants, known_ns) == each
        assert each[0] is None and each[-1] is not None
        assert each[-1][3] == instants[-1] - aligned.newest_stamp(known_ns)


@pytest.mark.parametrize('order', (3, 2, 1), ids=('cubic', 'quadratic', 'linear'))
def test_hermite_extrapolated_is_exact_for_a_motion_of_its_order(order):
    from airfoil_ros.inputs import hermite, hermite_extrapolated

    def motion(t):          # a polynomial of degree ``order``: position, rate, acceleration
        c = (0.1, 2.0, -30.0, 400.0)[:order + 1]
        return (sum(k * t ** n for n, k in enumerate(c)),
                sum(n * k * t ** (n - 1) for n, k in enumerate(c) if n),
                sum(n * (n - 1) * k * t ** (n - 2) for n, k in enumerate(c) if n > 1))
    h = 2e-3
    (p0, d0, _), (p1, d1, _) = motion(0.0), motion(h)
    for s in (0.3, 1.0):                        # between the samples: the cubic
        assert hermite_extrapolated(s, h, p0, d0, p1, d1, order) == hermite(
            s, h, p0, d0, p1, d1)
    for s in (1.5, 3.0, 6.0):                   # past the newest: exact to its order
        assert hermite_extrapolated(s, h, p0, d0, p1, d1, order) == pytest.approx(
            motion(s * h), rel=1e-9, abs=1e-12)


# --- latency budget (issue 15 item 2) --------------------------------------------------

def test_latency_budget_reports_percentiles_the_late_share_and_the_delay_that_covers():
    from airfoil_ros.inputs import LatencyBudget
    from airfoil_ros.timing import Histogram
    budget = LatencyBudget(2 * MS, Histogram)
    for i in range(1000):
        budget.add(3_400_000 if i % 100 < 3 else 500_000)     # 3 % later than the delay
    figures = budget.figures()
    assert figures['input_latency_p50_ms'] == pytest.approx(0.5, abs=1e-3)
    assert figures['input_latency_p99_ms'] == pytest.approx(3.4, abs=1e-3)
    assert figures['input_latency_p999_ms_total'] == pytest.approx(3.4, abs=1e-3)
    assert figures['input_later_than_delay_percent'] == pytest.approx(3.0, abs=1e-9)
    assert budget.warning == ('input_delay 2 ms covers 97.0 % of samples; 3.401 ms would '
                              'cover 99.9 %')
    for _ in range(1000):                                       # a window within budget
        budget.add(500_000)
    figures = budget.figures()
    assert budget.warning is None and figures['input_later_than_delay_percent'] == 0.0
    assert figures['input_later_than_delay_percent_total'] == pytest.approx(1.5, abs=1e-9)
    for i in range(1000):                       # 2 % beyond the histogram's 50 ms: not 50
        budget.add(80 * MS if i % 50 == 0 else 500_000)
    figures = budget.figures()
    assert figures['input_latency_p999_ms'] == '>= 50' and figures[
        'input_latency_p50_ms'] == pytest.approx(0.5, abs=1e-3)
    assert budget.warning.endswith('more than 50 ms would be needed for 99.9 %')


@pytest.mark.parametrize('burst', (65, 1000), ids=('65', '1000'))
def test_mach_received_before_a_tick_survives_a_burst_taken_after_it(burst):
    # A tick thread that takes its inputs after a stall of ``burst`` ms gets that many
    # Mach values at once, all received after its tick: the value before stays known.
    held = HeldValue()
    held.push(999, 0.4)
    for k in range(burst):
        held.push(1_000 + k, 0.5)
    assert held.value_at(1_000) == 0.4
    assert held.value_at(1_000 + burst) == 0.5
