# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""NASA oscillating-airfoil frames (McAlister et al. 1982) against both models.

Each frame is a NACA 0012 pitching ``alpha = mean + amplitude sin(phase)`` at
Mach M and reduced frequency k (its CSV's second line). The models run five
cycles (chord 0.61 m, a = 340 m/s, the issue's conditions) and are compared
over the last one at the data's phases (the ``*_phase`` series): rms error of
C_L, C_M, C_D for the attached model (C_N_alpha = 2 pi / beta) and the stall
model (``config/airfoils/naca0012.yaml`` with ``StallParams``' defaults, the
same for every frame).
"""

from dataclasses import dataclass, field
import math
from pathlib import Path
import re
import sys
from typing import Dict

from airfoil_ros.model import AirfoilParams, simulate
from airfoil_ros.model.airfoil_table import AirfoilTable
from airfoil_ros.model.stall import simulate_stall, StallParams
import numpy as np

CHORD, SPEED_OF_SOUND = 0.61, 340.0
CYCLES, SAMPLES_PER_CYCLE = 5, 2000
FRAMES = ('10221', '7021', '10022')
# rms targets of issue 9 for the stall model: (C_L, C_M); None: see ATTACHED_MARGIN.
TARGETS = {'10022': (0.15, 0.04), '7021': (0.08, 0.02), '10221': None}
# Attached frame 10221: the stall model within 10 % of the attached model's error.
ATTACHED_MARGIN = 1.10
COEFFICIENTS = ('cl', 'cm', 'cd')


def _share_candidates(kind):
    here = Path(__file__).resolve().parents[3]
    return [here / kind, Path(sys.prefix) / 'share' / 'airfoil_ros' / kind]


def data_path(*parts, kind='data'):
    """Find ``<kind>/<parts>`` in the source tree or the installed share directory."""
    for base in _share_candidates(kind):
        path = base.joinpath(*parts)
        if path.exists():
            return path
    raise FileNotFoundError(f'{Path(kind, *parts)} is in neither '
                            f'{" nor ".join(str(b) for b in _share_candidates(kind))}')


def naca0012_table():
    """Load the shipped NACA 0012 table (``config/airfoils/naca0012.yaml``)."""
    return AirfoilTable.load(data_path('airfoils', 'naca0012.yaml', kind='config'))


@dataclass
class Frame:
    """One digitized McAlister frame: conditions and series."""

    name: str
    source: str
    mach: float
    k: float
    mean_deg: float
    amplitude_deg: float
    series: Dict[str, np.ndarray] = field(default_factory=dict)

    @classmethod
    def load(cls, name):
        """Read ``data/mcalister1982/frame_<name>.csv``."""
        path = data_path('mcalister1982', f'frame_{name}.csv')
        lines = path.read_text().splitlines()
        header = ' '.join(line for line in lines if line.startswith('#'))
        found = re.search(r'M = ([\d.]+), k = ([\d.]+), alpha = ([-\d.]+) \+ ([\d.]+) sin',
                          header)
        if found is None:
            raise ValueError(f'{path}: no "M = .., k = .., alpha = .. + .. sin" line')
        rows = {}
        for line in lines:
            if line.startswith('#') or line.startswith('series'):
                continue
            series, x, y = line.split(',')
            rows.setdefault(series, []).append((float(x), float(y)))
        mach, k, mean, amplitude = (float(g) for g in found.groups())
        return cls(name, lines[0].lstrip('# '), mach, k, mean, amplitude,
                   {key: np.array(value) for key, value in rows.items()})


def run_models(frame, table=None, stall=None):
    """Five cycles of both models; return (phase_deg, alpha_deg, {model: {coef: y}})."""
    stall = stall or StallParams(table or naca0012_table())
    speed = frame.mach * SPEED_OF_SOUND
    omega = 2.0 * frame.k * speed / CHORD
    n = CYCLES * SAMPLES_PER_CYCLE
    t = np.arange(n + 1) * (2.0 * math.pi / omega / SAMPLES_PER_CYCLE)
    mean, amplitude = math.radians(frame.mean_deg), math.radians(frame.amplitude_deg)
    alpha = mean + amplitude * np.sin(omega * t)
    q = amplitude * omega * np.cos(omega * t) * CHORD / speed
    results = {}
    attached = AirfoilParams(chord=CHORD, speed_of_sound=SPEED_OF_SOUND)
    results['attached'] = simulate(attached, t, alpha, q, frame.mach)
    results['stall'] = simulate_stall(attached, stall, t, alpha, q, frame.mach)
    last = slice(n - SAMPLES_PER_CYCLE, n + 1)
    phase = np.degrees(omega * t[last]) - 360.0 * (CYCLES - 1)
    out = {}
    for model, loads in results.items():
        cl = loads.cn * np.cos(alpha) + loads.cc * np.sin(alpha)
        out[model] = {'cl': cl[last], 'cm': loads.cm[last], 'cd': loads.cd[last]}
    return phase, np.degrees(alpha[last]), out


def errors(frame, phase, curves):
    """Rms error [-] and the data's peak-to-peak per model and coefficient."""
    table = {}
    for coefficient in COEFFICIENTS:
        data = frame.series[f'{coefficient}_phase']
        at = np.mod(data[:, 0], 360.0)
        for model, values in curves.items():
            y = np.interp(at, phase, values[coefficient])
            table[model, coefficient] = float(np.sqrt(np.mean((y - data[:, 1]) ** 2)))
        table['p-p', coefficient] = float(np.ptp(data[:, 1]))
    return table


def target_checks(name, table):
    """Return [(description, value, limit, passed)] of issue 9's targets for a frame."""
    checks = []
    if TARGETS.get(name) is None:
        for coefficient in ('cl', 'cm'):
            limit = ATTACHED_MARGIN * table['attached', coefficient]
            value = table['stall', coefficient]
            checks.append((f'{name} stall {coefficient} rms <= 1.1 x attached', value, limit,
                           value <= limit))
        return checks
    for coefficient, limit in zip(('cl', 'cm'), TARGETS[name]):
        value = table['stall', coefficient]
        checks.append((f'{name} stall {coefficient} rms', value, limit, value <= limit))
    return checks


def plot_frame(path, frame, alpha_deg, curves):
    """C_L, C_M, C_D against alpha: data, attached and stall model, one figure."""
    import matplotlib
    matplotlib.use('Agg')
    from matplotlib import pyplot
    figure, axes = pyplot.subplots(1, 3, figsize=(15, 4.5))
    labels = {'cl': 'C_L', 'cm': 'C_M (c/4)', 'cd': 'C_D (pressure)'}
    for axis, coefficient in zip(axes, COEFFICIENTS):
        data = frame.series[f'{coefficient}_alpha']
        axis.plot(data[:, 0], data[:, 1], 'k.', label='McAlister et al. 1982')
        axis.plot(alpha_deg, curves['attached'][coefficient], 'b--', label='attached model')
        axis.plot(alpha_deg, curves['stall'][coefficient], 'r-', label='stall model')
        axis.set_xlabel('alpha [deg]')
        axis.set_ylabel(labels[coefficient])
        axis.grid(True)
    axes[0].legend()
    figure.suptitle(f'frame {frame.name}: M {frame.mach}, k {frame.k}, '
                    f'{frame.mean_deg:g} +- {frame.amplitude_deg:g} deg (last of {CYCLES} cycles)')
    figure.tight_layout()
    figure.savefig(path)
    pyplot.close(figure)


def validate_frames(output_dir=None, print_line=print):
    """Run every frame, print the rms table and targets, plot; return the failures."""
    table_file = naca0012_table()
    stall = StallParams(table_file)
    print_line(f'McAlister et al. (1982) frames, NACA 0012, chord {CHORD} m, '
               f'a = {SPEED_OF_SOUND} m/s; last of {CYCLES} cycles at the data phases')
    print_line(f'stall model: {table_file.name} table, T_p {stall.t_p}, T_f {stall.t_f}, '
               f'T_v {stall.t_v}, T_vl {stall.t_vl}, delta_alpha1 {stall.delta_alpha1_deg} deg '
               '(same for every frame)')
    print_line('| frame | case | model | C_L rms (p-p) | C_M rms (p-p) | C_D rms (p-p) |')
    print_line('|---|---|---|---|---|---|')
    failures = 0
    for name in FRAMES:
        frame = Frame.load(name)
        phase, alpha_deg, curves = run_models(frame, stall=stall)
        table = errors(frame, phase, curves)
        case = f'M {frame.mach}, k {frame.k}, {frame.mean_deg:g} +- {frame.amplitude_deg:g} deg'
        for model in ('attached', 'stall'):
            cells = ' | '.join(f"{table[model, c]:.3f} ({table['p-p', c]:.3f})"
                               for c in COEFFICIENTS)
            print_line(f'| {name} | {case} | {model} | {cells} |')
        for description, value, limit, passed in target_checks(name, table):
            failures += not passed
            print_line(f'  {"PASS" if passed else "FAIL"} {description} = {value:.4f} '
                       f'(limit {limit:.4f})')
        if output_dir is not None:
            path = Path(output_dir) / f'mcalister_{name}.png'
            plot_frame(path, frame, alpha_deg, curves)
            print_line(f'  plot: {path}')
    return failures
