# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""BatchModel: N sections stepped together, each equal to an independent Model (and stall)."""

import math
from pathlib import Path

import airfoil_ros
from airfoil_ros.model import AirfoilParams, Airloads, joint_inputs, MachTable, Model
from airfoil_ros.model import ModelInputError, ParameterError, simulate
from airfoil_ros.model.batch import BatchModel, BatchState, section_params, simulate_sections
from airfoil_ros.model.batch_stall import BatchStallModel, BatchStallState, build_batch_model
from airfoil_ros.model.stall import load_stall_params, StallModel
import numpy as np
import pytest

N = 7
CHORDS = np.linspace(0.15, 0.6, N)
DT = 0.001


def unequal_params():
    """One AirfoilParams a section: unequal chords, x_ac, a tabled lift slope, kr."""
    params = []
    for index, chord in enumerate(CHORDS):
        extra = {}
        if index == 2:
            extra['cn_alpha'] = MachTable((0.1, 0.9), (5.8, 7.9))
        if index == 4:
            extra['x_ac'] = 0.23
            extra['kr'] = 1.0
        params.append(AirfoilParams(chord=float(chord), **extra))
    return params


def section_inputs(steps):
    """(alpha, q, mach) of shape (steps, N): unequal motions and Mach, Mach varying."""
    t = np.arange(steps)[:, None] * DT
    phase = np.linspace(0.0, 2.0, N)
    alpha = 0.05 + 0.08 * np.sin(60.0 * t + phase) + 0.01 * np.sin(180.0 * t)
    q = 0.02 * np.cos(60.0 * t + phase)
    mach = np.linspace(0.2, 0.7, N) + 0.05 * np.sin(5.0 * t)
    return alpha, q, mach


@pytest.mark.parametrize('initial', ('steady', 'rest'))
def test_each_section_equals_an_independent_model(initial):
    params = unequal_params()
    alpha, q, mach = section_inputs(400)
    batch = BatchModel(params, DT, initial)
    models = [Model(p, DT, initial) for p in params]
    for step in range(alpha.shape[0]):
        periods = 2 if step == 200 else 1             # one catch-up step
        got = batch.step(alpha[step], q[step], mach[step], periods)
        for index, model in enumerate(models):
            want = model.step(alpha[step, index], q[step, index], mach[step, index],
                              periods)
            for name, value in zip(('cn', 'cm', 'cc', 'cd'), want):
                assert getattr(got, name)[index] == pytest.approx(value, rel=1e-13,
                                                                  abs=1e-13)
    state = batch.state
    for index, model in enumerate(models):
        np.testing.assert_allclose(state.z[index], model.state.z, rtol=1e-13, atol=1e-15)
        assert state.mach[index] == model.state.mach


def test_cubic_step_of_each_section_equals_its_model():
    params = unequal_params()
    alpha, q, mach = section_inputs(60)
    alpha_dot = np.gradient(alpha, DT, axis=0)
    q_dot = np.gradient(q, DT, axis=0)
    batch = BatchModel(params, DT)
    models = [Model(p, DT) for p in params]
    batch.step(alpha[0], q[0], mach[0])
    for index, model in enumerate(models):
        model.step(alpha[0, index], q[0, index], mach[0, index])
    for step in range(1, alpha.shape[0]):
        got = batch.step(alpha[step], q[step], mach[step],
                         start_rates=(alpha_dot[step - 1], q_dot[step - 1]),
                         end_rates=(alpha_dot[step], q_dot[step]))
        for index, model in enumerate(models):
            want = model.step(alpha[step, index], q[step, index], mach[step, index],
                              start_rates=(alpha_dot[step - 1, index], q_dot[step - 1, index]),
                              end_rates=(alpha_dot[step, index], q_dot[step, index]))
            assert got.cn[index] == pytest.approx(want.cn, rel=1e-13, abs=1e-13)
            assert got.cm[index] == pytest.approx(want.cm, rel=1e-13, abs=1e-13)


