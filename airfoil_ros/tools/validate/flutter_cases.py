# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Aeroelastic validation cases of ``airfoil-ros validate``: checks and a plot each.

Hodges & Pierce's section (``config/sections/hodges_pierce.yaml``): the state-space
flutter speed against the independent frequency-domain (k method) solution, the
Mach trend, divergence against its closed form, eigenvalues against time
responses, and the DDS loop's model (``loop_matrices``) against the tick rate.
"""

from dataclasses import dataclass, field
import math
from typing import Callable, List

from airfoil_ros.model.aeroelastic import (
    coupled_matrices, divergence, eigen_sweep, flutter, jones_lift_deficiency,
    k_method_branches, loop_flutter_speed, loop_matrices, peak_growth_rate,
    quasi_steady_divergence_speed, simulate_section, theodorsen_flutter,
)
from airfoil_ros.tools.flutter import load_section, section_airfoil
from airfoil_ros.tools.validate.cases import Check, Checked
import numpy as np

LOOP_RATES = (500.0, 1000.0, 2000.0)


@dataclass
class FlutterCase(Checked):
    """Checks on one aeroelastic result and the function that plots it."""

    name: str
    title: str
    plot: Callable = None
    checks: List[Check] = field(default_factory=list)


def _figure(rows=1):
    import matplotlib
    matplotlib.use('Agg')
    from matplotlib import pyplot
    figure, axes = pyplot.subplots(rows, 1, figsize=(8, 3.5 * rows), squeeze=False)
    return pyplot, figure, axes[:, 0]


def _save(pyplot, figure, path):
    figure.tight_layout()
    figure.savefig(path, dpi=100)
    pyplot.close(figure)


def theodorsen_case(section, airfoil):
    """State space (Jones) against the k method (Jones's and Theodorsen's C(k))."""
    case = FlutterCase('flutter_theodorsen', "Hodges & Pierce's section: state-space "
                       'flutter against the frequency-domain k method')
    reference = section.reference_speed
    jones = flutter(section, 'jones')
    k_jones = theodorsen_flutter(section, lift_deficiency=jones_lift_deficiency)
    exact = flutter(section, 'theodorsen')
    ln = flutter(section, airfoil)
    case.check('state space (Jones) vs k method with Jones C(k): |relative U_F difference|',
               abs(jones.speed / k_jones.speed - 1), high=1e-8)
    case.check('k method, exact Theodorsen C(k): U_F / (b omega_theta) (H&P: about 2.17)',
               exact.speed / reference, 2.15, 2.20)
    case.check('Jones approximation vs exact Theodorsen: U_F difference [%]',
               100 * (jones.speed / exact.speed - 1), -1.0, 0.0)
    case.check('Leishman-Nguyen (matched Mach) vs exact Theodorsen: U_F difference [%]',
               100 * (ln.speed / exact.speed - 1), 0.0, 3.0)

    def plot(path):
        pyplot, figure, (axis,) = _figure()
        speeds = np.linspace(0.2 * reference, 3.0 * reference, 300)
        for aero, label in (('jones', 'state space, Jones'), (airfoil, 'Leishman-Nguyen')):
            sweep = eigen_sweep(section, aero, speeds)
            axis.plot(speeds / reference, -2 * sweep.damping.min(axis=1), label=label)
        speed, g, _ = k_method_branches(section, np.geomspace(4.0, 0.07, 300))
        axis.plot(speed.max(axis=1) / reference, g[np.arange(len(g)), speed.argmax(axis=1)],
                  ':', label='k method, Theodorsen (g of the faster branch)')
        axis.axhline(0.0, color='k', linewidth=0.8)
        axis.set_ylim(-0.5, 0.2)
        axis.set_xlim(0.0, 3.0)
        axis.set_xlabel('U / (b omega_theta)')
        axis.set_ylabel('g (least damped mode)')
        axis.grid(True)
        axis.legend()
        axis.set_title(f'U_F / (b omega_theta): Theodorsen {exact.speed / reference:.4f}, '
                       f'Jones {jones.speed / reference:.4f}, LN {ln.speed / reference:.4f}')
        _save(pyplot, figure, path)
    case.plot = plot
    return case


def mach_case(section, airfoil):
    """Flutter speed against a held Mach number (0.1 to 0.8), matched, and M -> 0."""
    case = FlutterCase('flutter_mach', 'Flutter speed against Mach number (Leishman-Nguyen): '
                       'compressibility lowers it')
    reference = section.reference_speed
    speeds = np.linspace(1.5 * reference, 4.0 * reference, 120)
    machs = np.array([0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8])
    held = np.array([flutter(section, airfoil, mach=m, speeds=speeds).speed for m in machs])
    matched = flutter(section, airfoil)
    low = flutter(section, airfoil, mach=0.001, speeds=speeds)
    jones = flutter(section, 'jones')
    case.check('largest step of U_F from one Mach number to the next (falls: < 0) '
               '[b omega_theta]', np.max(np.diff(held)) / reference, high=0.0)
    case.check('U_F(M = 0.8) / U_F(M = 0.1)', held[-1] / held[0], 0.8, 0.9)
    case.check('matched (M_F = V_F / a) vs held M = 0.1: U_F difference [%]',
               100 * (matched.speed / held[0] - 1), -0.5, 0.5)
    case.check('M = 0.001 vs Jones: U_F difference [%] (the model is not Jones at M -> 0)',
               100 * (low.speed / jones.speed - 1), 1.0, 5.0)

    def plot(path):
        pyplot, figure, (axis,) = _figure()
        axis.plot(machs, held / reference, 'o-', label='Mach held')
        axis.plot([matched.mach], [matched.speed / reference], 's', label='matched')
        axis.axhline(jones.speed / reference, color='k', linestyle=':', label='Jones')
        axis.set_xlabel('Mach number')
        axis.set_ylabel('U_F / (b omega_theta)')
        axis.grid(True)
        axis.legend()
        _save(pyplot, figure, path)
    case.plot = plot
    return case


def divergence_case(section, airfoil):
    """Divergence (real eigenvalue through zero) against the quasi-steady closed form."""
    case = FlutterCase('divergence', 'Divergence speed against the quasi-steady closed form '
                       '(elastic axis behind c/4)')
    case.check('Jones vs closed form (C_La = 2 pi): |relative difference|',
               abs(divergence(section, 'jones').speed / quasi_steady_divergence_speed(section)
                   - 1), high=1e-8)
    for mach in (0.3, 0.6):
        closed = quasi_steady_divergence_speed(section, 2 * math.pi / math.sqrt(1 - mach ** 2))
        case.check(f'Leishman-Nguyen M = {mach} vs closed form (C_La = 2 pi / beta): '
                   '|relative difference|',
                   abs(divergence(section, airfoil, mach=mach).speed / closed - 1), high=1e-8)
    return case


def growth_case(section, airfoil):
    """Eigenvalue real part against the growth rate of the exact time response."""
    case = FlutterCase('flutter_growth', 'Eigenvalue real part against the growth rate of '
                       'simulate_section')
    speed_f = flutter(section, airfoil).speed
    runs = {}
    for ratio in (0.95, 1.05):
        speed = ratio * speed_f
        system, _ = coupled_matrices(section, airfoil, speed)
        predicted = np.linalg.eigvals(system).real.max()
        t = np.arange(0.0, 3.0, 5e-4)
        y, _ = simulate_section(section, airfoil, speed, t, [0.0, 0.01, 0.0, 0.0])
        measured = peak_growth_rate(t, y[:, 1], after=1.0)
        runs[ratio] = (t, y[:, 1], predicted)
        case.check(f'{ratio} U_F: fitted growth rate vs max Re(lambda) = {predicted:.4f} 1/s: '
                   '|difference| [1/s]', abs(measured - predicted), high=0.02)

    def plot(path):
        pyplot, figure, axes = _figure(2)
        for axis, (ratio, (t, theta, predicted)) in zip(axes, runs.items()):
            axis.plot(t, np.degrees(theta), linewidth=0.8)
            axis.plot(t, np.degrees(0.01) * np.exp(predicted * t), 'k:',
                      label=f'exp(Re(lambda) t), Re = {predicted:.3f} 1/s')
            axis.set_title(f'{ratio} U_F')
            axis.set_ylabel('pitch [deg]')
            axis.grid(True)
            axis.legend()
        axes[-1].set_xlabel('t [s]')
        _save(pyplot, figure, path)
    case.plot = plot
    return case


def loop_case(section, airfoil):
    """Check the DDS loop's flutter speed against its tick rate; plot the runs it predicts."""
    case = FlutterCase('flutter_loop', 'The DDS loop (section_node + airloads_node) as it '
                       'runs: flutter speed against tick rate')
    continuous = flutter(section, airfoil).speed
    speeds = np.linspace(0.75 * continuous, 1.2 * continuous, 16)
    shifts = {}
    for delay in (0, 1):
        for rate in LOOP_RATES:
            speed = loop_flutter_speed(section, airfoil, rate, delay, speeds=speeds)
            shifts[rate, delay] = 100 * (speed / continuous - 1)
            case.check(f'{rate:g} Hz, input_delay {delay} tick: loop U_F vs continuous '
                       f'{continuous:.4f} m/s [%]', shifts[rate, delay], -5.0, 5.0)
        fast = loop_flutter_speed(section, airfoil, 20000.0, delay, speeds=speeds)
        case.check(f'input_delay {delay} tick: 20 kHz loop converges to the continuous U_F: '
                   '|difference| [%]', abs(100 * (fast / continuous - 1)), high=0.05)
    loop_speed = loop_flutter_speed(section, airfoil, 1000.0, 1, speeds=speeds)

    def plot(path):
        pyplot, figure, axes = _figure(2)
        for axis, ratio in zip(axes, (0.9, 1.1)):
            loop = loop_matrices(section, airfoil, ratio * loop_speed, 1000.0, 1)
            state = np.zeros(loop.transition.shape[0])
            state[1] = math.radians(1.0)
            pitch = []
            for _ in range(1500):
                pitch.append(state[1])
                state = loop.transition @ state
            t = np.arange(len(pitch)) * 1e-3
            axis.semilogy(t, np.abs(np.degrees(pitch)), linewidth=0.8)
            axis.semilogy(t, np.exp(loop.growth_rate() * t), 'k:', label='exp(growth t)')
            axis.set_title(f'loop model, {ratio} x its flutter speed ({ratio * loop_speed:.3f} '
                           f'm/s, 1 kHz, 1 tick delay): growth {loop.growth_rate():+.2f} 1/s',
                           fontsize=10)
            axis.set_ylabel('|pitch| [deg]')
            axis.legend()
            axis.grid(True)
        axes[-1].set_xlabel('t [s]')
        _save(pyplot, figure, path)
    case.plot = plot
    return case


def all_flutter_cases():
    """Every aeroelastic case on Hodges & Pierce's section."""
    section, values = load_section()
    airfoil = section_airfoil(section, values)
    makers = (theodorsen_case, mach_case, divergence_case, growth_case, loop_case)
    return [make(section, airfoil) for make in makers]


def validate_flutter(out, print_line=print):
    """Run the cases, plot them into ``out/aeroelastic``; print as ``validate``; count failures."""
    failures = 0
    folder = out / 'aeroelastic'
    folder.mkdir(parents=True, exist_ok=True)
    for case in all_flutter_cases():
        written = ''
        if case.plot is not None:
            try:
                case.plot(folder / f'{case.name}.png')
                written = f'  (aeroelastic/{case.name}.png)'
            except ImportError:
                written = '  (no plot: matplotlib is not installed)'
        print_line(f"{'PASS' if case.passed else 'FAIL'}  {case.title}{written}")
        for check in case.checks:
            print_line(f"      {'ok ' if check.passed else 'BAD'} {check.description}: "
                       f'{check.value:.6g} {check.criterion}')
        failures += not case.passed
    return failures
