# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""NASA oscillating-airfoil frames (McAlister et al. 1982) against both models.

Each frame is a NACA 0012 pitching ``alpha = mean + amplitude sin(phase)`` at
Mach M and reduced frequency k (its CSV's second line). The models run five
cycles (chord 0.61 m, a = 340 m/s, the issue's conditions) and are compared
over the last one at the data's phases (the ``*_phase`` series): rms error of
C_L, C_M, C_D for the attached model (C_N_alpha = 2 pi / beta) and the stall
model (``config/airfoils/naca0012.yaml`` with ``StallParams``' defaults, and with
the table's calibrated ``stall_constants``; each the same for every frame).
"""

from dataclasses import dataclass, field
import math
from pathlib import Path
import re
import sys
from typing import Dict

from airfoil_ros.model import AirfoilParams, simulate
from airfoil_ros.model.airfoil_table import AirfoilTable
from airfoil_ros.model.stall import load_stall_params, simulate_stall, StallParams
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
        axis.plot(alpha_deg, curves['stall'][coefficient], 'g-', label='stall model, defaults')
        if 'calibrated' in curves:
            axis.plot(alpha_deg, curves['calibrated'][coefficient], 'r-',
                      label='stall model, calibrated')
        axis.set_xlabel('alpha [deg]')
        axis.set_ylabel(labels[coefficient])
        axis.grid(True)
    axes[0].legend()
    figure.suptitle(f'frame {frame.name}: M {frame.mach}, k {frame.k}, '
                    f'{frame.mean_deg:g} +- {frame.amplitude_deg:g} deg (last of {CYCLES} cycles)')
    figure.tight_layout()
    figure.savefig(path)
    pyplot.close(figure)


def shipped_calibration():
    """Return (StallParams with the shipped constants, the file's calibration record)."""
    import yaml
    path = data_path('airfoils', 'naca0012.yaml', kind='config')
    record = (yaml.safe_load(path.read_text()) or {}).get('calibration')
    return load_stall_params(str(path)), record


def calibration_lines(stall, record):
    """Issue 16's figures: training (recomputed now) and held-out (as calibrate recorded).

    Returns (lines, [(description, value, limit, passed)]).
    """
    from airfoil_ros.model import calibration as cal
    if not record:
        return ['no calibration record in the shipped table (no airfoil-ros calibrate run)'], []
    sampling = cal.Sampling(record['cycles'], record['per_cycle'])
    frames = [cal.load_frame(data_path('mcalister1982', f'{name}.csv'))
              for name in record['frames']]
    training = {f.name: cal.frame_errors(f, stall, sampling) for f in frames}
    rows = record['frames']
    as_errors = {kind: {name: {'lift': row[kind][0], 'cm': row[kind][1]}
                        for name, row in rows.items()} for kind in ('attached', 'held_out')
                 if all(kind in row for row in rows.values())}
    lines = [f"calibration of {record['date']}: {record['command']}"]
    for name in FRAMES:
        key = f'frame_{name}'
        if key in rows:
            held = rows[key].get('held_out')
            lines.append(f'  {name}: training {training[key]["lift"]:.3f} / '
                         f'{training[key]["cm"]:.4f}' + (f', held-out {held[0]:.3f} / '
                                                         f'{held[1]:.4f}' if held else ''))
    from airfoil_ros.tools.calibrate.command import summary_lines
    lines += ['  ' + line for line in summary_lines(
        frames, as_errors['attached'], training, as_errors.get('held_out'))]
    checks = []
    held_out = as_errors.get('held_out')
    if held_out is not None:
        stall_frames = [f for f in frames if f.mach_span[0] >= 0.25 and cal.reaches_stall(f)]
        attached_frames = [f for f in frames if not cal.reaches_stall(f)]
        for coefficient, limit in (('lift', 0.06), ('cm', 0.02)):
            value = float(np.median([held_out[f.name][coefficient] for f in stall_frames]))
            checks.append((f'calibration target: held-out {coefficient} rms median of the '
                           f'{len(stall_frames)} stall frames', value, limit, value <= limit))
        for label, chosen, margin in (('stall', stall_frames, 0.0),
                                      ('attached', attached_frames, 0.01)):
            excess = max(held_out[f.name]['lift'] - as_errors['attached'][f.name]['lift']
                         for f in chosen)
            checks.append(('calibration target: largest held-out C_L rms above the '
                           f'attached model, {label} frames', excess, margin, excess <= margin))
    return lines, checks


def validate_frames(output_dir=None, print_line=print):
    """Run every frame, print the rms table and targets, plot; return the failures.

    Two stall models: ``StallParams``' defaults and the shipped table's calibrated
    constants (``airfoil-ros calibrate``); then the calibration's training figures
    (recomputed) and held-out figures (as the calibration recorded them).
    """
    table_file = naca0012_table()
    defaults = StallParams(table_file)
    calibrated, record = shipped_calibration()
    print_line(f'McAlister et al. (1982) frames, NACA 0012, chord {CHORD} m, '
               f'a = {SPEED_OF_SOUND} m/s; last of {CYCLES} cycles at the data phases')
    for label, stall in (('stall model (defaults)', defaults),
                         ('calibrated stall model', calibrated)):
        print_line(f'{label}: {table_file.name} table, '
                   + ', '.join(f'{n} {v:.4g}' for n, v in stall.constants().items()))
    print_line('| frame | case | model | C_L rms (p-p) | C_M rms (p-p) | C_D rms (p-p) |')
    print_line('|---|---|---|---|---|---|')
    failures = 0
    for name in FRAMES:
        frame = Frame.load(name)
        phase, alpha_deg, curves = run_models(frame, stall=defaults)
        curves['calibrated'] = run_models(frame, stall=calibrated)[2]['stall']
        table = errors(frame, phase, curves)
        case = f'M {frame.mach}, k {frame.k}, {frame.mean_deg:g} +- {frame.amplitude_deg:g} deg'
        for model in ('attached', 'stall', 'calibrated'):
            cells = ' | '.join(f"{table[model, c]:.3f} ({table['p-p', c]:.3f})"
                               for c in COEFFICIENTS)
            print_line(f'| {name} | {case} | {model} | {cells} |')
        calibrated_table = dict(table)
        for c in COEFFICIENTS:
            calibrated_table['stall', c] = table['calibrated', c]
        for description, value, limit, passed in target_checks(name, calibrated_table):
            failures += not passed
            print_line(f'  {"met    " if passed else "NOT MET"} calibrated {description} = '
                       f'{value:.4f} (limit {limit:.4f})')
        if output_dir is not None:
            path = Path(output_dir) / f'mcalister_{name}.png'
            plot_frame(path, frame, alpha_deg, curves)
            print_line(f'  plot: {path}')
    lines, checks = calibration_lines(calibrated, record)
    for line in lines:
        print_line(line)
    for description, value, limit, passed in checks:
        failures += not passed
        print_line(f'  {"met    " if passed else "NOT MET"} {description} = {value:.4f} '
                   f'(limit {limit:.4f})')
    return failures
