# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The stall model: closed forms, an ODE-solver reference, the NASA frames, bad input."""

from dataclasses import replace
import doctest
import math
import warnings

from airfoil_ros.model import (
    AirfoilParams, decay_rates, Model, ModelInputError, ParameterError, simulate,
)
from airfoil_ros.model import stall as stall_module
from airfoil_ros.model.airfoil_table import AirfoilTable, Polar, TableWarning
from airfoil_ros.model.stall import (
    _ARRAY_OPS, _FLOAT_OPS, _moment_factor, _time_factors, _time_factors_float, CONSTANT_NAMES,
    load_stall_params, simulate_stall, StallModel, StallParams, T_M_REATTACHING_FACTOR,
)
from airfoil_ros.tools.validate import stall_cases
import numpy as np
import pytest
from scipy.integrate import solve_ivp

CHORD, SOUND = 0.61, 340.0
NACA = stall_cases.naca0012_table()
STALL = StallParams(NACA)
# The refinements (S20), (S21), (S26), (S29), (S30) switched on, with large delays.
REFINEMENTS = ('reattach_delay_deg', 'onset_delay_deg', 'rate_saturation', 'moment_k1_shift',
               'moment_k2_shift', 'reattach_gate', 'hysteresis_onset_deg')
REFINED = StallParams(NACA, reattach_delay_deg=4.0, onset_delay_deg=3.0, rate_saturation=0.02,
                      moment_k1_shift=0.05, moment_k2_shift=-0.04, reattach_gate=1.0,
                      hysteresis_onset_deg=1.5)
PARAMS = AirfoilParams(chord=CHORD, speed_of_sound=SOUND)


def linear_table(slope=6.1, x_ac=0.26):
    """Build a table linear everywhere: f = 1, no critical C_N, C_d0 = 0 (the attached model)."""
    alpha_deg = np.linspace(-30, 30, 61)
    a = np.radians(alpha_deg)
    cn, cc = slope * a, slope * a * a
    cl, cd = cn * np.cos(a) + cc * np.sin(a), cn * np.sin(a) - cc * np.cos(a)
    with warnings.catch_warnings():
        warnings.simplefilter('ignore', TableWarning)      # "never stalls" is the point
        return AirfoilTable([Polar.from_arrays(alpha_deg, cl, cd, (0.25 - x_ac) * cn, None,
                                               (-30, 30))])


def pitching(mean_deg, amplitude_deg, k, mach, cycles=3, per_cycle=400, mach_swing=0.0,
             phase=0.0):
    """Return samples (t, alpha, q, mach) of a sinusoidal pitch, optionally with varying Mach."""
    omega = 2 * k * mach * SOUND / CHORD
    t = np.arange(cycles * per_cycle + 1) * (2 * math.pi / omega / per_cycle)
    alpha = math.radians(mean_deg) + math.radians(amplitude_deg) * np.sin(omega * t + phase)
    machs = mach + mach_swing * np.sin(0.5 * omega * t)
    q = (math.radians(amplitude_deg) * omega * np.cos(omega * t + phase) * CHORD
         / (machs * SOUND))
    return t, alpha, q, (machs if mach_swing else mach)


def run_steps(model, alpha, q, mach):
    mach = np.broadcast_to(mach, alpha.shape)
    return np.array([model.step(a, b, m) for a, b, m in zip(alpha, q, mach)]).T


# --- closed forms ------------------------------------------------------------------------

@pytest.mark.parametrize('refined', (False, True), ids=('base', 'rate-delays'))
@pytest.mark.parametrize('swing', (0.0, 0.1), ids=('constant-mach', 'varying-mach'))
@pytest.mark.parametrize('initial', ('steady', 'rest'))
def test_linear_table_reproduces_the_attached_model(swing, initial, refined):
    table = linear_table()
    p = table.polars[0]
    params = AirfoilParams(chord=CHORD, speed_of_sound=SOUND, cn_alpha=p.cn_alpha,
                           x_ac=0.25 + p.k0)
    stall = StallParams(table, **({k: getattr(REFINED, k) for k in REFINEMENTS}
                                  if refined else {}))
    t, alpha, q, mach = pitching(10, 15, 0.1, 0.4, mach_swing=swing)
    attached = simulate(params, t, alpha, q, mach, initial)
    loads = simulate_stall(params, stall, t, alpha, q, mach, initial)
    steps = run_steps(StallModel(params, stall, t[1] - t[0], initial), alpha, q, mach)
    reference = run_steps(Model(params, t[1] - t[0], initial), alpha, q, mach)
    for name, a, b, c, d in zip(('cn', 'cm', 'cc', 'cd'), attached, loads, steps, reference):
        np.testing.assert_allclose(b, a, rtol=0, atol=1e-12, err_msg=name)
        np.testing.assert_allclose(c, d, rtol=0, atol=1e-12, err_msg=name)