def test_shared_params_with_chords_and_a_shared_float_mach():
    batch = BatchModel(AirfoilParams(), DT, chords=CHORDS)
    models = [Model(AirfoilParams(chord=float(c)), DT) for c in CHORDS]
    for step in range(50):
        alpha = 0.1 * math.sin(0.3 * step) * np.ones(N)
        got = batch.step(alpha, 0.0, 0.45)
        for index, model in enumerate(models):
            assert got.cm[index] == pytest.approx(model.step(alpha[index], 0.0, 0.45).cm,
                                                  rel=1e-13, abs=1e-13)


def test_simulate_sections_equals_simulate_of_each_section():
    params = unequal_params()
    alpha, q, mach = section_inputs(300)
    t = np.arange(300) * DT
    alpha_dot = np.gradient(alpha, DT, axis=0)
    for hold, rates in (('linear', {}), ('cubic', {}), ('cubic', {'alpha_dot': alpha_dot})):
        loads = simulate_sections(params, t, alpha, q, mach[0], hold=hold, **rates)
        assert loads.cn.shape == (300, N)
        for index, p in enumerate(params):
            given = {name: value[:, index] for name, value in rates.items()}
            want = simulate(p, t, alpha[:, index], q[:, index], mach[0, index], hold=hold,
                            **given)
            np.testing.assert_allclose(loads.cm[:, index], want.cm, rtol=1e-13, atol=1e-15)


def _stepped_20(instants):
    """Return a BatchModel of unequal sections stepped 20 times, and ``instants`` inputs."""
    batch = BatchModel(unequal_params(), DT)
    alpha, q, mach = section_inputs(instants)
    for step in range(20):
        batch.step(alpha[step], q[step], mach[step])
    return batch, alpha, q, mach


def test_state_round_trip_and_reset():
    batch, alpha, q, mach = _stepped_20(30)
    saved = batch.state
    ahead = [batch.step(alpha[step], q[step], mach[step]) for step in range(20, 30)]
    batch.state = saved
    again = [batch.step(alpha[step], q[step], mach[step]) for step in range(20, 30)]
    for first, second in zip(ahead, again):
        np.testing.assert_array_equal(first.cn, second.cn)
    batch.reset()
    assert batch.state is None
    batch.step(alpha[0], q[0], mach[0])
    np.testing.assert_allclose(batch.state.z[:, 2], alpha[0], rtol=0, atol=0)  # steady


def test_a_state_given_as_lags_restores_to_rounding():
    """A BatchState built from z (not taken from a model) continues as the model it came from."""
    batch, alpha, q, mach = _stepped_20(40)
    taken = batch.state
    given = BatchState(np.array(taken.z), np.array(taken.alpha), np.array(taken.q),
                       np.array(taken.mach))
    other = BatchModel(unequal_params(), DT)
    other.state = given
    np.testing.assert_allclose(other.state.z, taken.z, rtol=1e-15, atol=1e-18)
    for step in range(20, 40):
        want, got = batch.step(alpha[step], q[step], mach[step]), other.step(
            alpha[step], q[step], mach[step])
        for name in ('cn', 'cm', 'cc', 'cd'):
            np.testing.assert_allclose(getattr(got, name), getattr(want, name), rtol=1e-13,
                                       atol=1e-13)


def test_joint_inputs_use_each_sections_chord_and_pitch_axis():
    axes = np.linspace(0.2, 0.5, N)
    batch = BatchModel(AirfoilParams(), DT, chords=CHORDS, pitch_axes=axes)
    alpha, q = batch.joint_inputs(0.1, 2.0, 0.3, 0.4)
    for index in range(N):
        want = joint_inputs(0.1, 2.0, 0.3, 0.4, CHORDS[index], 340.3, axes[index])
        assert alpha[index] == pytest.approx(want[0], rel=1e-15)
        assert q[index] == pytest.approx(want[1], rel=1e-15)


