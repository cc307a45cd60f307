# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The shared tick (stepping.Stepper): extrapolate-and-correct, late steps, bad senders."""

import math

from airfoil_ros.inputs import InputConfig, SAMPLE_CAPACITY
from airfoil_ros.model import AirfoilParams, Model
from airfoil_ros.stepping import CORRECTION_CAPACITY, RUN_STEPS, RunConfig, Stepper
import numpy as np
import pytest

MS = 1_000_000
PARAMS = AirfoilParams(chord=0.3, speed_of_sound=340.3)
MACH = 0.45
OMEGA = 60.0                # rad/s: a 9.5 Hz pitch oscillation


def run_config(policy, interpolation='hermite', delay_ms=2.0, limit_ms=10.0, **overrides):
    values = {'mode': 'joint_states', 'delay_ns': int(delay_ms * MS),
              'clock_tolerance_ns': 50 * MS, 'underrun_policy': policy,
              'wait_limit_ns': 500 * MS, 'interpolation': interpolation,
              'extrapolation_limit_ns': int(limit_ms * MS), 'derivative_q': False,
              'pitch_joint': 'pitch', 'plunge_joint': '', 'pitch_axis': 0.25,
              'alpha_offset': 0.0, 'fixed_mach': MACH, 'alpha_limit': math.pi, 'q_limit': 1.0}
    values.update(overrides)
    return RunConfig(airfoil=PARAMS, rate_hz=1000.0, initial='steady',
                     inputs=InputConfig(**values), stall=None)


def motion(t_ns):
    """Pitch angle [rad] and rate [rad/s] of the sender's motion."""
    t = t_ns * 1e-9
    return 0.05 * math.sin(OMEGA * t) + 0.02, 0.05 * OMEGA * math.cos(OMEGA * t)


def drive(stepper, receives, ticks, stamps=None):
    """Tick ``stepper`` every 1 ms; return {instant: values} of every step and each tick's steps.

    Sample i (stamp i ms) is pushed before the first tick after ``receives[i]``.
    """
    stamps = stamps if stamps is not None else [i * MS for i in range(len(receives))]
    order = np.argsort(receives, kind='stable')
    loads, per_tick, pushed = {}, [], 0
    for k in range(1, ticks + 1):
        tick = k * MS
        while pushed < len(order) and receives[order[pushed]] < tick:
            i = order[pushed]
            if i == 0 or stamps[i] > stepper.aligned.samples.stamps[-1]:
                theta, rate = motion(stamps[i])
                stepper.aligned.samples.push(stamps[i], receives[i], (theta, rate, 0.0, 0.0),
                                             50 * MS)
            pushed += 1
        steps = stepper.tick(tick)
        per_tick.append(steps)
        for step in steps:
            loads[step.instant_ns] = np.array(step.values)
    return loads, per_tick


def late_burst(count=300, first=100, arrival_ms=126.5):
    """Return receive times [ns]: 0.2 ms after the stamps, with a stall.

    From sample ``first`` on nothing arrives before ``arrival_ms`` (a stalled
    sender delivering in order).
    """
    receives = [i * MS + 200_000 for i in range(count)]
    return [max(receive, int(arrival_ms * MS)) if i >= first else receive
            for i, receive in enumerate(receives)]


def test_loads_at_instants_covered_by_samples_equal_waits_loads():
    receives = late_burst()
    extrapolated, ticks = drive(Stepper(run_config('extrapolate')), receives, 280)
    waited, _ = drive(Stepper(run_config('wait')), receives, 280)
    # Every instant is stepped once either way; extrapolate steps each on time.
    assert sorted(extrapolated) == sorted(waited)
    assert all(len(steps) == 1 for steps in ticks[2:])
    covered = [t for t in extrapolated if not 100 * MS <= t <= 125 * MS]
    assert len(covered) > 200
    for instant in covered:
        np.testing.assert_allclose(extrapolated[instant], waited[instant], rtol=0, atol=1e-12)