def static_run(alpha_deg, semichords=600.0, mach=0.3, stall=STALL):
    """Hold alpha from rest long enough for every lag to settle; return loads, states."""
    w = 2 * mach * SOUND / CHORD
    t = np.linspace(0.0, semichords / w, 3001)
    return simulate_stall(PARAMS, stall, t, math.radians(alpha_deg), 0.0, mach, 'rest',
                          states=True)


def test_steady_onset_angle_is_where_the_potential_cn_reaches_cn1():
    # B-L compares C_N1 (a static, separated C_N) with C_N', the lagged *potential*
    # C_N: in steady flow onset is at C_N1 / C_N_alpha + alpha0, below static stall.
    p = NACA.polars[0]
    onset_deg = math.degrees(p.cn1 / p.cn_alpha + p.alpha0)
    assert 11.0 < onset_deg < 11.6
    assert not static_run(onset_deg - 0.05)[1]['stalled'][-1]
    assert static_run(onset_deg + 0.05)[1]['stalled'][-1]


@pytest.mark.parametrize('stall', (STALL, REFINED), ids=('base', 'rate-delays'))
@pytest.mark.parametrize('alpha_deg', (-8.0, 2.0, 6.0, 10.0, 11.0), ids=lambda a: f'{a}deg')
def test_held_angle_below_onset_returns_the_static_table(alpha_deg, stall):
    # (S20), (S21) act only with a pitch rate: held angles return the table with them too.
    p = NACA.polars[0]
    row = int(np.argmin(np.abs(np.degrees(p.alpha) - alpha_deg)))
    assert np.degrees(p.alpha[row]) == pytest.approx(alpha_deg, abs=1e-12)
    loads, states = static_run(alpha_deg, stall=stall)
    assert not states['stalled'][-1]
    assert loads.cn[-1] == pytest.approx(p.cn[row], abs=1e-9)
    assert loads.cm[-1] == pytest.approx(p.cm[row], abs=1e-9)
    assert states['f_lagged'][-1] == pytest.approx(p.f[row], abs=1e-9)
    assert states['f_moment'][-1] == pytest.approx(p.f[row], abs=1e-9)


@pytest.mark.parametrize('stall', (STALL, REFINED), ids=('base', 'rate-delays'))
@pytest.mark.parametrize('alpha_deg', (12.5, 13.25, 16.0, 19.0, 25.0),
                         ids=lambda a: f'{a}deg')
def test_held_angle_above_onset_settles_on_the_table_with_the_vortex_gone(alpha_deg, stall):
    # Above onset C_N' = C_N^P stays beyond C_N1 (stalled), tau_v grows past T_vl, so
    # the vortex stops being fed and decays: the model settles on the static table.
    p = NACA.polars[0]
    row = int(np.argmin(np.abs(np.degrees(p.alpha) - alpha_deg)))
    loads, states = static_run(alpha_deg, stall=stall)
    assert states['stalled'][-1] and states['tau_v'][-1] > STALL.t_vl
    assert abs(states['cn_vortex'][-1]) < 1e-12
    assert loads.cn[-1] == pytest.approx(p.cn[row], abs=1e-9)
    assert loads.cm[-1] == pytest.approx(p.cm[row], abs=1e-9)


def test_held_angle_beyond_the_table_holds_its_last_row():
    # Beyond +30 deg f, dC_N, dC_M keep their last values: C_N is the Kirchhoff form
    # with f(30 deg), not data (there is none).
    p = NACA.polars[0]
    loads, _ = static_run(35.0)
    alpha = math.radians(35.0)
    k_n = ((1 + math.sqrt(p.f[-1])) / 2) ** 2
    assert loads.cn[-1] == pytest.approx(p.cn_alpha * (alpha - p.alpha0) * k_n + p.dcn[-1],
                                         abs=1e-9)
    assert not NACA.covers(alpha) and NACA.covers(math.radians(29.0))


