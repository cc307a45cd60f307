# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The model against the checks of doc/model.md, closed forms and an ODE-solver reference."""

import math

from airfoil_ros.model import (
    AirfoilParams, decay_rates, frequency_response, indicial_response, matrices, Model,
    simulate,
)
import numpy as np
import pytest
from scipy import signal
from scipy.integrate import solve_ivp

MACHS = (0.3, 0.5, 0.8)
DEFAULT = AirfoilParams()
ALPHA = math.radians(1.0)


def omega_of(params, mach, k):
    """Angular frequency [rad/s] of reduced frequency k."""
    return 2.0 * k * mach * params.speed_of_sound / params.chord


def first_harmonic(t, y, omega):
    """Complex first-harmonic coefficient of y over t (least squares with a mean)."""
    basis = np.column_stack([np.cos(omega * t), np.sin(omega * t), np.ones_like(t)])
    (c, s, _), *_ = np.linalg.lstsq(basis, y, rcond=None)
    return c - 1j * s        # y = Re(H e^{i omega t}) = Re(H) cos - Im(H) sin


# --- indicial responses (doc/model.md: piston theory and steady limits) -------------------

@pytest.mark.parametrize('mach', MACHS, ids=lambda m: f'M{m}')
@pytest.mark.parametrize('x_ac', (0.25, 0.22), ids=('xac0.25', 'xac0.22'))
def test_alpha_step_initial_and_final(mach, x_ac):
    params = AirfoilParams(x_ac=x_ac)
    cn, cm = indicial_response(params, mach, np.array([0.0, 1e5]), input='alpha')
    cn_alpha = 2 * math.pi / math.sqrt(1 - mach ** 2)
    assert cn[0] == pytest.approx(4 / mach, rel=1e-14)
    assert cm[0] == pytest.approx(-1 / mach, rel=1e-14)
    assert cn[1] == pytest.approx(cn_alpha, rel=1e-12)
    assert cm[1] == pytest.approx((0.25 - x_ac) * cn_alpha, abs=1e-12)


@pytest.mark.parametrize('mach', MACHS, ids=lambda m: f'M{m}')
def test_q_step_initial_and_final(mach):
    cn, cm = indicial_response(DEFAULT, mach, np.array([0.0, 1e5]), input='q')
    cn_alpha = 2 * math.pi / math.sqrt(1 - mach ** 2)
    assert cn[0] == pytest.approx(1 / mach, rel=1e-14)
    assert cm[0] == pytest.approx(-7 / (12 * mach), rel=1e-14)
    assert cn[1] == pytest.approx(cn_alpha / 2, rel=1e-12)        # alpha_34 = q / 2
    assert cm[1] == pytest.approx(-cn_alpha / 16, rel=1e-12)      # -(pi / 8 beta)


@pytest.mark.parametrize('initial_input', ('alpha', 'q'))
@pytest.mark.parametrize('mach', MACHS, ids=lambda m: f'M{m}')
def test_stepper_from_rest_reproduces_indicial_response(mach, initial_input):
    dt = 1e-5
    s = 2 * mach * DEFAULT.speed_of_sound / DEFAULT.chord * dt * np.arange(400)
    cn, cm = indicial_response(DEFAULT, mach, s, input=initial_input)
    model = Model(DEFAULT, dt, initial='rest')
    u = (1.0, 0.0) if initial_input == 'alpha' else (0.0, 1.0)
    loads = np.array([model.step(*u, mach)[:2] for _ in s])
    np.testing.assert_allclose(loads[:, 0], cn, rtol=0, atol=1e-12 * np.max(np.abs(cn)))
    np.testing.assert_allclose(loads[:, 1], cm, rtol=0, atol=1e-12 * np.max(np.abs(cm)))


