# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The paper's validation cases (doc/model.md, Validation cases): inputs, references, checks.

Each case runs the model at a node's rate (``simulate``, which equals the node's
stepper) and checks the result against a closed form or the behaviour the
paper states; ``write_case_bag`` stores it exactly as ``airloads_node`` logs a run.
"""

from dataclasses import dataclass, field
import math
from typing import List

from airfoil_ros.model import (
    AirfoilParams, frequency_response, indicial_response, simulate,
)
from airfoil_ros.motion import (
    omega_from_reduced_frequency, PitchOscillation, PlungeOscillation, Ramp, RotorSection,
)
import numpy as np

RATE_HZ = 1000.0
CHORD, SPEED_OF_SOUND = 0.3, 340.3


@dataclass
class Check:
    """One pass/fail criterion with the value it measured."""

    description: str
    value: float
    criterion: str
    passed: bool


class Checked:
    """Pass/fail checks recorded on a case (its dataclass holds ``checks``)."""

    def check(self, description, value, low=-math.inf, high=math.inf):
        """Record ``low <= value <= high``."""
        bounds = (f'>= {low:g}' if high == math.inf else f'<= {high:g}' if low == -math.inf
                  else f'in [{low:g}, {high:g}]')
        self.checks.append(Check(description, float(value), bounds, bool(low <= value <= high)))

    @property
    def passed(self):
        """Whether every check passed."""
        return all(check.passed for check in self.checks)


@dataclass
class Case(Checked):
    """A forcing, its model response and the checks on it."""

    name: str
    title: str
    params: AirfoilParams
    t: np.ndarray
    alpha: np.ndarray
    q: np.ndarray
    mach: np.ndarray
    initial: str = 'steady'
    checks: List[Check] = field(default_factory=list)

    def __post_init__(self):
        self.loads = simulate(self.params, self.t, self.alpha, self.q, self.mach, self.initial)


def _params(**changes):
    return AirfoilParams(chord=CHORD, speed_of_sound=SPEED_OF_SOUND, mach_min=0.05,
                         mach_max=0.95, **changes)


def _times(duration_s, rate_hz=RATE_HZ):
    return np.arange(int(round(duration_s * rate_hz)) + 1) / rate_hz


def _first_harmonic(t, y, omega):
    basis = np.column_stack([np.sin(omega * t), np.cos(omega * t), np.ones_like(t)])
    (s, c, _), *_ = np.linalg.lstsq(basis, y, rcond=None)
    return s + 1j * c            # y = Im(H e^{i omega t}) for a sin forcing of unit amplitude


def _last_cycles(case, omega, cycles):
    period = 2 * math.pi / omega
    return case.t >= case.t[-1] - cycles * period + 0.5 / RATE_HZ


def fig2_indicial(mach):
    """Fig. 2: step in alpha from rest; piston-theory start, 2 pi/beta end, closed form."""
    params = _params()
    rate = 200_000.0                         # resolve the ~0.1 ms noncirculatory decay
    t = _times(0.02, rate)
    alpha_step = math.radians(1.0)
    case = Case(f'fig2_step_M{mach}', f'Fig. 2: indicial C_N, step in alpha, M = {mach}',
                params, t, np.full_like(t, alpha_step), np.zeros_like(t),
                np.full_like(t, mach), initial='rest')
    s = 2 * mach * SPEED_OF_SOUND / CHORD * t
    cn, _ = indicial_response(params, mach, s)
    case.check('C_N(0+) / (4 alpha / M) - 1', case.loads.cn[0] / (4 * alpha_step / mach) - 1,
               -1e-12, 1e-12)
    case.check('max |marched - closed form| / alpha', np.max(np.abs(case.loads.cn / alpha_step
                                                                    - cn)), high=1e-9)
    far, _ = indicial_response(params, mach, np.array([1e4]))
    case.check('C_N(S = 1e4) / (2 pi / beta) - 1', far[0] / params.lift_slope(mach) - 1,
               -1e-9, 1e-9)
    return case


def figs5_6_pitch(mach, k):
    """Figs. 5-6: harmonic pitch; time-marched first harmonic against the closed form."""
    params = _params()
    omega = omega_from_reduced_frequency(k, mach, CHORD, SPEED_OF_SOUND)
    rate = 100 * omega / (2 * math.pi)       # 100 samples a cycle
    amplitude = math.radians(1.0)
    t = _times(10 * 2 * math.pi / omega, rate)
    motion = PitchOscillation(mach, 0.0, amplitude, omega, CHORD, SPEED_OF_SOUND)
    alpha, q, machs = motion(t)
    case = Case(f'fig5_6_pitch_M{mach}_k{k}', f'Figs. 5-6: pitch, M = {mach}, k = {k}',
                params, t, alpha, q, machs)
    window = t >= t[-1] - 4 * 2 * math.pi / omega + 0.5 / rate
    marched = _first_harmonic(t[window], case.loads.cn[window], omega) / amplitude
    closed, _ = frequency_response(params, mach, k, 'pitch')
    case.check('C_N amplitude / closed form - 1', abs(marched) / abs(closed) - 1, -6e-4, 6e-4)
    case.check('C_N phase - closed form [deg]', math.degrees(np.angle(marched / closed)),
               -0.05, 0.05)
    case.check('C_N phase [deg] (negative: lag)', math.degrees(np.angle(closed)), high=0.0)
    return case


def fig7_plunge():
    """Fig. 7: plunge at M = 0.2, k = 0.125: C_N lags the effective angle by ~10 deg."""
    mach, k = 0.2, 0.125
    params = _params(x_ac=0.22)
    omega = omega_from_reduced_frequency(k, mach, CHORD, SPEED_OF_SOUND)
    amplitude = math.radians(2.0)
    t = _times(8 * 2 * math.pi / omega)
    alpha, q, machs = PlungeOscillation(mach, 0.0, amplitude, omega)(t)
    case = Case('fig7_plunge', 'Fig. 7: plunge, M = 0.2, k = 0.125, x_ac = 0.22', params, t,
                alpha, q, machs)
    window = _last_cycles(case, omega, 4)
    lag = -math.degrees(np.angle(_first_harmonic(t[window], case.loads.cn[window], omega)))
    case.check('C_N lag behind the effective angle [deg]', lag, 10.0, 12.0)
    case.check('C_N lag behind plunge displacement [deg] (paper ~100)', lag + 90.0, 95.0, 105.0)
    return case


def fig8_pitch_third_harmonic():
    """Fig. 8: pitch at M = 0.4, k = 0.075 with a small third harmonic: superposition."""
    mach, k = 0.4, 0.075
    params = _params()
    omega = omega_from_reduced_frequency(k, mach, CHORD, SPEED_OF_SOUND)
    mean, first, third = math.radians(5.0), math.radians(5.0), math.radians(0.5)
    motion = PitchOscillation(mach, mean, first, omega, CHORD, SPEED_OF_SOUND,
                              harmonics=((3, third, 0.0),))
    t = _times(6 * 2 * math.pi / omega)
    alpha, q, machs = motion(t)
    case = Case('fig8_pitch', 'Fig. 8: pitch 5 +- 5 deg with a 0.5 deg third harmonic, '
                'M = 0.4, k = 0.075', params, t, alpha, q, machs)
    window = _last_cycles(case, omega, 2)
    # Linear model: the steady response is mean + first + third harmonic responses.
    expected = {}
    for index, name in enumerate(('cn', 'cm')):
        h1 = frequency_response(params, mach, k, 'pitch')[index]
        h3 = frequency_response(params, mach, 3 * k, 'pitch')[index]
        steady = params.lift_slope(mach) * mean if name == 'cn' else 0.0
        wt = omega * t[window]
        expected[name] = (steady + first * np.imag(h1 * np.exp(1j * wt))
                          + third * np.imag(h3 * np.exp(3j * wt)))
    for name in ('cn', 'cm'):
        marched = getattr(case.loads, name)[window]
        scale = np.max(np.abs(expected[name]))
        case.check(f'max |{name} - closed form superposition| / max |{name}|',
                   np.max(np.abs(marched - expected[name])) / scale, high=2e-2)
    loads = case.loads
    case.check('min C_C (leading-edge suction, >= 0)', np.min(loads.cc), low=0.0)
    case.check('max |C_D - (C_N sin a - C_C cos a)|', np.max(np.abs(
        loads.cd - (loads.cn * np.sin(alpha) - loads.cc * np.cos(alpha)))), high=1e-15)
    return case


def fig9_ramps():
    """Fig. 9: constant-rate ramps from 0 deg at M = 0.2: lag, nose-down C_M, drag grow."""
    mach = 0.2
    params = _params()
    velocity = mach * SPEED_OF_SOUND
    rates = (0.005, 0.01, 0.02)                   # alpha_dot c / (2 V)
    at_10 = []
    cases = []
    for rate in rates:
        alpha_dot = rate * 2 * velocity / CHORD
        motion = Ramp(mach, 0.0, math.radians(15.0), alpha_dot, 0.01, CHORD, SPEED_OF_SOUND)
        t = _times(0.01 + math.radians(15.0) / alpha_dot + 0.005)
        alpha, q, machs = motion(t)
        case = Case(f'fig9_ramp_{rate}', f'Fig. 9: ramp alpha_dot c/2V = {rate}, M = 0.2',
                    params, t, alpha, q, machs)
        index = int(np.searchsorted(alpha, math.radians(10.0)))
        at_10.append((case.loads.cn[index], case.loads.cm[index], case.loads.cd[index]))
        cases.append(case)
    cn, cm, cd = np.array(at_10).T
    summary = cases[-1]
    summary.check('C_N at 10 deg, fastest minus slowest ramp (lag grows)', cn[-1] - cn[0],
                  high=0.0)
    summary.check('C_M at 10 deg, fastest minus slowest (more nose-down)', cm[-1] - cm[0],
                  high=0.0)
    summary.check('C_D at 10 deg, fastest minus slowest (drag grows)', cd[-1] - cd[0],
                  low=0.0)
    summary.check('C_N at 10 deg strictly ordered by rate (1 = yes)',
                  float(np.all(np.diff(cn) < 0)), 1.0, 1.0)
    return cases


def fig10_fast_ramp():
    """Fig. 10: 6 to 19 deg in 0.63 chord lengths of travel at M = 0.147."""
    mach = 0.147
    params = _params()
    velocity = mach * SPEED_OF_SOUND
    duration = 0.63 * CHORD / velocity
    alpha_dot = math.radians(13.0) / duration
    rate = 200_000.0
    motion = Ramp(mach, math.radians(6.0), math.radians(19.0), alpha_dot, 1e-3, CHORD,
                  SPEED_OF_SOUND)
    t = _times(1e-3 + 4 * duration, rate)
    alpha, q, machs = motion(t)
    case = Case('fig10_fast_ramp', 'Fig. 10: ramp 6 to 19 deg in 0.63 chords, M = 0.147',
                params, t, alpha, q, machs)
    quasi_steady = params.lift_slope(mach) * alpha
    start = (t > 1e-3) & (t < 1e-3 + 0.1 * duration)
    case.check('peak C_N / quasi-steady C_N in the first 10 % of the ramp',
               np.max(case.loads.cn[start] / quasi_steady[start]), low=1.5)
    case.check('min C_M in the first 10 % of the ramp (nose-down transient)',
               np.min(case.loads.cm[start]), high=-0.1)
    # After the ramp the noncirculatory loads are gone within a few T_I, while the
    # circulatory lift is still building up (about 4 semichords travelled).
    late = t > 1e-3 + 3 * duration
    case.check('C_N / quasi-steady after 3 ramp times (circulatory build-up)',
               np.mean(case.loads.cn[late] / quasi_steady[late]), 0.7, 1.0)
    case.check('max |C_M| after 3 ramp times / peak |C_M| (the transient has decayed)',
               np.max(np.abs(case.loads.cm[late])) / np.max(np.abs(case.loads.cm[start])),
               high=0.05)
    return case


def rotor_case(duration_s=1.0):
    """Build a rotor section at 5 rev/s: M = 0.5 +- 0.2, alpha 4 -+ 3 deg (for benchmarks)."""
    motion = RotorSection(0.5, 0.2, math.radians(4.0), math.radians(3.0), math.pi, 5.0,
                          CHORD, SPEED_OF_SOUND)
    t = _times(duration_s)
    alpha, q, mach = motion(t)
    return Case('rotor', 'rotor section, M = 0.5 +- 0.2, 5 rev/s', _params(), t, alpha, q,
                mach)


def all_cases():
    """Every validation case, in the paper's order."""
    cases = [fig2_indicial(0.3), fig2_indicial(0.8)]
    cases += [figs5_6_pitch(mach, k) for mach in (0.3, 0.5, 0.8) for k in (0.05, 0.2)]
    cases += [fig7_plunge(), fig8_pitch_third_harmonic()]
    cases += fig9_ramps()
    cases.append(fig10_fast_ramp())
    return cases