def test_moment_constant_shifts_change_only_the_unsteady_moment():
    # (S26): dK1, dK2 move C_M where f_m differs from the table's f at alpha_f (deep
    # stall), leave C_N, C_C, C_D alone, and vanish in steady flow (the held-angle tests
    # above run with them on).
    t, alpha, q, mach = pitching(12, 10, 0.1, 0.3)
    base = simulate_stall(PARAMS, STALL, t, alpha, q, mach)
    shifted = simulate_stall(PARAMS, replace(STALL, moment_k1_shift=0.05,
                                             moment_k2_shift=-0.04), t, alpha, q, mach)
    for name in ('cn', 'cc', 'cd'):
        np.testing.assert_array_equal(getattr(shifted, name), getattr(base, name))
    assert np.max(np.abs(shifted.cm - base.cm)) > 0.005


# --- stepper and vectorized solution agree -------------------------------------------------

@pytest.mark.parametrize('stall', (STALL, REFINED), ids=('base', 'rate-delays'))
@pytest.mark.parametrize('swing', (0.0, 0.04), ids=('constant-mach', 'varying-mach'))
@pytest.mark.parametrize('initial', ('steady', 'rest'))
def test_stepper_equals_simulate_stall_through_deep_stall(swing, initial, stall):
    t, alpha, q, mach = pitching(12, 10, 0.1, 0.3, mach_swing=swing)
    loads, states = simulate_stall(PARAMS, stall, t, alpha, q, mach, initial, states=True)
    model = StallModel(PARAMS, stall, t[1] - t[0], initial)
    steps = run_steps(model, alpha, q, mach)
    assert states['stalled'].any() and states['cn_vortex'].max() > 0.1
    for name, a, b in zip(('cn', 'cm', 'cc', 'cd'), loads, steps):
        np.testing.assert_allclose(b, a, rtol=0, atol=1e-9, err_msg=name)
    final = model.state
    assert final.f_lagged == pytest.approx(states['f_lagged'][-1], abs=1e-12)
    assert final.f_moment == pytest.approx(states['f_moment'][-1], abs=1e-12)
    assert np.ptp(states['f_moment'] - states['f_lagged']) > 0.1     # f_m is its own lag
    assert final.tau_v == pytest.approx(states['tau_v'][-1], abs=1e-9)


@pytest.mark.parametrize('q', (1e-7, 0.02), ids=('quasi-static', 'beyond-saturation'))
def test_hysteresis_delays_act_at_any_pitch_rate_and_not_at_a_held_angle(q):
    # (S30): on the upstroke f' is the table's f at alpha_f moved toward alpha0 by the (S20)
    # delay times min(|r| / r0, 1) plus the rate-independent one, and the onset margin (S21)
    # is C_N_alpha times both; the downstroke (after a stall: memory 1) has (S20)'s delay
    # alone; at q = 0 f' is the table's f at alpha_f and there is no margin.
    p = NACA.at_mach(0.3)
    alpha, alpha_f = math.radians(15.0), math.radians(14.0)
    saturated = min(abs(q) / 2 / REFINED.rate_saturation, 1.0)
    onset = math.radians(REFINED.onset_delay_deg * saturated + REFINED.hysteresis_onset_deg)
    reattach = math.radians(REFINED.reattach_delay_deg * saturated)
    f = p.separation
    up = stall_module._separation_input_float(REFINED, p, alpha_f, alpha, q, 0.0)[0]
    down = stall_module._separation_input_float(REFINED, p, alpha_f, alpha, -q, 1.0)[0]
    held = stall_module._separation_input_float(REFINED, p, alpha_f, alpha, 0.0, 1.0)[0]
    assert up == pytest.approx(f(alpha_f - onset), abs=1e-12)
    assert down == pytest.approx(f(alpha_f + reattach), abs=1e-12)
    assert held == pytest.approx(f(alpha_f), abs=1e-12)
    assert up > f(alpha_f) + 0.05                                      # the delay acts
    assert q < 0.01 or down < f(alpha_f) - 0.05
    margin = stall_module._onset_margin_float(REFINED, p, alpha, q)
    assert margin == pytest.approx(p.cn_alpha * onset, abs=1e-12)
    assert stall_module._onset_margin_float(REFINED, p, alpha, 0.0) == 0.0
    arrays = stall_module._separation_input(REFINED, NACA, np.array([alpha_f] * 3),
                                            np.array([alpha] * 3), np.array([q, -q, 0.0]),
                                            p.alpha0, 0.3, np.array([0.0, 1.0, 1.0]))[0]
    np.testing.assert_allclose(arrays, [up, down, held], rtol=0, atol=1e-12)


