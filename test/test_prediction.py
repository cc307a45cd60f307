# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Linear prediction past the newest sample: exact for its signals, tested out of sample."""

import math

from airfoil_ros.inputs import AlignedInputs, InputConfig, SampleBuffer
from airfoil_ros.model import AirfoilParams, joint_inputs
from airfoil_ros.prediction import (
    LinearPrediction, MAX_STEPS, ORDER, Predictor, REFIT, WINDOW,
)
import numpy as np
import pytest

MS = 1_000_000
JOINTS = ((0, 1, None, 1.0), (2, 3, None, 1.0))     # theta, theta_dot, h, h_dot
PARAMS = AirfoilParams(chord=0.3, speed_of_sound=340.3)
MACH = 0.4
OMEGA = 68.06       # rad/s: the demo's k = 0.075 at M 0.4, chord 0.3 m (92 samples a cycle)


def demo_pitch(t):
    """Return the demo's pitch (a harmonic and its third), its rate, and a plunge."""
    return np.stack((0.0873 + 0.0873 * np.sin(OMEGA * t) + 0.0087 * np.sin(3 * OMEGA * t),
                     0.0873 * OMEGA * np.cos(OMEGA * t) + 0.0261 * OMEGA * np.cos(3 * OMEGA * t),
                     0.01 * np.sin(30.0 * t), 0.3 * np.cos(30.0 * t)), axis=-1)


def ramp(t):
    """Return a polynomial of degree 3 (< ORDER) and its rate; no plunge."""
    return np.stack((0.1 + 2.0 * t - 3.0 * t ** 2 + 4.0 * t ** 3, 2.0 - 6.0 * t + 12.0 * t ** 2,
                     0.0 * t, 0.0 * t), axis=-1)


def filled(signal, count, period_ns=MS, jitter_ns=0, noise=0.0, seed=0):
    """Return a SampleBuffer of ``count`` samples of ``signal`` (plus noise) on a grid."""
    samples = SampleBuffer(10_000 * MS)
    rng = np.random.default_rng(seed)
    for i in range(count):
        stamp = i * period_ns + (jitter_ns if i % 2 else 0)
        value = signal(np.array(stamp * 1e-9)) + noise * rng.standard_normal(4) * (1, 68, 1, 30)
        samples.push(stamp, stamp, tuple(float(v) for v in value), 50 * MS)
    return samples


@pytest.mark.parametrize('signal, period_ms', ((demo_pitch, 1.0), (demo_pitch, 2.0), (ramp, 1.0)),
                         ids=('two harmonics 1 kHz', 'two harmonics 500 Hz', 'cubic'))
def test_predicts_sinusoids_and_polynomials_exactly(signal, period_ms):
    # (P1) with p = 8 annihilates a constant plus 3 sinusoids, and polynomials of degree < 8.
    period = int(period_ms * MS)
    samples = filled(signal, 400, period)
    predictor = Predictor(JOINTS)
    for newest in (300, 333, 399):
        interval, rows = predictor.samples_past(samples, newest, 10 * MS)
        steps = math.ceil(10 * MS / period)
        assert interval == pytest.approx(period, rel=1e-12)
        rows = np.array(rows)
        assert rows.shape == (steps + 1, 4)
        truth = signal((newest + np.arange(steps + 1)) * period * 1e-9)
        scale = np.ptp(signal(np.arange(400) * period * 1e-9), axis=0) + 1.0
        assert np.max(np.abs(rows - truth) / scale) < 1e-8


def test_a_window_of_constant_channels_is_held():
    samples = filled(lambda t: np.stack((0.2 + 0 * t, 0 * t, 0 * t, 0 * t), axis=-1), 300)
    _, rows = Predictor(JOINTS).samples_past(samples, 299, 10 * MS)
    assert np.array_equal(np.array(rows), np.tile([0.2, 0.0, 0.0, 0.0], (11, 1)))


def test_is_refused_where_the_cubic_predicted_the_latest_samples_better():
    # The fit's window a sinusoid, the test's samples the cubic Hermite of the window's
    # last interval continued: the cubic's error there is 0, the prediction's is not.
    steps, h = 10, 1e-3
    t = np.arange(WINDOW) * h
    fit = np.stack((np.sin(60 * t), 60 * np.cos(60 * t), 0 * t, 0 * t), axis=-1)
    s = np.arange(2.0, steps + 2.0)
    p0, p1, d0, d1 = fit[-2, 0], fit[-1, 0], fit[-2, 1] * h, fit[-1, 1] * h
    cubic = ((2 * s ** 3 - 3 * s ** 2 + 1) * p0 + (s ** 3 - 2 * s ** 2 + s) * d0
             + (3 * s ** 2 - 2 * s ** 3) * p1 + (s ** 3 - s ** 2) * d1)
    test = np.zeros((steps, 4))
    test[:, 0] = cubic
    assert not LinearPrediction(np.concatenate((fit, test)), steps, JOINTS, h).better
    truth = np.stack((np.sin(60 * (WINDOW + np.arange(steps)) * h),
                      60 * np.cos(60 * (WINDOW + np.arange(steps)) * h),
                      np.zeros(steps), np.zeros(steps)), axis=-1)
    assert LinearPrediction(np.concatenate((fit, truth)), steps, JOINTS, h).better