def test_bad_input_names_the_section_and_keeps_the_state():
    batch = BatchModel(unequal_params(), DT)
    alpha, q, mach = section_inputs(2)
    batch.step(alpha[0], q[0], mach[0])
    before = batch.state
    bad_alpha = alpha[1].copy()
    bad_alpha[3] = math.nan
    with pytest.raises(ModelInputError, match=r'alpha\[3\] = nan is not finite'):
        batch.step(bad_alpha, q[1], mach[1])
    bad_q = q[1].copy()
    bad_q[5] = math.inf
    with pytest.raises(ModelInputError, match=r'q\[5\] = inf is not finite'):
        batch.step(alpha[1], bad_q, mach[1])
    bad_mach = mach[1].copy()
    bad_mach[2] = 0.95            # section 2's lift-slope table ends at 0.9
    with pytest.raises(ModelInputError, match=r'section 2: mach = 0.95 is outside'):
        batch.step(alpha[1], q[1], bad_mach)
    with pytest.raises(ModelInputError, match=r'alpha has shape \(3,\): expected \(7,\)'):
        batch.step(np.zeros(3), q[1], mach[1])
    with pytest.raises(ModelInputError, match=r'end_rates q_dot\[0\] = nan is not finite'):
        batch.step(alpha[1], q[1], mach[1], start_rates=(0.0, 0.0),
                   end_rates=(0.0, np.full(N, math.nan)))
    after = batch.state
    for field in BatchState._fields:
        np.testing.assert_array_equal(getattr(after, field), getattr(before, field))


def test_bad_sections_are_refused():
    with pytest.raises(ParameterError, match=r'section counts disagree'):
        section_params([AirfoilParams()] * 3, chords=[0.1, 0.2])
    with pytest.raises(ParameterError, match=r'no sections'):
        section_params(AirfoilParams())
    with pytest.raises(ParameterError, match=r'section 1: chord = -0.2 must be > 0'):
        section_params(AirfoilParams(), chords=[0.1, -0.2])
    with pytest.raises(ParameterError, match=r'params\[1\] = 3: expected an AirfoilParams'):
        section_params([AirfoilParams(), 3])
    with pytest.raises(ParameterError, match=r'pitch_axes\[1\] = 1.5 is outside \[0, 1\]'):
        BatchModel(AirfoilParams(), DT, pitch_axes=[0.25, 1.5])


def test_sections_at_the_mach_floor_equal_their_models():
    """The 1/M impulsive terms cancel at low Mach: the batch forms v - z first, as Model."""
    mach = np.array([0.001, 0.002, 0.01, 0.05, 0.3, 0.9])
    chords = np.linspace(0.2, 0.5, mach.size)
    batch = BatchModel(AirfoilParams(), DT, chords=chords)
    models = [Model(AirfoilParams(chord=float(c)), DT) for c in chords]
    for step in range(1500):
        alpha = 0.05 + 0.05 * np.sin(0.01 * step + np.arange(mach.size))
        q = 0.001 * np.cos(0.01 * step + np.arange(mach.size))
        got = batch.step(alpha, q, mach)
        for index, model in enumerate(models):
            want = model.step(alpha[index], q[index], mach[index])
            for name, value in zip(('cn', 'cm', 'cc', 'cd'), want):
                assert getattr(got, name)[index] == pytest.approx(value, rel=1e-13,
                                                                  abs=1e-13)


# The stall model over N sections: one StallModel a section (model.batch_stall).

def naca0012_stall():
    """Return the shipped NACA 0012 table and its calibrated constants."""
    table = Path(airfoil_ros.__file__).parents[1] / 'config/airfoils/naca0012.yaml'
    return load_stall_params(table)


def stall_inputs(steps):
    """(alpha, q, mach) of shape (steps, N): 10 +- 12 deg at 2 Hz, each its phase; M 0.26-0.34."""
    t = np.arange(steps)[:, None] * DT
    phase = 2.0 * math.pi * 2.0 * t + np.linspace(0.0, 2.0, N)
    alpha = math.radians(10.0) + math.radians(12.0) * np.sin(phase)
    mach = np.linspace(0.26, 0.34, N) + 0.005 * np.sin(3.0 * t)
    q = math.radians(12.0) * 2.0 * math.pi * 2.0 * np.cos(phase) * CHORDS / (mach * 340.3)
    return alpha, q, mach