def test_an_underrun_is_extrapolated_on_time_then_corrected():
    stepper = Stepper(run_config('extrapolate'))
    loads, _ = drive(stepper, late_burst(), 140)
    counts = stepper.counts
    # Instants 100 .. 124 ms (ticks 102 .. 126 ms) were stepped before their samples
    # came; the tick at 127 ms has them all.
    assert counts['extrapolated'] == 25
    assert counts['extrapolated_held'] == 25 - 10             # past the 10 ms limit
    assert stepper.extrapolation_max_ns == 25 * MS
    assert counts['corrections'] == 1 and counts['corrected_instants'] == 25
    assert counts['corrections_abandoned'] == 0
    # Within the limit the extrapolated loads are close to the exact ones.
    on_time = [i * MS + 200_000 for i in range(300)]
    exact, _ = drive(Stepper(run_config('extrapolate')), on_time, 140)
    amplitude = np.ptp([value[3] for value in exact.values()])
    near = [abs(loads[t][3] - exact[t][3]) for t in range(100 * MS, 103 * MS, MS)]
    assert max(near) < 0.02 * amplitude
    # After the correction the state is exact: every later load is the exact one.
    for instant in range(126 * MS, 139 * MS, MS):
        np.testing.assert_allclose(loads[instant], exact[instant], rtol=0, atol=1e-12)


STALLS = {                  # receive time of the late samples [ms] by first sample index
    'short (instant by instant)': {100: 120.5},
    'long (one advance_run)': {100: 160.5},
    'long, covered in two parts': {100: 150.5, 130: 170.5},
}


@pytest.mark.parametrize('arrivals', STALLS.values(), ids=STALLS.keys())
def test_after_each_correction_the_state_is_exact(arrivals):
    receives = [i * MS + 200_000 for i in range(300)]
    for first, arrival_ms in arrivals.items():
        receives[first:] = [max(receive, int(arrival_ms * MS)) for receive in receives[first:]]
    stepper = Stepper(run_config('extrapolate'))
    loads, _ = drive(stepper, receives, 240)
    exact, _ = drive(Stepper(run_config('extrapolate')),
                     [i * MS + 200_000 for i in range(300)], 240)
    last_arrival = max(arrivals.values())
    stalled = int(last_arrival) - 2 - 100                 # instants stepped on extrapolation
    assert stalled <= RUN_STEPS or stalled > RUN_STEPS + 10   # each path as its id says
    assert stepper.counts['corrections'] == len(arrivals)
    assert stepper.counts['corrected_instants'] == stepper.counts['extrapolated']
    # Loads at instants stepped after the last correction are the exact ones, and so
    # are the instants covered by the samples before the stall.
    for instant in (*range(90 * MS, 100 * MS, MS),
                    *range(int(last_arrival) * MS, 238 * MS, MS)):
        np.testing.assert_allclose(loads[instant], exact[instant], rtol=0, atol=1e-12)