def test_reattachment_delay_waits_for_a_stall_with_the_gate():
    # (S29), g = 1: below onset (5 +- 5 deg, never stalled) the downstroke's f' is the table's
    # f at alpha_f (no reattachment delay); through deep stall the memory is set at onset,
    # held down the downstroke, reset on the next upstroke once unstalled.
    p = NACA.polars[0]
    for mean, amplitude in ((5.0, 5.0), (12.0, 10.0)):
        t, alpha, q, mach = pitching(mean, amplitude, 0.1, 0.3, cycles=2)
        model = StallModel(PARAMS, REFINED, t[1] - t[0])
        memory, delayed = [], []
        for a, b in zip(alpha, q):
            model.step(a, b, mach)
            state = model.state
            memory.append(state.stall_memory)
            alpha_f = state.cn_prime / p.cn_alpha + p.alpha0
            if b < -0.004:                                  # moving toward alpha0, r > 0.002
                delayed.append(float(np.interp(alpha_f, p.alpha, p.f)) - model._drives[1])
        memory = np.array(memory)
        if mean == 5.0:
            assert not memory.any() and max(np.abs(delayed)) < 1e-12
        else:
            stalled = simulate_stall(PARAMS, REFINED, t, alpha, q, mach, states=True)[1][
                'stalled']
            onsets = np.nonzero(np.diff(stalled.astype(int)) == 1)[0] + 1
            assert onsets.size == 2 and np.all(memory[onsets] == 1.0)
            assert np.all(memory[stalled] == 1.0) and 0.0 in memory[~stalled]
            assert max(delayed) > 0.05                      # the delay acts after the stall
            down = (q < 0) & (t > t[onsets[0]])
            assert np.all(memory[down & (t < t[onsets[1]])] == 1.0)
    off = replace(REFINED, reattach_gate=0.0)
    t, alpha, q, mach = pitching(5, 5, 0.1, 0.3)
    assert np.max(np.abs(simulate_stall(PARAMS, off, t, alpha, q, mach).cn
                         - simulate_stall(PARAMS, REFINED, t, alpha, q, mach).cn)) > 0.005


@pytest.mark.parametrize('phase, onsets', ((-math.pi / 2, 5), (0.0, 4)),
                         ids=('from-2deg', 'from-12deg-already-stalled'))
def test_one_stall_onset_per_deep_stall_cycle(phase, onsets):
    # Starting at 12 deg the model starts stalled (steady C_N' beyond C_N1): no onset.
    t, alpha, q, mach = pitching(12, 10, 0.1, 0.3, cycles=5, phase=phase)
    model = StallModel(PARAMS, STALL, t[1] - t[0])
    run_steps(model, alpha, q, mach)
    assert model.onsets == onsets


@pytest.mark.parametrize('stall', (STALL, REFINED), ids=('base', 'rate-delays'))
def test_state_round_trip_continues_identically(stall):
    t, alpha, q, mach = pitching(12, 10, 0.1, 0.3, cycles=1)
    first = StallModel(PARAMS, stall, t[1] - t[0])
    run_steps(first, alpha[:250], q[:250], mach)
    second = StallModel(PARAMS, stall, t[1] - t[0])
    second.state = first.state
    a = run_steps(first, alpha[250:], q[250:], mach)
    b = run_steps(second, alpha[250:], q[250:], mach)
    np.testing.assert_array_equal(a, b)


# --- time-constant switching (OpenFAST UAMod 1, UA_UpdateDiscOtherState) -------------------

T_VL = STALL.t_vl
# (q (alpha - alpha0), f' < f'' (TESF), LESF, f'', tau_v) -> (T_f / T_f0, T_v / T_v0):
# OpenFAST's T_f = T_f0 / sigma1 and T_v = T_v0 / sigma3 for the same flags.
SWITCH_CASES = {
    'separating-toward-alpha0': ((-1.0, True, False, 0.9, 0.0), (1 / 2, 1 / 4)),
    'separating-attached-away': ((1.0, True, False, 0.9, 0.0), (1.0, 1.0)),
    'separating-stalled-low-f': ((1.0, True, True, 0.6, 0.5 * T_VL), (1 / 2, 1.0)),
    'separating-stalled-high-f': ((1.0, True, True, 0.8, 0.5 * T_VL), (1 / 1.75, 1.0)),
    'reattaching-attached': ((0.0, False, False, 0.5, 0.0), (2.0, 1.0)),
    'reattaching-vortex-on-chord': ((-1.0, False, True, 0.5, 0.5 * T_VL), (4.0, 1 / 2)),
    'reattaching-moving-away': ((1.0, False, True, 0.5, 0.5 * T_VL), (1 / 0.75, 1.0)),
    'reattaching-vortex-shed': ((-1.0, False, True, 0.2, 1.5 * T_VL), (1.0, 1 / 4)),
    'separating-vortex-shed': ((1.0, True, True, 0.2, 1.5 * T_VL), (1 / 2, 1 / 3)),
    'stalled-long-after-shedding': ((1.0, False, True, 0.1, 3 * T_VL), (1 / 0.75, 1.0)),
}


