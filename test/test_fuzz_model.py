# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Fuzz the model's inputs (hypothesis, bounded and derandomized: the same cases each run).

Two properties: whatever floats arrive, nothing but the documented
ModelInputError / ParameterError escapes, and a rejected sample changes
nothing; finite inputs inside the documented ranges never give a non-finite
output. The ranges: Mach in ``params.mach_range`` (the model's check), and
for alpha and q, which the model does not bound, the node's plausibility
limits: |alpha| <= pi and |q| <= 10.
"""

import math

from airfoil_ros.model import AirfoilParams, Model, ModelInputError, ParameterError, simulate
from hypothesis import given, HealthCheck, settings, strategies as st
import numpy as np

FUZZ = settings(max_examples=100, deadline=None, derandomize=True,
                suppress_health_check=[HealthCheck.too_slow])
ANY_FLOAT = st.floats(allow_nan=True, allow_infinity=True)
ALPHA = st.floats(-math.pi, math.pi)
Q = st.floats(-10.0, 10.0)
MACH = st.floats(0.001, 0.999)
PARAMS = st.builds(
    AirfoilParams, chord=st.floats(0.01, 10.0), speed_of_sound=st.floats(100.0, 400.0),
    cn_alpha=st.one_of(st.none(), st.floats(1.0, 10.0)), x_ac=st.floats(0.0, 1.0),
    kr=st.floats(0.5, 1.5))


@FUZZ
@given(steps=st.lists(st.tuples(ANY_FLOAT, ANY_FLOAT, ANY_FLOAT,
                                st.one_of(st.integers(-3, 5), st.floats(0.5, 2.5))),
                      min_size=1, max_size=30),
       dt=st.sampled_from([1e-4, 1e-3, 1e-2]))
def test_step_on_any_floats_raises_only_model_input_error(steps, dt):
    model = Model(AirfoilParams(), dt)
    for alpha, q, mach, periods in steps:
        before = model.state
        try:
            model.step(alpha, q, mach, periods)
        except ModelInputError:
            assert model.state == before           # a rejected sample changes nothing


@FUZZ
@given(params=PARAMS, dt=st.floats(1e-5, 0.05),
       steps=st.lists(st.tuples(ALPHA, Q, MACH, st.integers(1, 1000)), min_size=1,
                      max_size=40))
def test_step_in_range_gives_finite_loads(params, dt, steps):
    model = Model(params, dt)
    for alpha, q, mach, periods in steps:
        if params.mach_error(mach) is not None:
            continue
        out = model.step(alpha, q, mach, periods)
        assert all(math.isfinite(value) for value in out), (alpha, q, mach, periods, out)
        assert all(math.isfinite(value) for value in model.state.z)


@FUZZ
@given(values=st.lists(st.tuples(ANY_FLOAT, ANY_FLOAT, ANY_FLOAT, ANY_FLOAT), min_size=0,
                       max_size=20),
       initial=st.sampled_from(['steady', 'rest', 'cold']))
def test_simulate_on_any_floats_raises_only_model_input_error(values, initial):
    t, alpha, q, mach = (np.array(column) for column in zip(*values)) if values else (
        np.array([]),) * 4
    with np.errstate(over='ignore'):                # a sum of huge steps: t = inf
        t = np.cumsum(np.abs(t))
    try:
        loads = simulate(AirfoilParams(), t, alpha, q, mach, initial)
    except ModelInputError:
        return
    assert len(loads.cn) == len(values)


@FUZZ
@given(params=PARAMS, samples=st.lists(st.tuples(st.floats(1e-5, 0.05), ALPHA, Q, MACH),
                                       min_size=2, max_size=60))
def test_simulate_in_range_gives_finite_loads(params, samples):
    dt, alpha, q, mach = (np.array(column) for column in zip(*samples))
    t = np.cumsum(dt)
    if np.any(np.diff(t) <= 0) or any(params.mach_error(m) for m in mach):
        return                                     # rounding made two instants equal
    loads = simulate(params, t, alpha, q, mach)
    for name, values in loads._asdict().items():
        assert np.all(np.isfinite(values)), name


@FUZZ
@given(chord=ANY_FLOAT, speed_of_sound=ANY_FLOAT, kr=ANY_FLOAT, x_ac=st.one_of(
    ANY_FLOAT, st.lists(st.tuples(ANY_FLOAT, ANY_FLOAT), max_size=4), st.text(max_size=3)),
    cn_alpha=st.one_of(st.none(), ANY_FLOAT, st.lists(st.tuples(ANY_FLOAT, ANY_FLOAT),
                                                      max_size=4)),
    mach_min=ANY_FLOAT, mach_max=ANY_FLOAT)
def test_parameters_raise_only_parameter_error(chord, speed_of_sound, kr, x_ac, cn_alpha,
                                               mach_min, mach_max):
    try:
        params = AirfoilParams(chord=chord, speed_of_sound=speed_of_sound, kr=kr, x_ac=x_ac,
                               cn_alpha=cn_alpha, mach_min=mach_min, mach_max=mach_max)
    except ParameterError:
        return
    low, high = params.mach_range
    assert 0.001 <= low < high <= 1.0
    assert AirfoilParams.from_dict(params.to_dict()) == params


@FUZZ
@given(params=PARAMS, samples=st.lists(st.tuples(st.floats(1e-5, 0.05), ALPHA, Q, MACH),
                                       min_size=2, max_size=60),
       given_rates=st.booleans())
def test_cubic_simulate_in_range_gives_finite_loads(params, samples, given_rates):
    dt, alpha, q, mach = (np.array(column) for column in zip(*samples))
    t = np.cumsum(dt)
    if np.any(np.diff(t) <= 0) or any(params.mach_error(m) for m in mach):
        return                                     # rounding made two instants equal
    rates = {'alpha_dot': np.gradient(alpha, t), 'q_dot': np.gradient(q, t)} if (
        given_rates and t.size > 1) else {}
    loads = simulate(params, t, alpha, q, mach, hold='cubic', **rates)
    for name, values in loads._asdict().items():
        assert np.all(np.isfinite(values)), name


@FUZZ
@given(steps=st.lists(st.tuples(ALPHA, Q, MACH, ANY_FLOAT, ANY_FLOAT), min_size=1,
                      max_size=30))
def test_cubic_step_on_any_rates_raises_only_model_input_error(steps):
    model = Model(AirfoilParams(), 1e-3)
    previous, plausible = (0.0, 0.0), True
    for alpha, q, mach, alpha_dot, q_dot in steps:
        before = model.state
        try:
            out = model.step(alpha, q, mach, start_rates=previous, end_rates=(alpha_dot, q_dot))
        except ModelInputError:
            assert model.state == before           # a rejected sample changes nothing
            continue
        # the lags keep what absurd rates did to them: finite loads only while none came
        plausible = plausible and all(abs(rate) < 1e6 for rate in previous + (alpha_dot, q_dot))
        if plausible:
            assert all(math.isfinite(value) for value in out)
        previous = (alpha_dot, q_dot)
