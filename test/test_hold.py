# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The cubic hold: exact for a cubic input, fourth order in the step; the linear hold kept."""

import math

from airfoil_ros.model import AirfoilParams, matrices, Model, ModelInputError, simulate
from airfoil_ros.model.attached import STATE_NAMES
from airfoil_ros.model.benchmarks import demo_pitch, hold_errors
from airfoil_ros.model.lags import cubic_hold_weights, hold_weights, neighbour_slopes
import numpy as np
import pytest

PARAMS = AirfoilParams()
MACH = 0.4
# v = S u: the driving input of each lag from u = (alpha, q) (alpha_34 = alpha + q/2).
INPUT_MAP = np.array([[1.0, 0.5], [1.0, 0.5], [1.0, 0.0], [0.0, 1.0],
                      [1.0, 0.0], [1.0, 0.0], [0.0, 1.0], [0.0, 1.0]])


def cubic_inputs(t):
    """(alpha, q, alpha_dot, q_dot): independent cubics in t (q is not alpha's rate)."""
    alpha = 0.02 + 1.5 * t - 40.0 * t ** 2 + 300.0 * t ** 3
    q = -0.01 + 0.8 * t + 20.0 * t ** 2 - 500.0 * t ** 3
    return alpha, q, 1.5 - 80.0 * t + 900.0 * t ** 2, 0.8 + 40.0 * t - 1500.0 * t ** 2


def exact_cubic_loads(t):
    """Return the closed form from equilibrium at t = 0 for ``cubic_inputs``: (C_N, C_M).

    For a polynomial v the lag ``z' = lam (z - v)`` has the particular solution
    ``z_p = v + v'/lam + v''/lam^2 + v'''/lam^3`` (substitute: both sides are
    ``v' + v''/lam + v'''/lam^2``), so ``z = z_p + e^{lam t} (z(0) - z_p(0))``.
    """
    a, b, c, d = matrices(PARAMS, MACH)
    lam = np.diag(a)[:, None]
    alpha_coefficients = np.array([0.02, 1.5, -40.0, 300.0])
    q_coefficients = np.array([-0.01, 0.8, 20.0, -500.0])
    coefficients = INPUT_MAP @ np.vstack([alpha_coefficients, q_coefficients])   # (8, 4)

    def derivatives(time):
        # v, v', v'', v''' of each lag's input at the times: (4, 8, n)
        powers = np.vstack([np.ones_like(time), time, time ** 2, time ** 3])
        rows = []
        for order in range(4):
            factor = np.array([math.perm(j, order) if j >= order else 0 for j in range(4)])
            shifted = np.vstack([powers[max(j - order, 0)] for j in range(4)])
            rows.append((coefficients * factor) @ shifted)
        return np.array(rows)

    def particular(time):
        v = derivatives(time)
        return v[0] + v[1] / lam + v[2] / lam ** 2 + v[3] / lam ** 3

    zero = np.zeros(1)
    z = particular(t) + np.exp(lam * t) * (derivatives(zero)[0] - particular(zero))
    alpha, q, _, _ = cubic_inputs(t)
    y = c @ z + d @ np.vstack([alpha, q])
    return y[0], y[1]


@pytest.mark.parametrize('rates', ('given', 'from samples'))
@pytest.mark.parametrize('spacing', ('uniform', 'uneven'))
def test_cubic_hold_is_exact_for_a_cubic_input(rates, spacing):
    t = np.linspace(0.0, 0.05, 41)
    if spacing == 'uneven':
        t = t + 0.4 * np.diff(t).mean() * np.sin(np.arange(t.size) ** 2) * (t > 0) * (t < t[-1])
    alpha, q, alpha_dot, q_dot = cubic_inputs(t)
    given = {'alpha_dot': alpha_dot, 'q_dot': q_dot} if rates == 'given' else {}
    loads = simulate(PARAMS, t, alpha, q, MACH, hold='cubic', **given)
    cn, cm = exact_cubic_loads(t)
    np.testing.assert_allclose(loads.cn, cn, rtol=0, atol=1e-12 * np.abs(cn).max())
    np.testing.assert_allclose(loads.cm, cm, rtol=0, atol=1e-12 * np.abs(cm).max())
    linear = simulate(PARAMS, t, alpha, q, MACH)
    assert np.abs(linear.cm - cm).max() > 1e4 * np.abs(loads.cm - cm).max()


def test_stepper_cubic_hold_is_simulate_cubic_hold():
    t = np.arange(0.0, 0.05, 0.001)
    alpha, q, alpha_dot, q_dot = cubic_inputs(t)
    mach = 0.4 + 0.1 * t                      # a varying Mach, frozen at midpoints by both
    model = Model(PARAMS, 0.001)
    stepped = [model.step(alpha[0], q[0], mach[0])]
    for i in range(1, t.size):
        stepped.append(model.step(alpha[i], q[i], mach[i],
                                  start_rates=(alpha_dot[i - 1], q_dot[i - 1]),
                                  end_rates=(alpha_dot[i], q_dot[i])))
    offline = simulate(PARAMS, t, alpha, q, mach, hold='cubic', alpha_dot=alpha_dot,
                       q_dot=q_dot)
    for name, column in zip(('cn', 'cm', 'cc', 'cd'), np.array(stepped).T):
        np.testing.assert_allclose(column, getattr(offline, name), rtol=1e-13, atol=1e-15)


# --- order of the error against solve_ivp: the demo's motion (benchmarks.hold_errors) -----