def test_alpha_step_decays_monotonically_towards_circulatory_lift():
    # Fig. 2: the noncirculatory spike decays, the circulatory lift builds up.
    s = np.linspace(0, 20, 2001)
    for mach in (0.3, 0.8):
        cn, _ = indicial_response(DEFAULT, mach, s)
        dip = int(np.argmin(cn))
        assert np.all(np.diff(cn[:dip + 1]) < 0)
        assert np.all(np.diff(cn[dip:]) > 0)
        assert cn[-1] < 2 * math.pi / math.sqrt(1 - mach ** 2)


# --- state-space form against the paper's x-form and a generic solver ----------------

@pytest.mark.parametrize('mach', MACHS, ids=lambda m: f'M{m}')
def test_matrices_match_paper_x_form(mach):
    # x = -z / lam turns the lagged form back into the paper's: its B matrix is
    # [1 1 1 0 1 1 0 0; .5 .5 0 1 0 0 1 1]^T and C follows from Eqs. 18, 20, A4, A8,
    # A15, A16 with x_i' = v_i + lam_i x_i.
    a, b, c, d = matrices(DEFAULT, mach)
    lam = np.diag(a)
    b_x = b / -lam[:, None]
    c_x = c * -lam[None, :]
    paper_b = np.array([[1, 1, 1, 0, 1, 1, 0, 0], [0.5, 0.5, 0, 1, 0, 0, 1, 1]]).T
    np.testing.assert_allclose(b_x, paper_b, rtol=1e-14, atol=0)
    beta = math.sqrt(1 - mach ** 2)
    w = 2 * mach * DEFAULT.speed_of_sound / DEFAULT.chord
    cn_alpha = 2 * math.pi / beta
    expected = np.zeros((2, 8))
    circulatory = cn_alpha * beta ** 2 * w
    expected[0, :4] = [circulatory * 0.3 * 0.14, circulatory * 0.7 * 0.53,
                       4 / mach * lam[2], 1 / mach * lam[3]]
    expected[1, 4:] = [-1.5 / mach * lam[4], 0.5 / mach * lam[5],
                       -math.pi / 16 * w * beta, -7 / (12 * mach) * lam[7]]
    np.testing.assert_allclose(c_x, expected, rtol=1e-13, atol=0)
    np.testing.assert_allclose(d, [[4 / mach, 1 / mach], [-1 / mach, -7 / (12 * mach)]],
                               rtol=1e-14)


@pytest.mark.parametrize('motion', ('pitch', 'plunge', 'q'))
@pytest.mark.parametrize('mach', MACHS, ids=lambda m: f'M{m}')
def test_frequency_response_matches_scipy_freqresp(mach, motion):
    k = np.array([0.0, 0.01, 0.05, 0.1, 0.2, 0.5])
    a, b, c, d = matrices(DEFAULT, mach)
    omega = omega_of(DEFAULT, mach, k)
    responses = []
    for column in (0, 1):
        system = signal.StateSpace(a, b[:, [column]], c, d[:, [column]])
        responses.append(np.array([signal.freqresp(
            signal.StateSpace(system.A, system.B, system.C[[row]], system.D[[row]]),
            w=omega)[1] for row in (0, 1)]))
    u_alpha, u_q = {'pitch': (1.0, 2j * k), 'plunge': (1.0, 0.0), 'q': (0.0, 1.0)}[motion]
    expected = responses[0] * u_alpha + responses[1] * u_q
    cn, cm = frequency_response(DEFAULT, mach, k, motion=motion)
    np.testing.assert_allclose(cn, expected[0], rtol=1e-12)
    np.testing.assert_allclose(cm, expected[1], rtol=1e-12, atol=1e-14)


@pytest.mark.parametrize('motion', ('pitch', 'plunge'))
def test_lift_phase_lag_grows_with_mach(motion):
    k = np.array([0.05, 0.1, 0.2])
    lags = np.array([-np.angle(frequency_response(DEFAULT, m, k, motion)[0])
                     for m in (0.3, 0.4, 0.5, 0.6, 0.7, 0.8)])
    assert np.all(np.diff(lags, axis=0) > 0)


