# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Calibration of the stall model's constants on measured loops (pure numpy/scipy).

A ``Frame`` is one measured loop: the motion (a sinusoid ``alpha = mean + amplitude
sin(phase)`` at reduced frequency k, or a sampled alpha(t)), the Mach number, chord
and speed of sound, and series of C_L (or C_N), C_M and optionally C_D against the
phase [deg] or the time [s]. Loaders:

- ``load_mcalister(path)``: the layout of ``data/mcalister1982/`` (see its README).
- ``load_timeseries(path)``: a plain CSV of time series. ``#`` comment lines
  ``# mach: 0.3``, ``# chord: 0.61`` [m], ``# speed_of_sound: 340`` [m/s] (all three
  required unless a ``mach`` column is given, then only chord and speed of sound),
  then a header naming the columns ``t`` [s], ``alpha_deg`` [deg] (or ``alpha`` [rad]),
  ``cl`` or ``cn``, ``cm`` and optionally ``cd`` and ``mach``; one row per sample,
  t strictly increasing. The model starts in equilibrium with the first sample and
  is compared with every row.
- ``load_frame(path)`` picks one of these two by the file's content.
- ``load_bag(path, topic)``: a bag of this project whose recorded inputs drove a rig
  with a force balance (a ``WrenchStamped`` topic, or a ``JointState`` with ``cn``,
  ``cm``); the only loader that needs rclpy.