@pytest.mark.parametrize('initial', ('steady', 'rest'))
def test_each_stalled_section_equals_an_independent_stall_model(initial):
    stall = naca0012_stall()
    params = [AirfoilParams(chord=float(c)) for c in CHORDS]
    batch = BatchStallModel(params, stall, DT, initial)
    models = [StallModel(p, stall, DT, initial) for p in params]
    alpha, q, mach = stall_inputs(600)
    for step in range(alpha.shape[0]):
        periods = 2 if step % 50 == 7 else 1
        got = batch.step(alpha[step], q[step], mach[step], periods)
        extra = batch.extra_values
        for index, model in enumerate(models):
            want = model.step(alpha[step, index], q[step, index], mach[step, index], periods)
            for name, value in zip(Airloads._fields, want):
                assert getattr(got, name)[index] == pytest.approx(value, rel=0, abs=1e-15)
            assert tuple(extra[:, index]) == pytest.approx(model.extra_values, rel=0,
                                                           abs=1e-15)
    assert batch.onsets == sum(model.onsets for model in models) >= N   # every one stalled
    state = batch.state
    for index, model in enumerate(models):
        want = model.state
        assert tuple(state.z[index]) == pytest.approx(want.z, rel=0, abs=1e-15)
        for name in BatchStallState._fields[1:]:
            assert getattr(state, name)[index] == pytest.approx(getattr(want, name), rel=0,
                                                                abs=1e-15)


def test_stall_sections_state_round_trip_and_bad_input_keep_the_state():
    batch = BatchStallModel(AirfoilParams(), naca0012_stall(), DT, chords=CHORDS)
    alpha, q, mach = stall_inputs(80)
    for step in range(60):
        batch.step(alpha[step], q[step], mach[step])
    saved = batch.state
    ahead = [batch.step(alpha[step], q[step], mach[step]) for step in range(60, 80)]
    batch.state = saved
    again = [batch.step(alpha[step], q[step], mach[step]) for step in range(60, 80)]
    for first, second in zip(ahead, again):
        np.testing.assert_array_equal(first.cn, second.cn)
    before = batch.state
    bad_q = q[0].copy()
    bad_q[4] = math.nan
    with pytest.raises(ModelInputError, match=r'q\[4\] = nan is not finite'):
        batch.step(alpha[0], bad_q, mach[0])
    bad_mach = mach[0].copy()
    bad_mach[5] = 0.5             # the table's polars span M 0.25 .. 0.35
    with pytest.raises(ModelInputError, match=r'section 5: .*0\.5'):
        batch.step(alpha[0], q[0], bad_mach)
    with pytest.raises(ModelInputError, match=r'periods = 0 must be'):
        batch.step(alpha[0], q[0], mach[0], 0)
    bad_state = before._replace(f_lagged=np.full(N, 1.5))
    with pytest.raises(ModelInputError, match=r'section 0: .*f_lagged = 1.5 must lie in'):
        batch.state = bad_state
    after = batch.state
    for field in BatchStallState._fields:
        np.testing.assert_array_equal(getattr(after, field), getattr(before, field))


def test_build_batch_model_gives_the_stall_model_with_a_stall_table():
    stall = naca0012_stall()
    attached = build_batch_model(AirfoilParams(), DT, chords=CHORDS, pitch_axes=[0.3] * N)
    stalled = build_batch_model(AirfoilParams(), DT, stall=stall, chords=CHORDS,
                                pitch_axes=[0.3] * N)
    assert isinstance(attached, BatchModel) and isinstance(stalled, BatchStallModel)
    for model in (attached, stalled):
        np.testing.assert_array_equal(model.chords, CHORDS)
        alpha, q = model.joint_inputs(0.1, 2.0, 0.3, 0.3)
        want = joint_inputs(0.1, 2.0, 0.3, 0.3, CHORDS[3], 340.3, 0.3)
        assert (alpha[3], q[3]) == pytest.approx(want, rel=1e-15)
    stalled.dt = 5e-4
    assert [model.dt for model in stalled.models] == [5e-4] * N