def test_plunge_lift_lags_effective_angle_10_to_12_degrees():
    # Fig. 7: plunge at M = 0.2, k = 0.125, C_N lags the effective angle by ~10 deg.
    cn, _ = frequency_response(AirfoilParams(x_ac=0.22), 0.2, 0.125, motion='plunge')
    assert 10.0 <= -math.degrees(np.angle(cn)) <= 12.0


# --- time marching ---------------------------------------------------------------------

# Inputs are held linear between samples (first-order hold), so a stiff lag with a
# time constant far below the sample interval follows the chord between samples: its
# small lead (alpha - z ~ tau alpha_dot) is then a backward difference. That error
# dominates C_M, which is mostly noncirculatory (time constants ~1 ms here), and is
# why C_M is checked at 1000 samples a cycle while C_N meets the tolerances at 100.
# Measured worst cases at 100 samples a cycle: C_N 0.056 % and 0.012 deg (M 0.3,
# k 0.2), C_M 0.02 % and 1.6 deg (plunge, M 0.3, k 0.02); at 1000: C_M 0.047 deg.
@pytest.mark.parametrize('output, samples_per_cycle, amplitude_tol', (
    (0, 100, 6e-4), (1, 1000, 5e-4)), ids=('cn-100spc', 'cm-1000spc'))
@pytest.mark.parametrize('motion', ('pitch', 'plunge'))
@pytest.mark.parametrize('k', (0.02, 0.05, 0.1, 0.2), ids=lambda k: f'k{k}')
@pytest.mark.parametrize('mach', MACHS, ids=lambda m: f'M{m}')
def test_time_marching_matches_closed_form(mach, k, motion, output, samples_per_cycle,
                                           amplitude_tol):
    omega = omega_of(DEFAULT, mach, k)
    cycles = 12
    t = np.arange(cycles * samples_per_cycle + 1) * (2 * math.pi / omega / samples_per_cycle)
    alpha = ALPHA * np.cos(omega * t)
    q = -ALPHA * 2 * k * np.sin(omega * t) if motion == 'pitch' else 0.0
    marched = simulate(DEFAULT, t, alpha, q, mach)[output]
    expected = frequency_response(DEFAULT, mach, k, motion=motion)[output]
    last = slice(-4 * samples_per_cycle - 1, -1)     # four whole cycles, transients gone
    harmonic = first_harmonic(t[last], marched[last], omega) / ALPHA
    assert abs(harmonic) == pytest.approx(abs(expected), rel=amplitude_tol)
    assert math.degrees(np.angle(harmonic / expected)) == pytest.approx(0.0, abs=0.05)


def test_piecewise_linear_inputs_are_step_size_independent():
    mach, h = 0.5, 2e-4
    coarse_t = np.arange(201) * h
    rng = np.random.default_rng(1)
    coarse_alpha = np.cumsum(rng.normal(0, 0.01, coarse_t.size))
    coarse_q = rng.normal(0, 0.02, coarse_t.size)
    fine_t = np.arange(801) * (h / 4)
    fine_alpha = np.interp(fine_t, coarse_t, coarse_alpha)
    fine_q = np.interp(fine_t, coarse_t, coarse_q)
    coarse = np.array(simulate(DEFAULT, coarse_t, coarse_alpha, coarse_q, mach, 'rest'))
    fine = np.array(simulate(DEFAULT, fine_t, fine_alpha, fine_q, mach, 'rest'))
    np.testing.assert_allclose(fine[:, ::4], coarse, rtol=0, atol=1e-12)