@pytest.mark.parametrize('case', SWITCH_CASES, ids=list(SWITCH_CASES))
def test_time_constant_factors_are_openfasts(case):
    (kafactor, separating, stalled, f_lagged, tau_v), expected = SWITCH_CASES[case]
    factors = _time_factors(kafactor, separating, stalled, f_lagged, tau_v, T_VL, _FLOAT_OPS)
    assert factors == pytest.approx(expected, abs=1e-15)
    arrays = _time_factors(np.array([kafactor]), np.array([separating]), np.array([stalled]),
                           np.array([f_lagged]), np.array([tau_v]), T_VL, _ARRAY_OPS)
    assert [float(a[0]) for a in arrays] == pytest.approx(expected, abs=1e-15)
    # the stepper's branches give the same factors
    assert _time_factors_float(kafactor, separating, stalled, f_lagged, tau_v,
                               T_VL) == pytest.approx(expected, abs=1e-15)


# --- the moment's separation point f_m (S19, Leishman & Crouse 1989) ----------------------

@pytest.mark.parametrize('separating, factor_f, expected', [
    (True, 0.5, 0.5), (True, 1 / 1.75, 1 / 1.75), (False, 2.0, 0.2), (False, 4.0, 0.2),
], ids=('separating-fast', 'separating-stalled', 'reattaching', 'reattaching-vortex'))
def test_moment_time_constant_is_t_f_over_5_while_f_reattaches(separating, factor_f, expected):
    # [LC] (sigmaf.m): sigma_fM = sigma_fN while f'' separates, 5 while it reattaches.
    assert T_M_REATTACHING_FACTOR == 0.2
    assert float(_moment_factor(separating, factor_f)) == pytest.approx(expected, abs=1e-15)


def settle_then_drop(stall, high_deg=20.0, low_deg=4.0, semichords=(300.0, 12.0)):
    """Hold high_deg, then low_deg (q = 0: no reattachment delay); return the f histories."""
    w = 2 * 0.3 * SOUND / CHORD
    model = StallModel(PARAMS, stall, 0.05 / w, 'rest')
    for _ in range(int(semichords[0] / 0.05)):
        model.step(math.radians(high_deg), 0.0, 0.3)
    held = model.state
    history = []
    for _ in range(int(semichords[1] / 0.05)):
        model.step(math.radians(low_deg), 0.0, 0.3)
        history.append((model.state.f_lagged, model.state.f_moment))
    return held, np.array(history)


def test_moment_reattaches_faster_than_the_lift():
    # Both follow the same f' after a drop from 20 deg to 4 deg (held: q = 0, so no
    # delay); f_m with T_f / 5, f'' with T_f / sigma1 (>= T_f while reattaching).
    held, history = settle_then_drop(STALL)
    assert held.f_lagged == pytest.approx(held.f_moment, abs=1e-12)
    assert held.f_lagged < 0.1
    assert np.all(history[:, 1] >= history[:, 0] - 1e-12)
    first = int(np.argmax(history[:, 1] > 0.99))
    assert 0 < first and history[first, 0] < 0.9     # f_m is back while f'' is not


def test_moment_reattachment_is_delayed_while_pitching_down():
    # Toward alpha0 f_m's input is the table's f at alpha + delta_alpha1 (1 - f'')^(1/4)
    # ([LC]); away from alpha0 (or with delta_alpha1 = 0) it is f' = f(alpha_f).
    p = NACA.polars[0]
    model = StallModel(PARAMS, STALL, 1e-4)
    model.step(math.radians(18.0), 0.0, 0.3)
    for alpha_deg, q, delayed in ((17.0, -0.01, True), (16.0, 0.01, False)):
        model.step(math.radians(alpha_deg), q, 0.3)
        f_lagged = model.state.f_lagged
        f_static = model._drives[1]
        shift = math.radians(STALL.delta_alpha1_deg) * (1.0 - f_lagged) ** 0.25
        angle = math.radians(alpha_deg) + (shift if delayed else 0.0)
        expected = float(np.interp(angle, p.alpha, p.f)) if delayed else f_static
        assert model._drives[3] == pytest.approx(expected, abs=1e-12)
    assert STALL.delta_alpha1_deg == 2.1     # [LC], NACA 0012, M 0.3
    t, alpha, q, mach = pitching(12, 10, 0.1, 0.3)
    without = simulate_stall(PARAMS, StallParams(NACA, delta_alpha1_deg=0.0), t, alpha, q,
                             mach, states=True)[1]['f_moment']
    with_delay = simulate_stall(PARAMS, STALL, t, alpha, q, mach, states=True)[1]['f_moment']
    assert np.all(with_delay <= without + 1e-12) and np.max(without - with_delay) > 0.1