@pytest.mark.parametrize('stall', (10, 60), ids=('short', 'long'))
def test_a_correction_the_samples_no_longer_cover_is_abandoned(stall):
    # The ring restarts (as after a sender clock step) with samples newer than the
    # first extrapolated instant: those instants have no inputs any more.
    stepper = Stepper(run_config('extrapolate'))
    samples = stepper.aligned.samples
    for i in range(100):
        theta, rate = motion(i * MS)
        samples.push(i * MS, i * MS + 200_000, (theta, rate, 0.0, 0.0), 50 * MS)
    for k in range(3, 102 + stall):
        stepper.tick(k * MS)
    assert stepper.counts['extrapolated'] == stall
    samples.clear()
    for i in range(100 + stall // 2, 105 + stall):
        theta, rate = motion(i * MS)
        samples.push(i * MS, (102 + stall) * MS, (theta, rate, 0.0, 0.0), 50 * MS)
    steps = stepper.tick((103 + stall) * MS)
    assert stepper.counts['corrections_abandoned'] == 1 and stepper.counts['corrections'] == 0
    assert stepper._provisional == [] and stepper._checkpoint is None
    assert len(steps) == 1 and np.all(np.isfinite(steps[0].values))
    later = [stepper.tick(k * MS) for k in range(104 + stall, 106 + stall)]
    assert all(len(s) == 1 and s[0].beyond_ns == 0 for s in later)


def test_hold_keeps_the_newest_sample_and_never_corrects():
    stepper = Stepper(run_config('hold'))
    drive(stepper, late_burst(), 140)
    assert stepper.counts['corrections'] == 0 and stepper.counts['extrapolated'] == 0
    assert stepper.aligned.underruns == 25


def test_a_sender_that_stops_for_good_holds_at_the_limit_with_bounded_memory():
    stepper = Stepper(run_config('extrapolate'))
    receives = [i * MS + 200_000 for i in range(50)]        # then nothing, for 3 s
    loads, ticks = drive(stepper, receives, 3000)
    assert all(len(steps) == 1 for steps in ticks[2:])      # on time, every tick
    assert stepper.counts['extrapolated'] == 3000 - 51
    assert stepper.counts['corrections_abandoned'] >= 1
    assert len(stepper._provisional) <= CORRECTION_CAPACITY
    held = [loads[t] for t in range(100 * MS, 2998 * MS, MS)]
    assert all(np.array_equal(held[0][:3], value[:3]) for value in held)   # inputs held
    assert len(stepper.aligned.samples) <= 50


def test_stamps_hours_ahead_are_refused_and_the_ticks_go_on():
    stepper = Stepper(run_config('extrapolate'))
    samples = stepper.aligned.samples
    refused = 0
    for i in range(200):
        stamp = i * MS + (7_200_000 * MS if i % 10 == 5 else 0)    # every tenth: +2 h
        theta, rate = motion(i * MS)
        try:
            samples.push(stamp, i * MS + 200_000, (theta, rate, 0.0, 0.0), 50 * MS)
        except ValueError as error:
            assert 'beyond clock_tolerance = 50 ms' in str(error)
            refused += 1
    assert refused == 20 and len(samples) == 180
    steps = [stepper.tick(k * MS) for k in range(3, 200)]
    assert all(len(s) == 1 and np.all(np.isfinite(s[0].values)) for s in steps)


def test_a_late_tick_steps_every_missed_instant_like_single_ticks():
    config = run_config('extrapolate')
    receives = [i * MS + 200_000 for i in range(100)]
    single, _ = drive(Stepper(config), receives, 60)
    stepper = Stepper(config)
    for i in range(100):
        theta, rate = motion(i * MS)
        stepper.aligned.samples.push(i * MS, receives[i], (theta, rate, 0.0, 0.0), 50 * MS)
    late = {}
    for tick, periods in ((10, 10), (11, 1), (30, 19), (60, 30)):
        for step in stepper.tick(tick * MS, periods):
            late[step.instant_ns] = np.array(step.values)
    assert sorted(late) == sorted(t for t in single if t <= 58 * MS)
    for instant, values in late.items():
        np.testing.assert_allclose(values, single[instant], rtol=0, atol=1e-12)


def test_a_rate_change_applies_from_the_next_tick_and_a_reset_restarts():
    config = run_config('hold')
    stepper = Stepper(config)
    faster = RunConfig(**{**config.__dict__, 'rate_hz': 2000.0})
    for i in range(60):
        theta, rate = motion(i * MS)
        stepper.aligned.samples.push(i * MS, i * MS, (theta, rate, 0.0, 0.0), 50 * MS)
    for k in range(3, 10):
        stepper.tick(k * MS)
    assert stepper.model.dt == 1e-3
    steps = stepper.tick(10 * MS, run=faster)
    assert [s.instant_ns for s in steps] == [8 * MS] and stepper.model.dt == 5e-4
    assert [s.instant_ns for s in stepper.tick(10 * MS + 500_000)] == [8 * MS + 500_000]
    first = stepper.tick(11 * MS, reset=True)[0]
    model = Model(PARAMS, 5e-4)
    assert first.values[3:] == model.step(*first.values[:3])       # a fresh start


@pytest.mark.parametrize('limit', (SAMPLE_CAPACITY,), ids=('capacity',))
def test_the_ring_capacity_is_documented_in_the_refusal(limit):
    stepper = Stepper(run_config('extrapolate', delay_ms=1000.0))
    samples = stepper.aligned.samples
    with pytest.raises(ValueError, match=f'{limit} samples within'):
        for i in range(limit + 1):
            samples.push(i * 10_000, i * 10_000, (0.0, 0.0, 0.0, 0.0), 50 * MS)


def test_live_steps_take_the_cubic_hold_with_the_interpolant_rates():
    # The demo's motion: 5 deg +- 5 deg pitch at k = 0.075, M = 0.4, 92 samples a cycle
    # (1 kHz), node at 1 kHz. The reference is the model's cubic hold on the exact
    # alpha, q and their rates at the same instants.
    from airfoil_ros.model import joint_inputs, simulate
    mach = 0.4
    speed = mach * PARAMS.speed_of_sound
    omega = 2 * 0.075 * speed / PARAMS.chord
    amplitude = math.radians(5.0)

    def pitch(t):
        return (amplitude + amplitude * math.sin(omega * t), amplitude * omega
                * math.cos(omega * t), -amplitude * omega ** 2 * math.sin(omega * t))

    errors = {}
    for interpolation in ('hermite', 'linear'):
        stepper = Stepper(run_config('extrapolate', interpolation, fixed_mach=mach))
        loads = {}
        for k in range(1, 1200):
            theta, theta_dot, _ = pitch((k - 1) * 1e-3)
            stepper.aligned.samples.push((k - 1) * MS, (k - 1) * MS + 200_000,
                                         (theta, theta_dot, 0.0, 0.0), 50 * MS)
            for step in stepper.tick(k * MS):
                loads[step.instant_ns] = step.values
        instants = sorted(loads)
        t = np.array(instants) * 1e-9
        motion = np.array([pitch(x) for x in t])
        alpha, q = joint_inputs(motion[:, 0], motion[:, 1], 0.0, mach, PARAMS.chord,
                                PARAMS.speed_of_sound)
        reference = simulate(PARAMS, t - t[0], alpha, q, np.full_like(t, mach), 'steady',
                             hold='cubic', alpha_dot=motion[:, 1],
                             q_dot=motion[:, 2] * PARAMS.chord / speed)
        live = np.array([loads[i][4] for i in instants])[400:]     # C_M, past the start
        errors[interpolation] = (np.sqrt(np.mean((live - reference.cm[400:]) ** 2))
                                 / (0.5 * np.ptp(reference.cm[400:])))
    assert errors['hermite'] < 1e-4                   # < 0.01 % of the amplitude
    assert errors['linear'] > 50 * errors['hermite']  # first-order hold: ~0.5 %


def test_the_prediction_extrapolates_a_periodic_motion_as_its_samples_would():
    # A stall of 9.5 ms after 300 samples (the prediction needs 146): instants
    # 300 .. 307 ms are stepped on extrapolated inputs, within the 10 ms limit.
    receives = late_burst(count=500, first=300, arrival_ms=309.5)
    exact, _ = drive(Stepper(run_config('extrapolate')), [i * MS + 200_000 for i in range(500)],
                     320)
    errors = {}
    for extrapolation in ('prediction', 'hermite'):
        stepper = Stepper(run_config('extrapolate', extrapolation=extrapolation))
        loads, _ = drive(stepper, receives, 320)
        assert stepper.counts['extrapolated'] == 8 and stepper.counts['extrapolated_held'] == 0
        errors[extrapolation] = max(
            np.max(np.abs(loads[t][3:5] - exact[t][3:5]) / np.ptp(
                [value[3:5] for value in exact.values()], axis=0))
            for t in range(300 * MS, 308 * MS, MS))
    assert errors['prediction'] < 1e-9 and errors['hermite'] > 1e-3     # the cubic: 0.7 %