def rotor_case(params, n_steps, revolutions=2.0):
    """Return a rotor section: M = 0.5 + 0.2 sin(psi), alpha = 4 deg - 3 deg sin(psi)."""
    rev_per_s = 20.0
    t_end = revolutions / rev_per_s
    t = np.linspace(0.0, t_end, n_steps + 1)
    psi_rate = 2 * math.pi * rev_per_s

    def inputs(time_s):
        psi = psi_rate * time_s
        mach = 0.5 + 0.2 * np.sin(psi)
        alpha = math.radians(4.0) - math.radians(3.0) * np.sin(psi)
        alpha_dot = -math.radians(3.0) * psi_rate * np.cos(psi)
        q = alpha_dot * params.chord / (mach * params.speed_of_sound)
        return alpha, q, mach
    return t, inputs


def rotor_reference(params, t, inputs):
    """C_N of the lagged-angle ODEs with continuous coefficients, by LSODA (tight)."""
    driver = np.array([0, 0, 1, 2, 1, 1, 2, 2])

    def rhs(time_s, z):
        alpha, q, mach = inputs(time_s)
        drive = np.array([alpha + 0.5 * q, alpha, q])[driver]
        return np.array(decay_rates(params, mach)) * (z - drive)

    alpha0, q0, _ = inputs(t[0])
    z0 = np.array([alpha0 + 0.5 * q0, alpha0, q0])[driver]
    solution = solve_ivp(rhs, (t[0], t[-1]), z0, method='LSODA', t_eval=t,
                         rtol=1e-12, atol=1e-15)
    alpha, q, mach = inputs(t)
    z = solution.y
    cn_alpha = params.lift_slope(mach)
    return (cn_alpha * (params.a1 * z[0] + params.a2 * z[1])
            + 4 / mach * (alpha - z[2]) + (q - z[3]) / mach)


def test_time_varying_mach_converges_at_second_order():
    errors = []
    t_ref, inputs = rotor_case(DEFAULT, 4000)
    reference = rotor_reference(DEFAULT, t_ref, inputs)
    for n in (250, 500, 1000, 2000):
        t, _ = rotor_case(DEFAULT, n)
        alpha, q, mach = inputs(t)
        cn = simulate(DEFAULT, t, alpha, q, mach).cn
        stride = 4000 // n
        errors.append(np.max(np.abs(cn - reference[::stride])))
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert errors[-1] < 1e-4 * np.max(np.abs(reference))
    np.testing.assert_allclose(orders, 2.0, atol=0.15)


# --- stepper and simulate agree ------------------------------------------------------

@pytest.mark.parametrize('initial', ('steady', 'rest'))
@pytest.mark.parametrize('mach_kind', ('constant', 'varying'))
def test_simulate_equals_a_loop_of_step(initial, mach_kind):
    dt = 1e-4
    n = 150_000 if mach_kind == 'varying' else 3000    # several simulate() chunks
    t, inputs = rotor_case(DEFAULT, n - 1, revolutions=(n - 1) * dt * 20)
    alpha, q, mach = inputs(t)
    if mach_kind == 'constant':
        mach = 0.45
    loads = np.array(simulate(DEFAULT, t, alpha, q, mach, initial))
    model = Model(DEFAULT, dt, initial)
    stride = 1 if mach_kind == 'constant' else 37
    mach_samples = np.broadcast_to(mach, t.shape)
    looped = np.array([model.step(a, b, m) for a, b, m in zip(alpha, q, mach_samples)]).T
    np.testing.assert_allclose(loads[:, ::stride], looped[:, ::stride], rtol=0, atol=1e-12)


def test_simulate_accepts_nonuniform_time():
    t = np.array([0.0, 1e-4, 3e-4, 3.5e-4, 6e-4])
    alpha = np.array([0.0, 0.01, 0.02, 0.0, -0.01])
    reference = Model(DEFAULT, 1e-4, 'rest')
    expected = [reference.step(alpha[0], 0.0, 0.5)]
    for previous, now, value in zip(t, t[1:], alpha[1:]):
        model = Model(DEFAULT, now - previous, 'rest')
        model.state = reference.state
        expected.append(model.step(value, 0.0, 0.5))
        reference.state = model.state
    np.testing.assert_allclose(np.array(simulate(DEFAULT, t, alpha, 0.0, 0.5, 'rest')),
                               np.array(expected).T, rtol=0, atol=1e-12)