def test_vortex_lift_follows_the_increments_of_the_lost_lift_after_onset():
    # [LB eq. 26], [OF Eqn 1.47]: C_N^v is fed by the *increments* of C_V = C_N^C (1 - K_N),
    # so over the first semichord after onset it holds most of the C_V gained (between no
    # decay and a decay at the fastest T_v / 4 ... T_v), where a lag of C_V would hold
    # about 1 / (2 T_v) of it.
    alpha_deg = 25.0
    w = 2 * 0.3 * SOUND / CHORD
    model = StallModel(PARAMS, STALL, 0.01 / w, 'rest')
    model.step(math.radians(alpha_deg), 0.0, 0.3)
    while not model.stalled:
        c_v_before = model._drives[2]
        model.step(math.radians(alpha_deg), 0.0, 0.3)
    while model.state.tau_v < 1.0:
        model.step(math.radians(alpha_deg), 0.0, 0.3)
    gained = model._drives[2] - c_v_before
    assert gained > 0.03
    assert math.exp(-1.0 / (STALL.t_v / 4)) * gained < model.state.cn_vortex <= gained


# --- convergence order against solve_ivp -------------------------------------------------

RAMP_S, RAMP_FROM, RAMP_TO = 0.05, math.radians(4.0), math.radians(10.5)


def ramp_inputs(t, swing):
    """Return a smooth upward ramp below onset (no switch of any time constant) and its Mach."""
    x = np.pi * np.asarray(t) / RAMP_S
    alpha = RAMP_FROM + (RAMP_TO - RAMP_FROM) * (1 - np.cos(x)) / 2
    alpha_dot = (RAMP_TO - RAMP_FROM) * np.sin(x) / 2 * np.pi / RAMP_S
    mach = 0.3 + swing * np.sin(x)
    return alpha, alpha_dot * CHORD / (mach * SOUND), mach


def stall_rhs(time_s, y, swing):
    # The state equations (S4), (S6), (S10) and the attached lags, written from
    # doc/dynamic_stall.md independently of the stepper; f' from the same table.
    alpha, q, mach = (float(v) for v in ramp_inputs(time_s, swing))
    p = PARAMS
    polar = NACA.at_mach(mach)
    lam = np.array(decay_rates(p, mach))
    v = np.array([alpha + q / 2, alpha + q / 2, alpha, q, alpha, alpha, q, q])
    z = y[:8]
    w = 2 * mach * SOUND / CHORD
    cn_p = (polar.cn_alpha * (p.a1 * z[0] + p.a2 * z[1] - polar.alpha0)
            + 4 / mach * (alpha - z[2]) + (q - z[3]) / mach)
    f_static = polar.static(y[8] / polar.cn_alpha + polar.alpha0)[0]
    # (S19) pitching up, f_m follows f' with the T_f of f'' while both separate
    return np.concatenate([lam * (z - v), [w / STALL.t_p * (cn_p - y[8]),
                                           w / STALL.t_f * (f_static - y[9]),
                                           -w / STALL.t_v * y[10],
                                           w / STALL.t_f * (f_static - y[11])]])


def state_vector(state):
    return np.array(state.z + (state.cn_prime, state.f_lagged, state.cn_vortex,
                               state.f_moment))


@pytest.mark.parametrize('swing', (0.0, 0.03), ids=('constant-mach', 'varying-mach'))
def test_step_is_second_order_against_solve_ivp(swing):
    errors = []
    reference = None
    for n in (25, 50, 100, 200):
        t = np.linspace(0.0, RAMP_S, n + 1)
        alpha, q, mach = ramp_inputs(t, swing)
        model = StallModel(PARAMS, STALL, RAMP_S / n)
        model.step(alpha[0], q[0], mach[0])
        if reference is None:
            y0 = state_vector(model.state)
            reference = solve_ivp(stall_rhs, (0.0, RAMP_S), y0, args=(swing,),
                                  method='DOP853', rtol=1e-12, atol=1e-14).y[:, -1]
        for a, b, m in zip(alpha[1:], q[1:], mach[1:]):
            model.step(a, b, m)
            assert not model.stalled
        assert 0.85 < model.state.f_lagged < 0.99          # separation is being modelled
        errors.append(float(np.max(np.abs(state_vector(model.state) - reference))))
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert errors[-1] < 1e-5
    assert np.all((orders > 1.8) & (orders < 2.3)), (errors, orders)