``calibrate`` fits named constants of ``StallParams`` (``CONSTANT_NAMES``) by bounded
nonlinear least squares (``scipy.optimize.least_squares``, trust-region reflective)
on the residuals model - data at the data's phases over the last of ``cycles``
cycles (sinusoid frames) or at the data's times (sampled frames). Each frame weighs
the same whatever its number of points: a coefficient's residuals are divided by
the square root of their count, so the cost is ``sum over frames and coefficients of
(weight * rms)^2 / 2``. ``cross_validate`` splits the frames (never their samples)
into k folds and reports every frame's error under the constants fitted without it.
"""

from dataclasses import dataclass, field, replace
import math
from pathlib import Path
import re
import time
from typing import Dict, Optional, Tuple

from airfoil_ros.model.attached import AirfoilParams, ParameterError, simulate
from airfoil_ros.model.stall import (
    CONSTANT_NAMES, NONNEGATIVE_CONSTANTS, SIGNED_CONSTANTS, simulate_stall,
)
import numpy as np

__all__ = ['Calibration', 'CalibrationError', 'CrossValidation', 'DEFAULT_BOUNDS',
           'DEFAULT_FREE', 'DEFAULT_WEIGHTS', 'Frame', 'Sinusoid', 'calibrate',
           'cross_validate', 'frame_errors', 'frame_curves', 'load_bag', 'load_frame',
           'load_mcalister', 'load_timeseries', 'OBJECTIVES', 'reaches_stall']

# The constants fitted when none are named: the five time-like constants of issue 9.
DEFAULT_FREE = ('t_p', 't_f', 't_v', 't_vl', 'delta_alpha1_deg')
# Physical bounds: lags of a fraction of a semichord to a few chords (the sources'
# values lie well inside: T_p 1.5-2.5, T_f 3-8, T_v 6-12, T_vl 5-11 in [LB], [OF], [LC]
# tables), a vortex c.p. travel within the chord, delays within the stall break.
DEFAULT_BOUNDS = {'t_p': (0.3, 8.0), 't_f': (0.3, 20.0), 't_v': (0.5, 30.0),
                  't_vl': (1.0, 30.0), 'x_cp_vortex': (0.01, 0.5),
                  'delta_alpha1_deg': (0.0, 8.0), 'reattach_delay_deg': (0.0, 12.0),
                  'onset_delay_deg': (0.0, 8.0), 'rate_saturation': (0.002, 0.1),
                  'moment_k1_shift': (-0.3, 0.3), 'moment_k2_shift': (-0.3, 0.3),
                  'reattach_gate': (0.0, 1.0), 'hysteresis_onset_deg': (0.0, 8.0)}
# Residual weights per coefficient: C_M errors are about a third of C_L's (the targets
# 0.06 and 0.02), so weight 3 makes them count alike; C_D is not fitted by default.
DEFAULT_WEIGHTS = {'lift': 1.0, 'cm': 3.0, 'cd': 0.0}
# What the fit minimizes over frames and coefficients (w: the weight, rms: a frame's rms
# error of one coefficient): 'squares' the sum of (w rms)^2 / 2, 'rms' the sum of w rms / 2
# (every frame pulls with the same strength whatever its error, as a median counts it).
OBJECTIVES = ('squares', 'rms')
# A frame "reaches stall" when its angle exceeds this [deg]: the shipped NACA 0012
# table's C_L peaks at 13.25 deg. 54 of the 57 frames at M 0.25-0.31 do.
STALL_ANGLE_DEG = 13.0
# Phases may step back by this much [deg] (digitizing resolution) and are then sorted.
PHASE_TOLERANCE_DEG = 0.01
COEFFICIENTS = ('lift', 'cm', 'cd')


class CalibrationError(ParameterError):
    """Bad calibration input (the message names the file or the constant)."""


class NotConvergedError(CalibrationError):
    """The optimizer stopped without meeting its tolerances."""


@dataclass(frozen=True)
class Sinusoid:
    """``alpha = mean + amplitude sin(phase)`` [deg], phase = omega t, k = omega c / (2 V)."""

    mean_deg: float
    amplitude_deg: float
    k: float


@dataclass(frozen=True, eq=False)
class Frame:
    """One measured loop.

    Attributes
    ----------
    name : str
        Label (the file's stem).
    mach : float or ndarray
        Mach number; an array (one per sample of ``t``) for a sampled motion only.
    chord, speed_of_sound : float
        [m], [m/s].
    lift : {'cl', 'cn'}
        Which lift coefficient the ``'lift'`` series holds.
    series : dict
        {'lift', 'cm', 'cd' (optional)}: (x, y) arrays, x the phase [deg] for a
        ``Sinusoid`` motion, the time [s] for a sampled one.
    motion : Sinusoid or None
        None for a sampled motion (``t``, ``alpha``).
    t, alpha : ndarray or None
        Sampled motion: time [s] and angle [rad].
    q : ndarray or None
        Sampled motion: q = alpha_dot c / V [-] at ``t`` when recorded (a bag); None:
        from a finite difference of alpha.
    source : str
        Where it comes from (the file's first line, or the path).
    """

    name: str
    mach: object
    chord: float
    speed_of_sound: float
    lift: str
    series: Dict[str, Tuple[np.ndarray, np.ndarray]]
    motion: Optional[Sinusoid] = None
    t: Optional[np.ndarray] = None
    alpha: Optional[np.ndarray] = None
    source: str = ''
    q: Optional[np.ndarray] = None

    @property
    def alpha_max_deg(self):
        """Largest |alpha| of the motion [deg]."""
        if self.motion is not None:
            return abs(self.motion.mean_deg) + abs(self.motion.amplitude_deg)
        return float(np.degrees(np.max(np.abs(self.alpha))))

    @property
    def mach_span(self):
        """(lowest, highest) Mach number of the frame."""
        return float(np.min(self.mach)), float(np.max(self.mach))

    def describe(self):
        """Return a one-line description of the conditions."""
        low, high = self.mach_span
        mach = f'M {low:.3f}' if low == high else f'M {low:.3f}-{high:.3f}'
        if self.motion is None:
            return f'{mach}, sampled, alpha max {self.alpha_max_deg:.1f} deg'
        m = self.motion
        return f'{mach}, k {m.k:.3f}, {m.mean_deg:g} +- {m.amplitude_deg:g} deg'


def reaches_stall(frame):
    """Whether the frame's angle exceeds ``STALL_ANGLE_DEG``."""
    return frame.alpha_max_deg > STALL_ANGLE_DEG


# ------------------------------------------------------------------ loaders
_CONDITIONS = re.compile(r'M = ([-\d.eE+]+), k = ([-\d.eE+]+), alpha = ([-\d.eE+]+) \+ '
                         r'([-\d.eE+]+) sin')
_CHORD = re.compile(r'chord ([\d.eE+]+) m')
_SOUND = re.compile(r'speed of sound ([\d.eE+]+) m/s')


def _read(path):
    try:
        return Path(path).read_text()
    except (OSError, UnicodeDecodeError) as error:
        raise CalibrationError(f'{path}: cannot read: {error}') from error


def _sorted_series(path, name, x, y, lines, tolerance):
    x, y, lines = np.asarray(x, float), np.asarray(y, float), np.asarray(lines)
    for values, label in ((x, 'x'), (y, 'y')):
        bad = ~np.isfinite(values)
        if np.any(bad):
            i = int(np.argmax(bad))
            raise CalibrationError(f'{path}: line {lines[i]}: {name} {label} = {values[i]} is '
                                   'not finite')
    back = np.nonzero(np.diff(x) < -tolerance)[0]
    if back.size:
        i = int(back[0]) + 1
        raise CalibrationError(f'{path}: line {lines[i]}: {name} goes back from {x[i - 1]:g} '
                               f'to {x[i]:g}: its points must be sorted')
    order = np.argsort(x, kind='stable')
    return x[order], y[order]


def load_mcalister(path):
    """Read a frame in the layout of ``data/mcalister1982/`` (its README describes it)."""
    path = Path(path)
    text = _read(path)
    comments = [line for line in text.splitlines() if line.startswith('#')]
    header = ' '.join(comments)
    found = _CONDITIONS.search(header)
    if found is None:
        raise CalibrationError(f'{path}: no "M = .., k = .., alpha = .. + .. sin" comment '
                               'line: not a McAlister frame')
    chord, sound = _CHORD.search(header), _SOUND.search(header)
    if chord is None or sound is None:
        raise CalibrationError(f'{path}: no "chord .. m, speed of sound .. m/s" comment')
    rows = {}
    for number, line in enumerate(text.splitlines(), 1):
        if not line.strip() or line.startswith('#') or line.startswith('series'):
            continue
        cells = line.split(',')
        try:
            rows.setdefault(cells[0].strip(), []).append(
                (float(cells[1]), float(cells[2]), number))
        except (IndexError, ValueError) as error:
            raise CalibrationError(f'{path}: line {number}: expected "series,x,y": '
                                   f'{error}') from error
    series = {}
    for key, name in (('lift', 'cl_phase'), ('cm', 'cm_phase'), ('cd', 'cd_phase')):
        if name not in rows:
            if key == 'cd':
                continue
            raise CalibrationError(f'{path}: no {name} series (has: '
                                   f'{", ".join(sorted(rows)) or "none"})')
        x, y, lines = zip(*rows[name])
        series[key] = _sorted_series(path, name, x, y, lines, PHASE_TOLERANCE_DEG)
    mach, k, mean, amplitude = (float(g) for g in found.groups())
    return _checked(Frame(path.stem, mach, float(chord.group(1)), float(sound.group(1)), 'cl',
                          series, motion=Sinusoid(mean, amplitude, k),
                          source=comments[0].lstrip('# ')), path)


def load_timeseries(path):
    """Read a plain time-series CSV (the module docstring gives its layout)."""
    path = Path(path)
    options, header, rows, lines = {}, None, [], []
    for number, line in enumerate(_read(path).splitlines(), 1):
        stripped = line.strip()
        if not stripped:
            continue
        if stripped.startswith('#'):
            key, _, value = stripped[1:].partition(':')
            if key.strip() in ('mach', 'chord', 'speed_of_sound'):
                try:
                    options[key.strip()] = float(value)
                except ValueError as error:
                    raise CalibrationError(f'{path}: line {number}: {key.strip()}: '
                                           f'{error}') from error
            continue
        cells = [c.strip() for c in stripped.split(',')]
        if header is None:
            header = [c.lower() for c in cells]
            continue
        if len(cells) != len(header):
            raise CalibrationError(f'{path}: line {number} has {len(cells)} cells: expected '
                                   f'{len(header)} ({", ".join(header)})')
        try:
            rows.append([float(c) for c in cells])
        except ValueError as error:
            raise CalibrationError(f'{path}: line {number}: {error}') from error
        lines.append(number)
    if header is None or not rows:
        raise CalibrationError(f'{path}: no header line with rows under it: neither a '
                               'McAlister frame nor a time-series CSV')
    lift = 'cl' if 'cl' in header else 'cn'
    missing = [name for name, present in (('t', 't' in header), ('cl or cn', lift in header),
                                          ('cm', 'cm' in header),
                                          ('alpha_deg or alpha',
                                           'alpha_deg' in header or 'alpha' in header))
               if not present]
    if missing:
        raise CalibrationError(f'{path}: the header lacks {", ".join(missing)}')
    data = np.array(rows)
    column = {name: data[:, i] for i, name in enumerate(header)}
    for name, values in column.items():
        bad = ~np.isfinite(values)
        if np.any(bad):
            i = int(np.argmax(bad))
            raise CalibrationError(f'{path}: line {lines[i]}: {name} = {values[i]} is not '
                                   'finite')
    t = column['t']
    steps = np.diff(t)
    if np.any(steps <= 0.0):
        i = int(np.argmax(steps <= 0.0)) + 1
        raise CalibrationError(f'{path}: line {lines[i]}: t = {t[i]:g} s does not follow '
                               f'{t[i - 1]:g} s: t must increase strictly')
    needed = ['chord', 'speed_of_sound'] + ([] if 'mach' in column else ['mach'])
    absent = [name for name in needed if name not in options]
    if absent:
        raise CalibrationError(f'{path}: no "# {absent[0]}: <value>" comment line')
    alpha = np.radians(column['alpha_deg']) if 'alpha_deg' in column else column['alpha']
    series = {'lift': (t, column[lift]), 'cm': (t, column['cm'])}
    if 'cd' in column:
        series['cd'] = (t, column['cd'])
    mach = column['mach'] if 'mach' in column else options['mach']
    return _checked(Frame(path.stem, mach, options['chord'], options['speed_of_sound'], lift,
                          series, t=t, alpha=alpha, source=str(path)), path)


def _checked(frame, path):
    low, high = frame.mach_span
    if not (0.0 < low and high < 1.0):
        raise CalibrationError(f'{path}: mach = {low if low <= 0.0 else high} must lie in '
                               '(0, 1)')
    for name in ('chord', 'speed_of_sound'):
        value = getattr(frame, name)
        if not (math.isfinite(value) and value > 0.0):
            raise CalibrationError(f'{path}: {name} = {value} must be > 0')
    if frame.motion is not None and not frame.motion.k > 0.0:
        raise CalibrationError(f'{path}: k = {frame.motion.k} must be > 0')
    for key, (x, _) in frame.series.items():
        if x.size < 3:
            raise CalibrationError(f'{path}: the {key} series has {x.size} points: at least '
                                   '3 are needed')
    return frame


def load_bag(path, topic, density=None, span=None, namespace=None):
    """Read a bag of this project whose inputs drove a rig with a force balance.

    The motion is the run's per-tick inputs (alpha, q, Mach at each tick, the
    ``airloads`` record), its chord and speed of sound the logged airfoil's. ``topic``
    holds the measured loads: a ``geometry_msgs/msg/WrenchStamped`` in the airfoil frame
    of ``model/loads.py`` (force.z = q_dyn c b C_N, torque.y = -q_dyn c^2 b C_M, with
    ``density`` [kg/m^3] and ``span`` [m], by default the node's logged ones), or a
    ``sensor_msgs/msg/JointState`` with positions named ``cn`` and ``cm``. The time of a
    load is its header stamp; loads outside the run's ticks are left out. Needs rclpy.
    """
    import json
    from airfoil_ros.bag.reader import read_messages
    from airfoil_ros.bag.replay import node_parameters, read_recording
    path = Path(path)
    recording = read_recording(path, namespace)
    config = recording.configs[0][1]
    airfoil = json.loads(config['airfoil_params'])
    chord, sound = float(airfoil['chord']), float(airfoil['speed_of_sound'])
    # the instants the logged steps belong to (header stamps; older logs: tick times)
    ticks = recording.stamps_ns if recording.loads_stamps_ns is None else (
        recording.loads_stamps_ns)
    t = (ticks - ticks[0]) * 1e-9
    alpha, q, mach = (recording.values[:, i] for i in range(3))
    stamps, rows = [], []
    for _, _, message in read_messages(path, [topic]):
        stamp = message.header.stamp.sec * 1_000_000_000 + message.header.stamp.nanosec
        if hasattr(message, 'wrench'):
            w = message.wrench
            rows.append(('wrench', w.force.z, w.torque.y))
        elif 'cn' in message.name and 'cm' in message.name:
            rows.append(('coefficients', message.position[list(message.name).index('cn')],
                         message.position[list(message.name).index('cm')]))
        else:
            raise CalibrationError(f'{path}: {topic} is neither a WrenchStamped nor a '
                                   f'JointState with cn and cm (names {list(message.name)})')
        stamps.append(stamp)
    if not rows:
        raise CalibrationError(f'{path}: no {topic} messages')
    x = (np.array(stamps) - ticks[0]) * 1e-9
    inside = (x >= t[0]) & (x <= t[-1])
    kind = rows[0][0]
    first, second = (np.array([r[i] for r in rows])[inside] for i in (1, 2))
    x = x[inside]
    if x.size < 3:
        raise CalibrationError(f'{path}: {topic} has {x.size} messages within the run')
    if kind == 'wrench':
        parameters = node_parameters(config)
        density = parameters['density'] if density is None else density
        span = parameters['span'] if span is None else span
        if not (density > 0.0 and span > 0.0):
            raise CalibrationError(f'{path}: density = {density} and span = {span} must be '
                                   '> 0 to turn the wrench into coefficients')
        force = 0.5 * density * (np.interp(x, t, mach) * sound) ** 2 * chord * span
        first, second = first / force, -second / (force * chord)
    order = np.argsort(x, kind='stable')
    series = {'lift': (x[order], first[order]), 'cm': (x[order], second[order])}
    name = path.stem if path.suffix else path.name
    return _checked(Frame(name, mach, chord, sound, 'cn', series, t=t, alpha=alpha,
                          source=f'{path} ({topic})', q=q), path)


def load_frame(path):
    """Read a frame file: a McAlister frame or a time-series CSV (by its content)."""
    if _CONDITIONS.search(_read(path)):
        return load_mcalister(path)
    return load_timeseries(path)


# --------------------------------------------------------------- simulation
@dataclass(frozen=True)
class Sampling:
    """How a sinusoid frame is run: ``cycles`` cycles of ``per_cycle`` samples."""

    cycles: int = 4
    per_cycle: int = 1000


def _motion(frame, sampling):
    """(t, alpha, q, mach, compare) for the frame; compare maps model values to data x."""
    if frame.motion is None:
        speed = np.asarray(frame.mach) * frame.speed_of_sound
        q = frame.q
        if q is None:
            q = np.gradient(frame.alpha, frame.t) * frame.chord / speed
        t = frame.t

        def compare(values, x):
            return np.interp(x, t, values)
        return t, frame.alpha, q, frame.mach, compare
    m = frame.motion
    speed = frame.mach * frame.speed_of_sound
    omega = 2.0 * m.k * speed / frame.chord
    n = sampling.cycles * sampling.per_cycle
    t = np.arange(n + 1) * (2.0 * math.pi / omega / sampling.per_cycle)
    mean, amplitude = math.radians(m.mean_deg), math.radians(m.amplitude_deg)
    alpha = mean + amplitude * np.sin(omega * t)
    q = amplitude * omega * np.cos(omega * t) * frame.chord / speed
    last = slice(n - sampling.per_cycle, n + 1)
    phase = np.linspace(0.0, 360.0, sampling.per_cycle + 1)

    def compare(values, x):
        return np.interp(np.mod(x, 360.0), phase, values[last])
    return t, alpha, q, frame.mach, compare


def frame_curves(frame, stall=None, sampling=Sampling()):
    """Model values at the data's x: {coefficient: array}, the stall model or attached.

    ``stall`` None runs the attached model (its C_N_alpha 2 pi / beta).
    """
    t, alpha, q, mach, compare = _motion(frame, sampling)
    params = AirfoilParams(chord=frame.chord, speed_of_sound=frame.speed_of_sound)
    if stall is None:
        loads = simulate(params, t, alpha, q, mach)
    else:
        loads = simulate_stall(params, stall, t, alpha, q, mach)
    lift = loads.cn if frame.lift == 'cn' else loads.cn * np.cos(alpha) + loads.cc * np.sin(
        alpha)
    values = {'lift': lift, 'cm': loads.cm, 'cd': loads.cd}
    return {key: compare(values[key], x) for key, (x, _) in frame.series.items()}


def frame_errors(frame, stall=None, sampling=Sampling()):
    """Rms error [-] per coefficient ({'lift', 'cm'[, 'cd']}) of the model on the frame."""
    curves = frame_curves(frame, stall, sampling)
    return {key: float(np.sqrt(np.mean((curves[key] - y) ** 2)))
            for key, (_, y) in frame.series.items()}


def _frame_residuals(frame, stall, weights, sampling, objective='squares'):
    curves = frame_curves(frame, stall, sampling)
    if objective == 'rms':
        # one residual sqrt(w rms) per coefficient: their squares sum to sum(w rms)
        return np.array([math.sqrt(weights[key] * math.sqrt(np.mean((curves[key] - y) ** 2)))
                         for key, (_, y) in frame.series.items() if weights.get(key, 0.0)])
    parts = [weights[key] * (curves[key] - y) / math.sqrt(y.size)
             for key, (_, y) in frame.series.items() if weights.get(key, 0.0)]
    return np.concatenate(parts) if parts else np.zeros(0)


# -------------------------------------------------------------- calibration
@dataclass
class Calibration:
    """What ``calibrate`` found.

    Attributes
    ----------
    stall : StallParams
        The start's table with the fitted constants.
    start : StallParams
    free : tuple of str
    bounds : dict
        {name: (low, high)} of the free constants.
    before, after : dict
        {frame name: {coefficient: rms}} with the start's and the fitted constants.
    history : list of (evaluation, cost, elapsed [s])
        One entry per evaluation at a trial point (not those of the Jacobian).
    status, message : int, str
        ``scipy.optimize.least_squares``' (> 0: converged).
    evaluations, jacobians : int
    cost : float
        Final cost (half the sum of squared weighted residuals).
    """

    stall: object
    start: object
    free: Tuple[str, ...]
    bounds: Dict[str, Tuple[float, float]]
    before: Dict[str, Dict[str, float]]
    after: Dict[str, Dict[str, float]]
    history: list = field(default_factory=list)
    status: int = 0
    message: str = ''
    evaluations: int = 0
    jacobians: int = 0
    cost: float = math.nan

    @property
    def constants(self):
        """Return {name: fitted value} of the free constants."""
        return {name: getattr(self.stall, name) for name in self.free}


def check_free(free, bounds, start):
    """Return (free names, {name: (low, high)}); raise CalibrationError naming the constant."""
    free = tuple(free)
    if not free:
        raise CalibrationError('free: name at least one constant')
    for name in free:
        if name not in CONSTANT_NAMES:
            raise CalibrationError(f'free: unknown constant {name!r}: expected some of '
                                   f'{", ".join(CONSTANT_NAMES)}')
    if len(set(free)) != len(free):
        raise CalibrationError(f'free: {", ".join(free)} names a constant twice')
    chosen = {}
    for name in free:
        low, high = (bounds or {}).get(name, DEFAULT_BOUNDS[name])
        low, high = float(low), float(high)
        floor = (-math.inf if name in SIGNED_CONSTANTS else 0.0
                 if name in NONNEGATIVE_CONSTANTS else 1e-9)
        if not (math.isfinite(low) and math.isfinite(high) and floor <= low < high):
            raise CalibrationError(f'bounds of {name} = [{low}, {high}]: expected finite '
                                   f'{floor:g} <= low < high')
        value = getattr(start, name)
        if not low <= value <= high:
            raise CalibrationError(f'{name} = {value:g} (the start) lies outside its bounds '
                                   f'[{low:g}, {high:g}]')
        chosen[name] = (low, high)
    unknown = sorted(set(bounds or {}) - set(free))
    if unknown:
        raise CalibrationError(f'bounds given for {", ".join(unknown)}, which are not free')
    return free, chosen


def _check_frames(frames, table):
    frames = list(frames)
    if not frames:
        raise CalibrationError('no frames to calibrate on')
    names = [f.name for f in frames]
    if len(set(names)) != len(names):
        twice = sorted({n for n in names if names.count(n) > 1})
        raise CalibrationError(f'frame {twice[0]} is given twice')
    for frame in frames:
        low, high = frame.mach_span
        for mach in (low, high):
            error = table.mach_error(mach)
            if error is not None:
                raise CalibrationError(f'frame {frame.name}: {error}')
    return frames


def _check_weights(weights):
    weights = dict(DEFAULT_WEIGHTS if weights is None else weights)
    for key, value in weights.items():
        if key not in COEFFICIENTS:
            raise CalibrationError(f'weights: unknown coefficient {key!r}: expected some of '
                                   f'{", ".join(COEFFICIENTS)}')
        if not (math.isfinite(value) and value >= 0.0):
            raise CalibrationError(f'weights: {key} = {value} must be >= 0')
    if not any(weights.values()):
        raise CalibrationError('weights: at least one coefficient needs a weight > 0')
    return weights


def calibrate(frames, stall, free=DEFAULT_FREE, bounds=None, weights=None,
              sampling=Sampling(), max_evaluations=200, tolerance=1e-4, progress=None,
              objective='squares', restarts=0):
    """Fit the named constants of ``stall`` (StallParams) to the frames.

    Parameters
    ----------
    frames : sequence of Frame
    stall : StallParams
        The table and the start values of the constants (the others stay fixed).
    free : sequence of str
        Names among ``CONSTANT_NAMES``.
    bounds : dict, optional
        {name: (low, high)} for some free constants; ``DEFAULT_BOUNDS`` for the rest.
    weights : dict, optional
        {'lift', 'cm', 'cd': weight} of each coefficient's residuals (``DEFAULT_WEIGHTS``).
    sampling : Sampling
        Cycles and samples per cycle of the sinusoid frames.
    max_evaluations : int
        Evaluations of the residuals at trial points; the optimizer stopping there
        without meeting ``tolerance`` raises ``NotConvergedError``.
    tolerance : float
        ``ftol`` and ``xtol`` of ``least_squares`` (relative change of the cost, of the
        scaled constants).
    progress : callable, optional
        Called with (evaluation, cost, elapsed [s]) at every trial point.
    objective : {'squares', 'rms'}
        What is minimized (``OBJECTIVES``): the sum of the frames' squared weighted rms
        errors (the residuals model - data at every data point), or the sum of their
        weighted rms errors (one residual per frame and coefficient).
    restarts : int
        Restart ``least_squares`` from its result up to this many times while the cost
        still falls by more than ``tolerance`` (relative): the trust region shrinks on the
        model's piecewise-smooth residuals and can stop short; a restart opens it again.

    Returns
    -------
    Calibration
    """
    from scipy.optimize import least_squares
    frames = _check_frames(frames, stall.table)
    free, chosen = check_free(free, bounds, stall)
    weights = _check_weights(weights)
    if objective not in OBJECTIVES:
        raise CalibrationError(f'objective = {objective!r}: expected one of '
                               f'{", ".join(OBJECTIVES)}')
    if not (isinstance(restarts, int) and restarts >= 0):
        raise CalibrationError(f'restarts = {restarts!r} must be an int >= 0')
    if not (isinstance(max_evaluations, int) and max_evaluations >= 1):
        raise CalibrationError(f'max_evaluations = {max_evaluations!r} must be an int >= 1')
    low = np.array([chosen[n][0] for n in free])
    high = np.array([chosen[n][1] for n in free])
    span = high - low

    def with_values(x):
        return replace(stall, **{name: float(v) for name, v in zip(free, x)})

    def residuals(x):
        model = with_values(x)
        return np.concatenate([_frame_residuals(f, model, weights, sampling, objective)
                               for f in frames])

    history, started = [], time.monotonic()
    counts = {'jacobians': 0}

    def fun(x):
        r = residuals(x)
        cost = 0.5 * float(r @ r)
        history.append((len(history) + 1, cost, time.monotonic() - started))
        if progress is not None:
            progress(*history[-1])
        return r

    def jac(x):
        # Forward differences with steps of 1 % of each bound's span: the model switches
        # (onset, time-constant factors) at sample instants, so its residuals are
        # piecewise smooth; steps much smaller than the span would see the steps.
        counts['jacobians'] += 1
        r0 = residuals(x)
        columns = []
        for i in range(x.size):
            h = 0.01 * span[i]
            if x[i] + h > high[i]:
                h = -h
            moved = x.copy()
            moved[i] += h
            columns.append((residuals(moved) - r0) / h)
        return np.stack(columns, axis=1)

    x0 = np.array([getattr(stall, n) for n in free])
    evaluations, previous_cost = 0, math.inf
    for attempt in range(restarts + 1):
        result = least_squares(fun, x0, jac=jac, bounds=(low, high), x_scale=span,
                               ftol=tolerance, xtol=tolerance, gtol=tolerance,
                               max_nfev=max_evaluations, method='trf')
        evaluations += result.nfev
        if result.status <= 0:
            raise NotConvergedError(
                f'least_squares did not converge in {result.nfev} evaluations (status '
                f'{result.status}: {result.message}): allow more evaluations or free fewer '
                'constants')
        if result.cost >= previous_cost * (1.0 - tolerance):
            break
        x0, previous_cost = result.x, result.cost
    fitted = with_values(result.x)
    before = {f.name: frame_errors(f, stall, sampling) for f in frames}
    after = {f.name: frame_errors(f, fitted, sampling) for f in frames}
    return Calibration(fitted, stall, free, chosen, before, after, history, int(result.status),
                       str(result.message), evaluations, counts['jacobians'],
                       float(result.cost))


@dataclass
class CrossValidation:
    """Held-out errors of k-fold cross-validation by frame.

    Attributes
    ----------
    folds : list of tuple of str
        The frame names of each fold (each frame in exactly one).
    held_out : dict
        {frame name: {coefficient: rms}} under the constants fitted without its fold.
    calibrations : list of Calibration
        One per fold (fitted on the other folds).
    """

    folds: list
    held_out: Dict[str, Dict[str, float]]
    calibrations: list


def split_folds(names, k, seed):
    """Split frame names into k folds of near-equal size, shuffled by ``seed``."""
    names = list(names)
    if not (isinstance(k, int) and 2 <= k <= len(names)):
        raise CalibrationError(f'folds k = {k!r} must be an int in [2, {len(names)}] (the '
                               'number of frames)')
    order = np.random.default_rng(seed).permutation(len(names))
    return [tuple(names[i] for i in sorted(part)) for part in np.array_split(order, k)]


def cross_validate(frames, stall, k=5, seed=0, run=None, **options):
    """k-fold cross-validation by frame: fit on k - 1 folds, measure on the held-out one.

    ``options`` go to ``calibrate``. ``run`` (optional) maps the list of fold jobs
    ``(training frames, stall, options)`` to their Calibrations, e.g. a process pool's
    ``map`` over ``calibrate_job``; the default runs them one after the other.
    """
    frames = _check_frames(frames, stall.table)
    folds = split_folds([f.name for f in frames], k, seed)
    jobs = [([f for f in frames if f.name not in fold], stall, options) for fold in folds]
    calibrations = list((run or map)(calibrate_job, jobs))
    sampling = options.get('sampling', Sampling())
    held_out = {}
    for fold, calibration in zip(folds, calibrations):
        for frame in frames:
            if frame.name in fold:
                held_out[frame.name] = frame_errors(frame, calibration.stall, sampling)
    return CrossValidation(folds, held_out, calibrations)


def calibrate_job(job):
    """Run ``calibrate(frames, stall, **options)`` of a job tuple (for process pools)."""
    frames, stall, options = job
    return calibrate(frames, stall, **options)