def test_multi_period_step_equals_single_steps_for_linear_inputs():
    single, multi = Model(DEFAULT, 1e-3), Model(DEFAULT, 1e-3)
    single.step(0.0, 0.0, 0.4)
    multi.step(0.0, 0.0, 0.4)
    for i in range(1, 6):
        loads = single.step(0.01 * i, 0.002 * i, 0.4)
    np.testing.assert_allclose(multi.step(0.05, 0.01, 0.4, periods=5), loads,
                               rtol=0, atol=1e-13)


def test_fractional_periods_step_the_fraction_of_dt():
    t = np.array([0.0, 1e-3, 1.25e-3, 2.75e-3])
    alpha = np.array([0.0, 0.01, 0.015, -0.01])
    model = Model(DEFAULT, 1e-3, 'rest')
    got = [model.step(a, 0.0, 0.5, periods) for a, periods in zip(alpha, (1, 1, 0.25, 1.5))]
    np.testing.assert_allclose(np.array(got).T, np.array(simulate(DEFAULT, t, alpha, 0.0, 0.5,
                                                                  'rest')),
                               rtol=0, atol=1e-13)


def test_state_restores_exactly_and_reset_starts_over():
    model = Model(DEFAULT, 1e-3)
    for i in range(10):
        model.step(0.01 * math.sin(i), 0.0, 0.5)
    saved = model.state
    after = [model.step(0.02, 0.001, 0.5 + 0.01 * i) for i in range(5)]
    model.state = saved
    again = [model.step(0.02, 0.001, 0.5 + 0.01 * i) for i in range(5)]
    assert after == again
    model.reset()
    assert model.state is None
    first = model.step(0.05, 0.0, 0.5)
    assert first.cn == pytest.approx(2 * math.pi / math.sqrt(0.75) * 0.05, rel=1e-14)


def test_steady_start_is_equilibrium_and_loads_are_consistent():
    model = Model(AirfoilParams(x_ac=0.23), 1e-3)
    alpha = math.radians(5.0)
    for _ in range(3):
        cn, cm, cc, cd = model.step(alpha, 0.0, 0.4)
    cn_alpha = 2 * math.pi / math.sqrt(1 - 0.16)
    assert cn == pytest.approx(cn_alpha * alpha, rel=1e-13)
    assert cm == pytest.approx(0.02 * cn_alpha * alpha, rel=1e-12)
    assert cc == pytest.approx(cn_alpha * alpha ** 2, rel=1e-13)
    # Steady attached flow: leading-edge suction cancels the drag of the normal force
    # to first order, C_D = C_Na alpha (sin alpha - alpha cos alpha) = O(alpha^4).
    assert cd == pytest.approx(cn_alpha * alpha * (math.sin(alpha) - alpha * math.cos(alpha)),
                               rel=1e-10)


# --- Mach tables ---------------------------------------------------------------------

def test_mach_tables_interpolate_and_limit_the_range():
    params = AirfoilParams(cn_alpha=[(0.3, 6.0), (0.5, 7.0)], x_ac=[(0.2, 0.25), (0.6, 0.21)])
    assert params.mach_range == (0.3, 0.5)
    assert params.lift_slope(0.4) == pytest.approx(6.5, rel=1e-15)
    assert params.aerodynamic_centre(0.4) == pytest.approx(0.23, rel=1e-14)
    np.testing.assert_allclose(params.lift_slope(np.array([0.35, 0.45])), [6.25, 6.75],
                               rtol=1e-15)
    cn, cm = indicial_response(params, 0.4, np.array([1e5]))
    assert cn[0] == pytest.approx(6.5, rel=1e-12)
    assert cm[0] == pytest.approx(0.02 * 6.5, rel=1e-10)