# --- bad input ---------------------------------------------------------------------------

def test_mach_outside_the_table_is_rejected_and_the_state_kept():
    model = StallModel(PARAMS, STALL, 1e-3)
    model.step(0.1, 0.0, 0.3)
    before = model.state
    with pytest.raises(ModelInputError, match=r'mach = 0\.5 is outside the airfoil '
                                              r"table's Mach range \[0\.25, 0\.35\]"):
        model.step(0.1, 0.0, 0.5)
    with pytest.raises(ModelInputError, match=r'alpha = nan is not finite'):
        model.step(float('nan'), 0.0, 0.3)
    assert model.state == before
    t = np.linspace(0, 0.1, 11)
    with pytest.raises(ModelInputError, match=r'mach = 0\.2 is outside the airfoil'):
        simulate_stall(PARAMS, STALL, t, 0.1, 0.0, 0.2)


@pytest.mark.parametrize('changes, message', [
    ({'t_p': -1.0}, r't_p = -1\.0 must be a finite number > 0'),
    ({'t_vl': float('nan')}, r't_vl = nan must be a finite number > 0'),
    ({'t_f': 'three'}, r"t_f = 'three': expected a number"),
    ({'delta_alpha1_deg': -1.0}, r'delta_alpha1_deg = -1\.0 must be a finite number >= 0'),
    ({'reattach_delay_deg': -0.5}, r'reattach_delay_deg = -0\.5 must be a finite number >= 0'),
    ({'rate_saturation': 0.0}, r'rate_saturation = 0\.0 must be a finite number > 0'),
    ({'moment_k1_shift': float('inf')}, r'moment_k1_shift = inf must be a finite number'),
    ({'reattach_gate': 2.0}, r'reattach_gate = 2\.0 must lie in \[0, 1\]'),
    ({'reattach_gate': -0.5}, r'reattach_gate = -0\.5 must be a finite number >= 0'),
], ids=('negative', 'nan', 'text', 'negative-delay', 'negative-rate-delay', 'zero-saturation',
        'infinite-shift', 'gate-above-1', 'negative-gate'))
def test_bad_stall_parameters_are_rejected(changes, message):
    with pytest.raises(ParameterError, match=message):
        StallParams(NACA, **changes)


def test_stall_params_round_trip_exactly_and_older_logs_get_the_older_model():
    values = REFINED.to_dict()
    assert set(values) == set(CONSTANT_NAMES) | {'table'}
    again = StallParams.from_dict(values)
    assert again.constants() == REFINED.constants()
    assert again.table.to_dict() == REFINED.table.to_dict()
    older = {k: v for k, v in STALL.to_dict().items() if k not in REFINEMENTS}
    before = StallParams.from_dict(older)
    assert before.rate_delays is None                                  # the model before
    assert (before.moment_k1_shift, before.moment_k2_shift) == (0.0, 0.0)
    assert before.reattach_gate == 0.0                                 # (S29) off


REMOVED = {'cn1_shift': 0.2, 'onset_rate_saturation': 0.006, 'onset_release': 0.5,
           'chord_offset': 0.2, 'onset_deceleration': 800.0, 'onset_break': 0.2}


def test_older_logs_naming_removed_refinements_at_zero_load_and_others_are_refused():
    # A log written before (S22)-(S25), (S27), (S28) were removed names them all at 0:
    # it loads and runs the same model; a nonzero one ran a model this code no longer has.
    older = dict(REFINED.to_dict(), **dict.fromkeys(REMOVED, 0.0))
    assert StallParams.from_dict(older).constants() == REFINED.constants()
    for name, value in REMOVED.items():
        with pytest.raises(ParameterError, match=rf'^{name} = {value}: this refinement was '
                                                 r'removed \(measured, not kept: '
                                                 r'doc/dynamic_stall\.md\)$'):
            StallParams.from_dict(dict(older, **{name: value}))