CASES = {       # samples, newest, limit: where the caller's cubic continues instead
    'too few samples': (lambda: filled(demo_pitch, WINDOW + 10 + ORDER - 1), None, 10 * MS),
    'stamps off the grid': (lambda: filled(demo_pitch, 300, jitter_ns=MS // 20), 299, 10 * MS),
    'no rates (NaN)': (lambda: filled(lambda t: demo_pitch(t) * (1, math.nan, 1, 1), 300),
                       299, 10 * MS),
    'past MAX_STEPS': (lambda: filled(demo_pitch, 300), 299, (MAX_STEPS + 1) * MS),
}


@pytest.mark.parametrize('make, newest, limit_ns', CASES.values(), ids=CASES.keys())
def test_no_prediction_where_it_does_not_apply(make, newest, limit_ns):
    samples = make()
    newest = len(samples) - 1 if newest is None else newest
    assert Predictor(JOINTS).samples_past(samples, newest, limit_ns) is None


def test_the_same_samples_give_the_same_prediction_whenever_it_is_asked():
    # A replay asks at other newest samples than the node did: the coefficients used
    # from a sample depend on its anchor (every REFIT samples) only.
    samples = filled(demo_pitch, 600, noise=1e-5)
    every, once = Predictor(JOINTS), Predictor(JOINTS)
    asked = {newest: every.samples_past(samples, newest, 10 * MS)
             for newest in range(2 * WINDOW, 600)}
    for newest in (2 * WINDOW + 3, 5 * REFIT + 400, 599):
        assert asked[newest] is not None
        assert np.array_equal(once.samples_past(samples, newest, 10 * MS)[1], asked[newest][1])
    assert every.fits == len(range(2 * WINDOW, 600, REFIT)) and once.fits == 3


def _joint_states(extrapolation, noise, seed=1):
    config = InputConfig(
        mode='joint_states', delay_ns=2 * MS, clock_tolerance_ns=50 * MS,
        underrun_policy='extrapolate', wait_limit_ns=500 * MS, interpolation='hermite',
        extrapolation_limit_ns=10 * MS, derivative_q=False, pitch_joint='pitch',
        plunge_joint='', pitch_axis=0.25, alpha_offset=0.0, fixed_mach=MACH,
        alpha_limit=math.pi, q_limit=10.0, extrapolation=extrapolation)
    aligned = AlignedInputs(config, PARAMS)
    rng = np.random.default_rng(seed)
    errors = {1: [], 5: [], 10: []}
    for i in range(1000):
        theta, theta_dot = demo_pitch(np.array(i * 1e-3))[:2] + noise * rng.standard_normal(2) * (
            1.0, OMEGA)
        aligned.samples.push(i * MS, i * MS, (theta, theta_dot, 0.0, 0.0), 50 * MS)
        if i > 300 and i % 7 == 0:
            for past_ms in errors:          # off the sample grid by 0.3 ms
                t_ns = (i + past_ms) * MS - 300_000
                alpha, q = aligned.inputs_at(t_ns, (i + 1) * MS)[:2]
                exact = joint_inputs(*demo_pitch(np.array(t_ns * 1e-9))[:2], 0.0, MACH,
                                     PARAMS.chord, PARAMS.speed_of_sound)
                errors[past_ms].append((abs(alpha - exact[0]), abs(q - exact[1])))
    return {past: np.max(values, axis=0) for past, values in errors.items()}


@pytest.mark.parametrize('noise', (0.0, 1e-5), ids=('exact samples', 'noise 1e-5 rad'))
def test_aligned_inputs_extrapolate_the_demo_motion_by_the_prediction(noise):
    predicted, cubic = _joint_states('prediction', noise), _joint_states('hermite', noise)
    if noise == 0.0:        # left: the interpolation between predicted samples, as within
        for past in predicted:
            assert predicted[past][0] < 1e-7 and predicted[past][1] < 1e-6
    for past in (5, 10):     # the cubic's error grows as (distance)^4 and with the noise
        assert np.all(predicted[past] < 0.1 * cubic[past])


def test_a_fit_outlives_the_rings_compaction():
    # The ring deletes its old samples from the lists now and then (SampleBuffer.push:
    # after ~5 s at 1 kHz with a 1 s horizon); a fit made before must index the same
    # samples after (it indexed past the list: IndexError in a demo's tick).
    samples = SampleBuffer(1_012 * MS)
    predictor, fresh_rows = Predictor(JOINTS), []
    for i in range(7000):
        value = demo_pitch(np.array(i * 1e-3))
        samples.push(i * MS, i * MS, tuple(float(v) for v in value), 50 * MS)
        newest = len(samples.stamps) - 1
        if i >= 200:
            asked = predictor.samples_past(samples, newest, 10 * MS)
            if samples.dropped and i % 500 == 0:      # against a fit made from nothing
                fresh_rows.append((asked[1], Predictor(JOINTS).samples_past(
                    samples, newest, 10 * MS)[1]))
    assert samples.dropped > 0 and len(fresh_rows) >= 2
    for rows, fresh in fresh_rows:
        assert np.array_equal(np.array(rows), np.array(fresh))