def write_case_bag(path, case, chunk_size=1 << 20):
    """Write ``case`` as airloads_node logs a run: inputs, per-tick loads, metadata."""
    from airfoil_ros.bag.writer import BagWriter
    from airfoil_ros.bag.record import log_topics, run_metadata
    from rclpy.qos import QoSProfile
    start_ns = 1_000_000_000
    stamps = start_ns + np.round(case.t * 1e9).astype(np.int64)
    qos = QoSProfile(depth=10)
    names = ('/alpha', '/q', '/mach')
    writer = BagWriter(path, log_topics(names, '/airloads', qos), queue_size=len(stamps) * 5,
                       chunk_size=chunk_size)
    error = writer.open()
    if error:
        raise OSError(error)
    rate = 1.0 / (case.t[1] - case.t[0])
    writer.put_metadata('airfoil_ros', run_metadata(
        case.params, rate, case.initial, 'topic', {'case': case.name, 'rate_hz': rate}))
    loads = np.column_stack(case.loads)
    for i, stamp in enumerate(stamps.tolist()):
        inputs = (float(case.alpha[i]), float(case.q[i]), float(case.mach[i]))
        for name, value in zip(names, inputs):
            writer.put(name, stamp - 1000, value)       # received just before the tick
        writer.put('/airloads', stamp, (stamp, inputs + tuple(loads[i].tolist())))
    writer.close(timeout=600)
    return writer.file_path


def plot_case(path, case):
    """Plot a case's inputs and loads against time (PNG)."""
    import matplotlib
    matplotlib.use('Agg')
    from matplotlib import pyplot
    figure, axes = pyplot.subplots(5, 1, figsize=(8, 10), sharex=True)
    axes[0].plot(case.t, np.degrees(case.alpha))
    axes[0].set_ylabel('alpha [deg]')
    for axis, name in zip(axes[1:], ('cn', 'cm', 'cc', 'cd')):
        axis.plot(case.t, getattr(case.loads, name))
        axis.set_ylabel(f'C_{name[1:].upper()}')
    for axis in axes:
        axis.grid(True)
    axes[-1].set_xlabel('time [s]')
    verdict = 'PASS' if case.passed else 'FAIL'
    figure.suptitle(f'{case.title} [{verdict}]', fontsize=10)
    figure.tight_layout()
    figure.savefig(path, dpi=80)
    pyplot.close(figure)