@pytest.mark.parametrize('name', sorted(REMOVED))
def test_table_files_naming_removed_refinements_at_zero_load_and_others_are_refused(
        tmp_path, name):
    # Table files written before the removal name them at 0 (the shipped table did until
    # its (S29) calibration); the shipped table's polars with such a stall_constants.
    shipped = stall_cases.data_path('airfoils', 'naca0012.yaml', kind='config')
    text = shipped.read_text().split('# --- written by airfoil-ros calibrate')[0]
    off = tmp_path / 'off.yaml'
    off.write_text(text + f'stall_constants: {{t_p: 2.5, {name}: 0}}\n')
    assert load_stall_params(str(off)).constants() == StallParams(NACA, t_p=2.5).constants()
    on = tmp_path / 'on.yaml'
    on.write_text(text + f'stall_constants: {{t_p: 2.5, {name}: {REMOVED[name]}}}\n')
    with pytest.raises(ParameterError, match=rf'on\.yaml: stall_constants: {name} = '
                                             rf'{REMOVED[name]}: this refinement was removed'):
        load_stall_params(str(on))


def test_table_file_stall_constants_are_loaded(tmp_path):
    text = stall_cases.data_path('airfoils', 'naca0012.yaml', kind='config').read_text()
    path = tmp_path / 'fitted.yaml'
    path.write_text(text + '\nstall_constants:\n  t_p: 2.5\n  onset_delay_deg: 1.25\n')
    stall = load_stall_params(str(path))
    assert (stall.t_p, stall.onset_delay_deg) == (2.5, 1.25)
    bad = tmp_path / 'bad.yaml'
    bad.write_text(text + '\nstall_constants:\n  t_q: 2.5\n')
    with pytest.raises(ParameterError, match=r'bad\.yaml: stall_constants has unknown '
                                             r'names t_q'):
        load_stall_params(str(bad))


def test_simulate_stall_docstring_example_runs():
    # pytest.ini does not collect doctests: run the module's examples here.
    failures, tried = doctest.testmod(stall_module, raise_on_error=False)
    assert tried >= 3 and failures == 0


def test_bad_state_is_rejected():
    model = StallModel(PARAMS, STALL, 1e-3)
    model.step(0.1, 0.0, 0.3)
    with pytest.raises(ModelInputError, match=r'f_lagged = 1\.5 must lie in \[0, 1\]'):
        model.state = model.state._replace(f_lagged=1.5)
    with pytest.raises(ModelInputError, match=r'f_moment = -0\.1 must lie in \[0, 1\]'):
        model.state = model.state._replace(f_moment=-0.1)
    with pytest.raises(ModelInputError, match=r'stall_memory = 0\.5 must be 0 or 1'):
        model.state = model.state._replace(stall_memory=0.5)


# --- the NASA frames (McAlister et al. 1982) ---------------------------------------------

def frame_errors(name):
    frame = stall_cases.Frame.load(name)
    phase, _, curves = stall_cases.run_models(frame, stall=STALL)
    return stall_cases.errors(frame, phase, curves)


def test_attached_model_errors_match_the_issue_table():
    # Issue 9's table for the attached model (C_N_alpha = 2 pi / beta): the comparison
    # machinery reproduces it to its printed digits.
    for name, cl, cm in (('10221', 0.024, 0.008), ('7021', 0.18, 0.040),
                         ('10022', 0.89, 0.124)):
        table = frame_errors(name)
        assert table['attached', 'cl'] == pytest.approx(cl, abs=0.006), name
        assert table['attached', 'cm'] == pytest.approx(cm, abs=0.0006), name


@pytest.mark.parametrize('name', ('7021', '10022'))
def test_stall_model_improves_on_the_attached_model_in_stall(name):
    table = frame_errors(name)
    assert table['stall', 'cl'] < 0.75 * table['attached', 'cl']
    assert table['stall', 'cd'] < table['attached', 'cd']


def test_stall_model_moment_in_deep_stall_improves_by_a_third():
    table = frame_errors('10022')
    assert table['stall', 'cm'] < 0.67 * table['attached', 'cm']


@pytest.mark.parametrize('name, coefficient, measured', [
    ('10022', 'cl', 0.169), ('10022', 'cm', 0.042), ('7021', 'cl', 0.117),
    ('7021', 'cm', 0.044), ('10221', 'cl', 0.0336), ('10221', 'cm', 0.0088),
], ids=('10022-cl', '10022-cm', '7021-cl', '7021-cm', '10221-cl', '10221-cm'))
def test_stall_model_errors_stay_at_their_documented_figures(name, coefficient, measured):
    # doc/dynamic_stall.md's table ("after"): a regression guard, 5 % above the figure.
    assert frame_errors(name)['stall', coefficient] < 1.05 * measured


@pytest.mark.xfail(strict=True, reason='issue 9 targets not reached (doc/dynamic_stall.md)')
@pytest.mark.parametrize('name', stall_cases.FRAMES)
def test_issue_targets(name):
    checks = stall_cases.target_checks(name, frame_errors(name))
    assert all(passed for *_, passed in checks), checks