HOLD_NAMES = {('linear', False): 'linear', ('cubic', False): 'cubic (rates from samples)',
              ('cubic', True): 'cubic (given rates)'}


@pytest.fixture(scope='module')
def hold_table():
    """``hold_errors`` at 92, 184 and 368 samples a cycle (solve_ivp reference)."""
    return hold_errors((92, 184, 368))


@pytest.mark.parametrize(('hold', 'given_rates', 'order'), (
    ('cubic', True, 4.0), ('cubic', False, 4.0), ('linear', False, 2.0)),
    ids=('cubic-given-rates', 'cubic-rates-from-samples', 'linear'))
def test_error_falls_with_the_order_of_the_hold(hold_table, hold, given_rates, order):
    name = HOLD_NAMES[hold, given_rates]
    for coarse, fine in zip(hold_table, hold_table[1:]):
        for load in ('cn', 'cm'):
            measured = math.log2(coarse[name][load][1] / fine[name][load][1])
            assert measured == pytest.approx(order, abs=0.45), (name, load, hold_table)


def test_cubic_hold_meets_the_demo_target(hold_table):
    """Issue 15: at the demo's 92 samples a cycle, C_M rms <= 0.01 %, C_N <= 0.001 %.

    Against the converged solution (solve_ivp); the linear hold is 0.57 % here.
    """
    row = hold_table[0]
    assert row['samples_per_cycle'] == 92
    for given_rates in (True, False):
        errors = row[HOLD_NAMES['cubic', given_rates]]
        assert errors['cn'][0] <= 0.001
        assert errors['cm'][0] <= 0.01
    assert row['linear']['cm'][0] > 0.5


# --- the linear hold is the default, unchanged -------------------------------------------

def test_default_hold_is_the_first_order_hold():
    t = np.arange(0.0, 0.1, 0.001)
    alpha, q, _, _ = demo_pitch(PARAMS, t)
    default = simulate(PARAMS, t, alpha, q, MACH)
    linear = simulate(PARAMS, t, alpha, q, MACH, hold='linear')
    for got, want in zip(default, linear):
        assert np.array_equal(got, want)
    model = Model(PARAMS, 0.001)
    stepped = np.array([model.step(a, b, MACH) for a, b in zip(alpha, q)])
    np.testing.assert_allclose(stepped[:, 1], default.cm, rtol=1e-13, atol=1e-15)


def test_weights_of_a_straight_line_are_the_first_order_hold():
    for rate in (-1e-6, -0.3, -1.0, -7.0, -5e3):
        e, w0, w1, s0, s1 = cubic_hold_weights(rate, 1e-3)
        decay, hold, ramp = hold_weights(rate, 1e-3)
        # exp(r) against hold_weights' 1 + expm1(r) (|r| < 1): equal to rounding
        assert e == pytest.approx(decay, rel=1e-15, abs=0.0)
        assert w0 + w1 + e == pytest.approx(1.0, abs=1e-15)
        # slopes v1 - v0 at both ends: the cubic terms vanish
        assert w0 - s0 - s1 == pytest.approx(hold, abs=1e-15)
        assert w1 + s0 + s1 == pytest.approx(ramp, abs=1e-15)


def test_neighbour_slopes_of_a_cubic_are_exact():
    t = np.array([0.0, 0.3, 0.35, 0.9, 1.0, 1.7])
    s0, s1 = neighbour_slopes(t, 2.0 - t + 3.0 * t ** 2 - 0.5 * t ** 3)
    h = np.diff(t)
    rate = -1.0 + 6.0 * t - 1.5 * t ** 2
    np.testing.assert_allclose(s0, h * rate[:-1], rtol=1e-13, atol=1e-14)
    np.testing.assert_allclose(s1, h * rate[1:], rtol=1e-13, atol=1e-14)


# --- bad input -----------------------------------------------------------------------------

def test_bad_hold_and_rates_are_refused():
    t = np.arange(0.0, 0.01, 0.001)
    with pytest.raises(ModelInputError, match=r"hold = 'quadratic' is not one of"):
        simulate(PARAMS, t, 0.0, 0.0, MACH, hold='quadratic')
    with pytest.raises(ModelInputError, match=r"alpha_dot is only used by hold='cubic'"):
        simulate(PARAMS, t, 0.0, 0.0, MACH, alpha_dot=np.zeros(t.size))
    with pytest.raises(ModelInputError, match=r'q_dot has 3 samples but t has 10'):
        simulate(PARAMS, t, 0.0, 0.0, MACH, hold='cubic', q_dot=np.zeros(3))
    with pytest.raises(ModelInputError, match=r'alpha_dot = nan is not finite'):
        simulate(PARAMS, t, 0.0, 0.0, MACH, hold='cubic', alpha_dot=np.full(t.size, np.nan))


def test_bad_step_rates_leave_the_state_unchanged():
    model = Model(PARAMS, 0.001)
    model.step(0.01, 0.0, MACH)
    before = model.state
    with pytest.raises(ModelInputError, match='start_rates and end_rates go together'):
        model.step(0.02, 0.0, MACH, start_rates=(0.0, 0.0))
    with pytest.raises(ModelInputError, match=r'end_rates = \(nan, 0.0\) is not finite'):
        model.step(0.02, 0.0, MACH, start_rates=(0.0, 0.0), end_rates=(math.nan, 0.0))
    with pytest.raises(ModelInputError, match=r"start_rates = 'fast': expected a pair"):
        model.step(0.02, 0.0, MACH, start_rates='fast', end_rates=(0.0, 0.0))
    assert model.state == before
    assert len(before.z) == len(STATE_NAMES)
