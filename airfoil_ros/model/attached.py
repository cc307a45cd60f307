# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Leishman-Nguyen state-space model of attached, compressible unsteady airloads.

Pure numpy/scipy (no ROS). The specification is ``doc/model.md``: Leishman &
Nguyen, AIAA J. 28(5), 1990, with the scan's transcription errors corrected.

Eight first-order states in the *lagged-angle* form ``z_i' = lam_i (z_i - v_i)``,
where ``v_i`` is the state's driving input (``alpha_34 = alpha + q/2``, ``alpha``
or ``q``). Each ``z_i`` is its input seen through a first-order lag, so when the
Mach number changes in time the lags carry over and only the explicit Mach
factors of the outputs change.

============  ==============  ==========  ===================================
state         meaning         input v_i   eigenvalue lam_i [1/s]
============  ==============  ==========  ===================================
circ_1        circulatory     alpha_34    -b1 beta^2 w
circ_2        lift lags       alpha_34    -b2 beta^2 w
nc_alpha      impulsive lift  alpha       -1 / (K_a T_I)
nc_q          impulsive lift  q           -1 / (K_q T_I)
nc_m_alpha_1  impulsive       alpha       -1 / (b3 K_aM T_I)
nc_m_alpha_2  moment          alpha       -1 / (b4 K_aM T_I)
circ_m_q      circ. moment    q           -b5 beta^2 w
nc_m_q        impulsive mom.  q           -1 / (K_qM T_I)
============  ==============  ==========  ===================================

``w = 2 V / c``, ``T_I = c / a``, the K's in ``decay_rates``. Stepping: exact
for the hold between samples (``lags.py``: first-order by default, cubic on
request), Mach frozen at each step's midpoint.

Units: SI and radians (REP 103). ``q = alpha_dot c / V`` is nondimensional,
distance ``S = 2 V t / c`` is in semichords, ``k = omega c / (2 V)``.
"""

from bisect import bisect_right
from dataclasses import dataclass, fields
from functools import partial
import math
from typing import Dict, Iterator, NamedTuple, Optional, Tuple, Union

from airfoil_ros.model.incompressible import jones_indicial, jones_matrices, theodorsen
from airfoil_ros.model.lags import (
    cubic_hold_weights, cubic_hold_weights_array, filter_lag, forced_lag, hold_weights,
    hold_weights_array, linear_recurrence, neighbour_slopes,
)
import numpy as np

__all__ = [
    'HOLDS', 'K_MAX', 'MACH_FLOOR', 'STATE_NAMES', 'AirfoilParams', 'Airloads', 'AttachedLags',
    'MachTable', 'Model', 'ModelInputError',
    'ModelState', 'ParameterError', 'frequency_response', 'indicial_response',
    'jones_indicial', 'jones_matrices', 'matrices', 'nondimensional_pitch_rate', 'simulate',
    'theodorsen',
]

STATE_NAMES = ('circ_1', 'circ_2', 'nc_alpha', 'nc_q', 'nc_m_alpha_1', 'nc_m_alpha_2',
               'circ_m_q', 'nc_m_q')

# Which input drives each state: 0 = alpha_34, 1 = alpha, 2 = q (the table above).
_DRIVER = (0, 0, 1, 2, 1, 1, 2, 2)
# v = S u maps u = [alpha, q] to the eight driving inputs (alpha_34 = alpha + q/2).
_INPUT_MAP = np.array([[1.0, 0.5], [1.0, 0.5], [1.0, 0.0], [0.0, 1.0],
                       [1.0, 0.0], [1.0, 0.0], [0.0, 1.0], [0.0, 1.0]])
# Samples per chunk in simulate(): bounds the working memory (about 2 MB a state array).
_CHUNK = 1 << 16
# Steps up to which AttachedLags.advance_run solves a run of equal steps with the
# powers of the decays (E^(k-j) at row k, column j: the index of the power, or
# _DENSE_STEPS, a zero, above the diagonal): faster than a recurrence there.
_DENSE_STEPS = 128
_TOEPLITZ = np.subtract.outer(np.arange(_DENSE_STEPS), np.arange(_DENSE_STEPS))
_TOEPLITZ[_TOEPLITZ < 0] = _DENSE_STEPS
# Step weights an AttachedLags keeps (per hold, midpoint Mach and step).
_WEIGHTS_CACHED = 8


# Lowest Mach number accepted: the noncirculatory terms scale as 1/M and cancel in
# floating point as M -> 0 (relative error about 1e-16 / M: 1e-13 at the floor;
# M = 1e-300 gives C_N ~ 1e282). M = 0.001 is 0.34 m/s at sea level.
MACH_FLOOR = 0.001
# Largest reduced frequency of frequency_response: the indicial functions are fitted
# for k up to about 1; the noncirculatory response grows as k, overflowing near 1e308.
K_MAX = 1000.0


# A float or an array of them (the functions that serve both the stepper and simulate).
FloatOrArray = Union[float, np.ndarray]


class ParameterError(ValueError):
    """An airfoil parameter is outside its valid range."""


class ModelInputError(ValueError):
    """An input sample (alpha, q, Mach, time) is outside its valid range."""


def _check_finite(name, value):
    array = np.asarray(value, dtype=float)
    if not np.all(np.isfinite(array)):
        bad = array[~np.isfinite(array)].flat[0] if array.ndim else float(array)
        raise ModelInputError(f'{name} = {bad} is not finite: expected a finite number')
    return array


@dataclass(frozen=True)
class MachTable:
    """A quantity measured against Mach number, linearly interpolated.

    Parameters
    ----------
    mach : tuple of float
        Strictly increasing Mach numbers inside (0, 1).
    value : tuple of float
        The quantity at each Mach number (same length, finite).
    """

    mach: Tuple[float, ...]
    value: Tuple[float, ...]

    def __post_init__(self):
        mach = tuple(float(m) for m in self.mach)
        value = tuple(float(v) for v in self.value)
        if len(mach) != len(value) or len(mach) < 2:
            raise ParameterError(
                f'a Mach table needs at least 2 (mach, value) pairs of equal length, '
                f'got {len(mach)} Mach numbers and {len(value)} values')
        for m in mach:
            if not 0.0 < m < 1.0:
                raise ParameterError(f'Mach table entry mach = {m} is outside (0, 1)')
        for low, high in zip(mach, mach[1:]):
            if not high > low:
                raise ParameterError(
                    f'Mach table must be strictly increasing: {high} follows {low}')
        for v in value:
            if not math.isfinite(v):
                raise ParameterError(f'Mach table value {v} is not finite')
        object.__setattr__(self, 'mach', mach)
        object.__setattr__(self, 'value', value)

    @classmethod
    def from_pairs(cls, pairs) -> 'MachTable':
        """Build from ``[(mach, value), ...]``."""
        pairs = list(pairs)
        return cls(tuple(p[0] for p in pairs), tuple(p[1] for p in pairs))

    def __call__(self, mach) -> FloatOrArray:
        """Interpolate linearly at ``mach`` (float or array); no extrapolation."""
        if isinstance(mach, float):
            i = min(max(bisect_right(self.mach, mach), 1), len(self.mach) - 1)
            m0, m1 = self.mach[i - 1], self.mach[i]
            v0, v1 = self.value[i - 1], self.value[i]
            return v0 + (v1 - v0) * (mach - m0) / (m1 - m0)
        return np.interp(mach, self.mach, self.value)


def _as_table_or_number(name, value, allow_none=False):
    if value is None and allow_none:
        return None
    if isinstance(value, MachTable):
        return value
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        if not math.isfinite(value):
            raise ParameterError(f'{name} = {value} is not finite')
        return float(value)
    try:
        return MachTable.from_pairs(value)
    except (TypeError, IndexError, ValueError) as error:
        if isinstance(error, ParameterError):
            raise ParameterError(f'{name}: {error}') from None
        raise ParameterError(
            f'{name} = {value!r}: expected a number or a list of (mach, value) pairs'
        ) from error


def _check_values(name, value, valid, expected):
    """Raise ParameterError naming the scalar or the table entry for which ``valid`` fails."""
    if isinstance(value, MachTable):
        for index, (mach, entry) in enumerate(zip(value.mach, value.value)):
            if not valid(entry):
                raise ParameterError(f'{name} table entry {index} (mach = {mach}): value '
                                     f'{entry} is outside {expected}')
    elif value is not None and not valid(value):
        raise ParameterError(f'{name} = {value} is outside {expected}')


@dataclass(frozen=True)
class AirfoilParams:
    """Airfoil, flow and indicial-function parameters (validated on construction).

    Parameters
    ----------
    chord : float
        Chord c [m], > 0.
    speed_of_sound : float
        Speed of sound a [m/s], > 0.
    cn_alpha : None, float or MachTable
        Lift-curve slope C_N_alpha [1/rad]. None: linear theory ``2 pi / beta``.
        A table (or a list of ``(mach, slope)`` pairs) of measured slopes is
        interpolated linearly in Mach.
    x_ac : float or MachTable
        Aerodynamic centre [fraction of chord from the leading edge].
    kr : float
        Factor on the noncirculatory time constants (0.75: the paper's 25 %
        reduction; 1: the theoretical values matching Lomax's initial slopes).
    a1, a2, b1, b2 : float
        Circulatory indicial lift ``1 - A1 exp(-b1 beta^2 S) - A2 exp(-b2 beta^2 S)``.
    a3, a4, b3, b4 : float
        Noncirculatory moment ``A3 exp(-t/(b3 K_aM T_I)) + A4 exp(-t/(b4 K_aM T_I))``.
    b5 : float
        Circulatory pitch-rate moment ``1 - exp(-b5 beta^2 S)``.
    mach_min, mach_max : float
        Mach range the model accepts [-], inside [0, 1]; Mach must also lie
        in [MACH_FLOOR, 1) and inside the range every table covers.
    """

    chord: float = 0.3
    speed_of_sound: float = 340.3
    cn_alpha: Optional[Union[float, MachTable]] = None
    x_ac: Union[float, MachTable] = 0.25
    kr: float = 0.75
    a1: float = 0.3
    a2: float = 0.7
    b1: float = 0.14
    b2: float = 0.53
    a3: float = 1.5
    a4: float = -0.5
    b3: float = 0.25
    b4: float = 0.1
    b5: float = 0.5
    mach_min: float = 0.0
    mach_max: float = 1.0

    def __post_init__(self):
        object.__setattr__(self, 'cn_alpha',
                           _as_table_or_number('cn_alpha', self.cn_alpha, allow_none=True))
        object.__setattr__(self, 'x_ac', _as_table_or_number('x_ac', self.x_ac))
        _check_values('cn_alpha', self.cn_alpha, lambda v: v > 0.0,
                      'the valid range (0, inf) [1/rad]: a lift slope is positive')
        _check_values('x_ac', self.x_ac, lambda v: 0.0 <= v <= 1.0,
                      'the valid range [0, 1] (fraction of the chord from the leading edge)')
        for item in fields(self):
            if item.name in ('cn_alpha', 'x_ac'):
                continue
            value = getattr(self, item.name)
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ParameterError(f'{item.name} = {value!r}: expected a number')
            if not math.isfinite(value):
                raise ParameterError(f'{item.name} = {value} is not finite')
            object.__setattr__(self, item.name, float(value))
        for name in ('chord', 'speed_of_sound', 'kr', 'b1', 'b2', 'b3', 'b4', 'b5'):
            if getattr(self, name) <= 0.0:
                raise ParameterError(f'{name} = {getattr(self, name)} must be > 0')
        if not 0.0 <= self.mach_min < self.mach_max <= 1.0:
            raise ParameterError(
                f'Mach limits [{self.mach_min}, {self.mach_max}] must satisfy '
                f'0 <= mach_min < mach_max <= 1')
        low, high = self.mach_range
        if not low < high:
            raise ParameterError(
                f'the Mach tables and limits leave no valid Mach range '
                f'(from {low} to {high})')

    def to_dict(self) -> Dict[str, object]:
        """Plain values (tables as ``{'mach': [...], 'value': [...]}``), e.g. for JSON."""
        values = {}
        for item in fields(self):
            value = getattr(self, item.name)
            if isinstance(value, MachTable):
                value = {'mach': list(value.mach), 'value': list(value.value)}
            values[item.name] = value
        return values

    @classmethod
    def from_dict(cls, values) -> 'AirfoilParams':
        """Inverse of ``to_dict``."""
        values = dict(values)
        for name in ('cn_alpha', 'x_ac'):
            if isinstance(values.get(name), dict):
                values[name] = MachTable(tuple(values[name]['mach']),
                                         tuple(values[name]['value']))
        return cls(**values)

    @property
    def mach_range(self) -> Tuple[float, float]:
        """(low, high): the Mach range covered by the floor, the limits and the tables.

        Closed at both ends, except at M = 1, which is excluded (``high == 1.0``
        means ``M < 1``).
        """
        low, high = max(self.mach_min, MACH_FLOOR), self.mach_max
        for table in (self.cn_alpha, self.x_ac):
            if isinstance(table, MachTable):
                low, high = max(low, table.mach[0]), min(high, table.mach[-1])
        return low, high

    def mach_error(self, mach) -> Optional[str]:
        """Return why the float ``mach`` is out of range, or None when it is valid."""
        low, high = self.mach_range
        if low <= mach <= high and mach < 1.0:
            return None
        upper = f'{high})' if high >= 1.0 else f'{high}]'
        return (f'mach = {mach} is outside the valid range [{low}, {upper} (the model needs '
                f'{MACH_FLOOR} <= M < 1, and the Mach tables and limits)')

    def check_mach(self, mach) -> np.ndarray:
        """Raise ModelInputError unless every ``mach`` is finite and in range."""
        array = _check_finite('mach', mach)
        low, high = self.mach_range
        bad = (array >= 1.0) | (array < low) | (array > high)
        if np.any(bad):
            raise ModelInputError(self.mach_error(
                float(array[bad].flat[0] if array.ndim else array)))
        return array

    def lift_slope(self, mach) -> FloatOrArray:
        """C_N_alpha at ``mach`` [1/rad] (float or array)."""
        if self.cn_alpha is None:
            return 2.0 * math.pi / (1.0 - mach * mach) ** 0.5
        if isinstance(self.cn_alpha, MachTable):
            return self.cn_alpha(mach)
        return self.cn_alpha + 0.0 * mach

    def aerodynamic_centre(self, mach) -> FloatOrArray:
        """x_ac at ``mach`` [fraction of chord] (float or array)."""
        if isinstance(self.x_ac, MachTable):
            return self.x_ac(mach)
        return self.x_ac + 0.0 * mach


def decay_rates(params, mach) -> Tuple[FloatOrArray, ...]:
    """Return the eight eigenvalues lam_i [1/s] at Mach ``mach`` (float or array).

    Only arithmetic operators are used, so this serves floats (the stepper) and
    arrays (``simulate``) alike. Time constants from doc/model.md:
    ``K_a = kr / ((1-M) + pi beta M^2 s)``, ``K_q = kr / ((1-M) + 2 pi beta M^2 s)``
    with ``s = A1 b1 + A2 b2``; ``K_aM = kr (A3 b4 + A4 b3) / (b3 b4 (1-M))``;
    ``K_qM = 7 kr / (15 (1-M) + 3 pi beta M^2 b5)``; ``T_I = c/a``; ``w = 2V/c``.

    Returns
    -------
    tuple of 8 floats or arrays
    """
    p = params
    beta2 = 1.0 - mach * mach
    beta = beta2 ** 0.5
    w = 2.0 * mach * p.speed_of_sound / p.chord
    t_i = p.chord / p.speed_of_sound
    s = p.a1 * p.b1 + p.a2 * p.b2
    m2 = mach * mach
    k_a = p.kr / ((1.0 - mach) + math.pi * beta * m2 * s)
    k_q = p.kr / ((1.0 - mach) + 2.0 * math.pi * beta * m2 * s)
    k_am = p.kr * (p.a3 * p.b4 + p.a4 * p.b3) / (p.b3 * p.b4 * (1.0 - mach))
    k_qm = p.kr * 7.0 / (15.0 * (1.0 - mach) + 3.0 * math.pi * beta * m2 * p.b5)
    return (-p.b1 * beta2 * w, -p.b2 * beta2 * w, -1.0 / (k_a * t_i), -1.0 / (k_q * t_i),
            -1.0 / (p.b3 * k_am * t_i), -1.0 / (p.b4 * k_am * t_i), -p.b5 * beta2 * w,
            -1.0 / (k_qm * t_i))


class Airloads(NamedTuple):
    """Airload coefficients (floats, or arrays from ``simulate``).

    Attributes
    ----------
    cn : normal force coefficient C_N [-]
    cm : quarter-chord pitching moment coefficient C_M [-], positive nose-up
    cc : chord force coefficient C_C [-], positive toward the leading edge
    cd : pressure drag coefficient C_D [-]
    """

    cn: float
    cm: float
    cc: float
    cd: float


# Airloads from a (cn, cm, cc, cd) tuple without NamedTuple's Python-level __new__ (the
# stepper builds one a step).
_new_loads = partial(tuple.__new__, Airloads)


def noncirculatory(params, z, alpha, q, inv_m, cn_alpha) -> Tuple[FloatOrArray, FloatOrArray]:
    """(C_N^I, C_M^I): the impulsive loads of the lags z at alpha, q and ``inv_m = 1/M``.

    With the circulatory pitch-rate moment ``-C_N_alpha z7 / 16`` in C_M^I. The
    (alpha - z3) etc. terms are the noncirculatory state derivatives, hence the
    direct feedthrough D: the impulsive normal force, and every moment term but
    the circulatory lift's (doc/model.md). Arithmetic only: floats or arrays.
    """
    p = params
    cn_i = 4.0 * inv_m * (alpha - z[2]) + inv_m * (q - z[3])
    cm_i = (-inv_m * (p.a3 * (alpha - z[4]) + p.a4 * (alpha - z[5]))
            - cn_alpha / 16.0 * z[6]
            - 7.0 / 12.0 * inv_m * (q - z[7]))
    return cn_i, cm_i


def lag_loads(params, z, alpha, q, mach, cn_alpha, x_ac, sin, cos) -> 'Airloads':
    """Airloads of the eight lags z at alpha, q, Mach (C_N_alpha, x_ac at that Mach).

    The output equations of the lagged-angle form (doc/model.md); arithmetic only,
    so z may hold floats or arrays (``sin``, ``cos``: math's or numpy's), and the
    parameters of ``params`` may be arrays of one value a section.
    """
    p = params
    alpha_e = p.a1 * z[0] + p.a2 * z[1]
    cn_c = cn_alpha * alpha_e
    cn_i, cm_i = noncirculatory(params, z, alpha, q, 1.0 / mach, cn_alpha)
    cn = cn_c + cn_i
    cm = (0.25 - x_ac) * cn_c + cm_i
    cc = cn_alpha * alpha_e * alpha_e
    return _new_loads((cn, cm, cc, cn * sin(alpha) - cc * cos(alpha)))


def nondimensional_pitch_rate(params, alpha_dot, mach) -> FloatOrArray:
    """Return ``q = alpha_dot c / V`` [-] with ``V = M a`` (alpha_dot in rad/s)."""
    return alpha_dot * params.chord / (mach * params.speed_of_sound)


def matrices(params, mach) -> Tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Linear model at fixed Mach: ``z' = A z + B u``, ``y = C z + D u``.

    States are the lagged angles z (doc/model.md), in the order of ``STATE_NAMES``,
    ``u = [alpha, q]``, ``y = [C_N, C_M]``; for coupling with structural equations.

    Returns
    -------
    A : (8, 8) ndarray [1/s], diagonal
    B : (8, 2) ndarray [1/s]
    C : (2, 8) ndarray [-]
    D : (2, 2) ndarray [-]
    """
    mach = float(params.check_mach(mach))
    p = params
    lam = np.array(decay_rates(p, mach))
    cna, xac, inv_m = p.lift_slope(mach), p.aerodynamic_centre(mach), 1.0 / mach
    a = np.diag(lam)
    b = -lam[:, None] * _INPUT_MAP
    c = np.array([
        [cna * p.a1, cna * p.a2, -4.0 * inv_m, -inv_m, 0.0, 0.0, 0.0, 0.0],
        [(0.25 - xac) * cna * p.a1, (0.25 - xac) * cna * p.a2, 0.0, 0.0,
         p.a3 * inv_m, p.a4 * inv_m, -cna / 16.0, 7.0 / 12.0 * inv_m]])
    d = np.array([[4.0 * inv_m, inv_m], [-(p.a3 + p.a4) * inv_m, -7.0 / 12.0 * inv_m]])
    return a, b, c, d


_MOTION_INPUTS = {
    # motion: u = [alpha, q] per unit amplitude, as a function of k
    'pitch': lambda k: (np.ones_like(k, dtype=complex), 2j * k),   # about c/4: q = 2 i k alpha
    'plunge': lambda k: (np.ones_like(k, dtype=complex), 0j * k),  # alpha = effective angle
    'alpha': lambda k: (np.ones_like(k, dtype=complex), 0j * k),
    'q': lambda k: (0j * k, np.ones_like(k, dtype=complex)),
}


def frequency_response(params, mach, k, motion='pitch') -> Tuple[np.ndarray, np.ndarray]:
    """Closed-form harmonic response ``H(i omega) = C (i omega I - A)^-1 B + D``.

    A is diagonal, so each state is one complex division. ``omega = k w``, w = 2V/c.

    Parameters
    ----------
    params : AirfoilParams
    mach : float
    k : array_like
        Reduced frequencies ``omega c / (2V)`` [-], >= 0.
    motion : {'pitch', 'plunge', 'alpha', 'q'}
        'pitch': about c/4 (q = 2 i k alpha); 'plunge': alpha is the effective
        angle, q = 0; 'alpha': alpha alone; 'q': q alone (per unit q).

    Returns
    -------
    cn, cm : complex ndarrays, per radian of alpha amplitude (per unit q for 'q');
        phase is the angle of the complex number (negative: lag).

    Examples
    --------
    At M = 0.5 the lift of a slow oscillation in alpha is the steady
    ``2 pi / beta``; at k = 0.1 it is smaller and lags by 14 degrees:

    >>> cn, cm = frequency_response(AirfoilParams(), 0.5, np.array([1e-6, 0.1]), 'alpha')
    >>> np.abs(cn).round(4).tolist(), round(2 * math.pi / math.sqrt(1 - 0.5 ** 2), 4)
    ([7.2552, 6.1824], 7.2552)
    >>> np.degrees(np.angle(cn)).round(1).tolist()
    [-0.0, -14.3]
    """
    if motion not in _MOTION_INPUTS:
        raise ModelInputError(
            f'motion = {motion!r} is not one of {sorted(_MOTION_INPUTS)}')
    k = _check_finite('k', k)
    if np.any(k < 0):
        raise ModelInputError(f'k = {k[k < 0].flat[0]} is negative: expected k >= 0')
    if np.any(k > K_MAX):
        raise ModelInputError(f'k = {k[k > K_MAX].flat[0]} is beyond the limit k <= {K_MAX:g} '
                              '(the indicial functions are fitted for k up to about 1)')
    a, b, c, d = matrices(params, mach)
    omega = k * 2.0 * float(mach) * params.speed_of_sound / params.chord
    alpha, q = _MOTION_INPUTS[motion](k)
    u = np.stack([alpha, q], axis=-1)                      # (..., 2)
    lam = np.diag(a)
    x = (u @ b.T) / (1j * omega[..., None] - lam)          # (..., 8), one division a state
    y = x @ c.T + u @ d.T
    return y[..., 0], y[..., 1]


def indicial_response(params, mach, s,
                      input='alpha') -> Tuple[np.ndarray, np.ndarray]:  # noqa: A002 (API)
    """Closed-form unit-step response from rest at distances ``s`` [semichords].

    Each lag answers a unit step of its input as ``z_i = v_i (1 - exp(lam_i t))``
    with ``t = s / w``.

    Parameters
    ----------
    input : {'alpha', 'q'}
        A unit step in alpha [rad] or in q [-].

    Returns
    -------
    cn, cm : ndarrays, per unit step
    """
    if input not in ('alpha', 'q'):
        raise ModelInputError(f"input = {input!r} is not 'alpha' or 'q'")
    s = _check_finite('s', s)
    if np.any(s < 0):
        raise ModelInputError(f's = {s[s < 0].flat[0]} is negative: expected s >= 0')
    mach = float(params.check_mach(mach))
    t = s / (2.0 * mach * params.speed_of_sound / params.chord)
    u = np.array([1.0, 0.0] if input == 'alpha' else [0.0, 1.0])
    v = _INPUT_MAP @ u
    lam = np.array(decay_rates(params, mach))
    z = v * -np.expm1(lam * t[..., None])
    zt = np.moveaxis(z, -1, 0)
    loads = lag_loads(params, zt, u[0], u[1], mach, params.lift_slope(mach),
                      params.aerodynamic_centre(mach), math.sin, math.cos)
    return loads.cn, loads.cm


class ModelState(NamedTuple):
    """What the stepper carries between steps: the lags and the last inputs."""

    z: Tuple[float, ...]
    alpha: float
    q: float
    mach: float


# ModelState from a (z, alpha, q, mach) tuple without NamedTuple's Python-level __new__.
_new_state = partial(tuple.__new__, ModelState)


_INITIAL = ('steady', 'rest')
# How the inputs vary between samples (``lags.py``): 'linear' is the first-order
# hold, 'cubic' the Hermite cubic of the end values and end rates.
HOLDS = ('linear', 'cubic')


def check_initial(initial: str) -> None:
    """Raise ModelInputError unless ``initial`` is one of 'steady', 'rest'."""
    if initial not in _INITIAL:
        raise ModelInputError(f'initial = {initial!r} is not one of {_INITIAL}')


def check_periods(periods: Union[int, float]) -> Union[int, float]:
    """Return ``periods`` (of ``Model.step``) if an integer >= 1 or a finite float > 0."""
    if not (isinstance(periods, int) and periods >= 1 or isinstance(periods, float)
            and 0.0 < periods < math.inf):
        raise ModelInputError(f'periods = {periods!r} must be an integer >= 1 or a '
                              'finite float > 0')
    return periods


def _initial_lags(initial, alpha, q):
    if initial == 'rest':
        return (0.0,) * 8
    drive = (alpha + 0.5 * q, alpha, q)
    return tuple(drive[i] for i in _DRIVER)


def _end_rates(name, rates):
    """Check an (alpha_dot, q_dot) pair of ``Model.step``; return it as floats."""
    try:
        alpha_dot, q_dot = rates
        alpha_dot, q_dot = float(alpha_dot), float(q_dot)
    except (TypeError, ValueError):
        raise ModelInputError(f'{name} = {rates!r}: expected a pair (alpha_dot [rad/s], '
                              'q_dot [1/s])') from None
    if not (math.isfinite(alpha_dot) and math.isfinite(q_dot)):
        raise ModelInputError(f'{name} = {rates!r} is not finite: expected finite rates')
    return alpha_dot, q_dot


class AttachedLags:
    """The eight lags of the attached model (``STATE_NAMES``), stepped exactly.

    ``Model`` adds the loads to it; the stall model adds its own lags. Parameters
    as ``Model``'s.

    Examples
    --------
    >>> lags = AttachedLags(AirfoilParams(), dt=0.001)
    >>> lags.advance(0.0, 0.0, 0.4)          # the first call sets the state
    (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    >>> round(lags.advance(0.01, 0.0, 0.4)[2], 6)   # nc_alpha: a lag of time c/a
    0.004165
    """

    def __init__(self, params: 'AirfoilParams', dt: float, initial: str = 'steady'):
        if not isinstance(params, AirfoilParams):
            raise ParameterError(f'params = {params!r}: expected an AirfoilParams')
        if not (isinstance(dt, (int, float)) and math.isfinite(dt) and dt > 0):
            raise ModelInputError(f'dt = {dt} must be a finite number > 0 [s]')
        check_initial(initial)
        self.params = params
        self.dt = float(dt)
        self.initial = initial
        self._weights = {}          # (hold, midpoint Mach, step) -> the 8 lags' weights
        self._last_key = self._last_weights = None      # the last of them
        self._mach_range = params.mach_range
        self._matrices = {}         # advance_run: (hold, Mach, step) -> (E, C)
        self._powers = None         # advance_run: (E, its powers)
        self.reset()

    def reset(self) -> None:
        """Forget the state: the next ``advance`` sets it again from ``initial``."""
        self._state = None

    @property
    def state(self) -> Optional[ModelState]:
        """ModelState, or None before the first step; assign one to restore it."""
        return self._state

    @state.setter
    def state(self, value):
        if value is None:
            self._state = None
            return
        value = _new_state((tuple(map(float, value.z)), float(value.alpha), float(value.q),
                            float(value.mach)))
        if len(value.z) != 8:
            raise ModelInputError(f'state has {len(value.z)} lags: expected 8')
        if not all(map(math.isfinite, value.z)):
            _check_finite('state', value.z)             # raises, naming the value
        self.check(value.alpha, value.q, value.mach)
        self._state = value

    def check(self, alpha: float, q: float, mach: float) -> None:
        """Raise ModelInputError unless the float inputs are finite and Mach in range."""
        if not (math.isfinite(alpha) and math.isfinite(q)):
            name, value = ('alpha', alpha) if not math.isfinite(alpha) else ('q', q)
            raise ModelInputError(f'{name} = {value} is not finite: expected a finite number')
        low, high = self._mach_range
        if not (low <= mach <= high and mach < 1.0):        # NaN too
            raise ModelInputError(self.params.mach_error(mach))

    def _step_weights(self, cubic, mach_mid, h):
        """Return the 8 lags' weights, flat: (E, P, Q) or (E, W0, W1, S0, S1), lag by lag.

        Cached per hold, Mach and step: a run of ticks alternating the holds (rates at
        some instants only) computes each once; the last one is checked first.
        """
        key = (cubic, mach_mid, h)
        if key == self._last_key:
            return self._last_weights
        weights = self._weights.get(key)
        if weights is None:
            if len(self._weights) >= _WEIGHTS_CACHED:
                self._weights.clear()
            lag_weights = cubic_hold_weights if cubic else hold_weights
            weights = self._weights[key] = tuple(
                weight for rate in decay_rates(self.params, mach_mid)
                for weight in lag_weights(rate, h))
        self._last_key, self._last_weights = key, weights
        return weights

    def advance(self, alpha: float, q: float, mach: float, periods: Union[int, float] = 1,
                start_rates: Optional[Tuple[float, float]] = None,
                end_rates: Optional[Tuple[float, float]] = None) -> Tuple[float, ...]:
        """Move the lags to the inputs (alpha, q, mach); return the eight new lags.

        Arguments as ``Model.step``'s. A bad input raises ModelInputError and
        leaves the state unchanged.
        """
        alpha, q, mach = float(alpha), float(q), float(mach)
        low, high = self._mach_range
        if not (math.isfinite(alpha) and math.isfinite(q) and low <= mach <= high
                and mach < 1.0):
            self.check(alpha, q, mach)                   # raises, naming the value
        state = self._state
        if start_rates is None and end_rates is None:
            if state is None:
                z = _initial_lags(self.initial, alpha, q)
            else:
                h = self.dt * (periods if type(periods) is int and periods >= 1
                               else check_periods(periods))
                (e0, p0, w0, e1, p1, w1, e2, p2, w2, e3, p3, w3, e4, p4, w4, e5, p5, w5,
                 e6, p6, w6, e7, p7, w7) = self._step_weights(False, 0.5 * (state.mach + mach),
                                                              h)
                z0, z1, z2, z3, z4, z5, z6, z7 = state.z
                alpha0, q0 = state.alpha, state.q
                # z_i = E z_i + P v_i(start) + Q v_i(end), v_i by _DRIVER: alpha_34 drives
                # lags 0-1, alpha 2, 4, 5, q 3, 6, 7 (unrolled: the stepper's hot path)
                a34_0, a34_1 = alpha0 + 0.5 * q0, alpha + 0.5 * q
                z = (e0 * z0 + p0 * a34_0 + w0 * a34_1, e1 * z1 + p1 * a34_0 + w1 * a34_1,
                     e2 * z2 + p2 * alpha0 + w2 * alpha, e3 * z3 + p3 * q0 + w3 * q,
                     e4 * z4 + p4 * alpha0 + w4 * alpha, e5 * z5 + p5 * alpha0 + w5 * alpha,
                     e6 * z6 + p6 * q0 + w6 * q, e7 * z7 + p7 * q0 + w7 * q)
        else:
            z = self._advance_cubic(state, alpha, q, mach, periods, start_rates, end_rates)
        self._state = _new_state((z, alpha, q, mach))
        return z

    def _advance_cubic(self, state, alpha, q, mach, periods, start_rates, end_rates):
        """``advance``'s lags under the cubic hold (L4) of lags.py, rates at both ends."""
        if start_rates is None or end_rates is None:
            raise ModelInputError('start_rates and end_rates go together: give both (cubic '
                                  'hold) or neither (first-order hold)')
        try:
            alpha_dot0, q_dot0 = start_rates
            alpha_dot1, q_dot1 = end_rates
            alpha_dot0, q_dot0 = float(alpha_dot0), float(q_dot0)
            alpha_dot1, q_dot1 = float(alpha_dot1), float(q_dot1)
            checked = math.isfinite(alpha_dot0 + q_dot0 + alpha_dot1 + q_dot1)
        except (TypeError, ValueError):
            checked = False
        if not checked:                 # raise naming the pair (or pass: a sum overflowed)
            alpha_dot0, q_dot0 = _end_rates('start_rates', start_rates)
            alpha_dot1, q_dot1 = _end_rates('end_rates', end_rates)
        if state is None:
            return _initial_lags(self.initial, alpha, q)
        h = self.dt * (periods if type(periods) is int and periods >= 1
                       else check_periods(periods))
        (e0, a0, b0, c0, d0, e1, a1, b1, c1, d1, e2, a2, b2, c2, d2, e3, a3, b3, c3, d3,
         e4, a4, b4, c4, d4, e5, a5, b5, c5, d5, e6, a6, b6, c6, d6, e7, a7, b7, c7,
         d7) = self._step_weights(True, 0.5 * (state.mach + mach), h)
        z0, z1, z2, z3, z4, z5, z6, z7 = state.z
        alpha0, q0 = state.alpha, state.q
        # z_i = E z_i + W0 v_i(start) + W1 v_i(end) + S0 h v_i'(start) + S1 h v_i'(end),
        # v_i by _DRIVER as in advance (alpha_34 = alpha + q/2 and its slope likewise)
        a34_0, a34_1 = alpha0 + 0.5 * q0, alpha + 0.5 * q
        sa0, sq0, sa1, sq1 = h * alpha_dot0, h * q_dot0, h * alpha_dot1, h * q_dot1
        s34_0, s34_1 = sa0 + 0.5 * sq0, sa1 + 0.5 * sq1
        return (e0 * z0 + a0 * a34_0 + b0 * a34_1 + c0 * s34_0 + d0 * s34_1,
                e1 * z1 + a1 * a34_0 + b1 * a34_1 + c1 * s34_0 + d1 * s34_1,
                e2 * z2 + a2 * alpha0 + b2 * alpha + c2 * sa0 + d2 * sa1,
                e3 * z3 + a3 * q0 + b3 * q + c3 * sq0 + d3 * sq1,
                e4 * z4 + a4 * alpha0 + b4 * alpha + c4 * sa0 + d4 * sa1,
                e5 * z5 + a5 * alpha0 + b5 * alpha + c5 * sa0 + d5 * sa1,
                e6 * z6 + a6 * q0 + b6 * q + c6 * sq0 + d6 * sq1,
                e7 * z7 + a7 * q0 + b7 * q + c7 * sq0 + d7 * sq1)

    def advance_run(self, alpha, q, mach, periods=1, rates=None) -> np.ndarray:
        """Move the lags through K instants as K calls of ``advance``; return the (K, 8) lags.

        One vectorized pass over the K steps, each with ``advance``'s exact weights
        for its hold at its midpoint Mach: ``z_k = E_k z_{k-1} + f_k``, the forcing
        ``f_k`` that of the first-order hold or of (L4) (``lags.py``). With one step
        length and one Mach number (a run of ordinary ticks) the weights are
        ``advance``'s, the forcings one product with them, and for runs up to
        ``_DENSE_STEPS`` the recurrence one product with the powers of E,
        ``z_k = E^k z_0 + sum_{j <= k} E^(k-j) f_j``; else
        ``lags.linear_recurrence``. Equal to the calls of ``advance`` to rounding.

        Parameters
        ----------
        alpha, q, mach : (K,) array_like
            The inputs at the K new instants [rad], [-], [-].
        periods : (K,) array_like, int or float
            Each step's ``periods`` (see ``Model.step``), > 0.
        rates : (K + 1, 2) array_like, optional
            (alpha_dot [rad/s], q_dot [1/s]) at the state's instant and at each new
            one, NaN where not known: a step whose two ends have rates takes the
            cubic hold, the others the first-order hold. Omitted: first order.

        Returns
        -------
        (K, 8) ndarray: the lags after each step, in the order of ``STATE_NAMES``.

        Raises
        ------
        ModelInputError
            A non-finite input, rate or period, or a Mach number out of range; the
            state is then unchanged.
        """
        count = np.size(alpha)
        # The driving inputs (alpha_34 = alpha + q/2, alpha, q) and their rates at the
        # state's instant and the K new ones, then the steps' periods: (K + 1, 7)
        ends = np.empty((count + 1, 7))
        try:
            ends[1:, 1], ends[1:, 2], ends[1:, 6] = alpha, q, periods
            ends[:, 4:6] = np.nan if rates is None else rates
        except ValueError:
            raise ModelInputError(
                f'alpha, q, periods and rates of shapes {np.shape(alpha)}, {np.shape(q)}, '
                f'{np.shape(periods)} and {np.shape(rates)}: expected (K,) arrays (periods: '
                f'or a number) and rates ({count + 1}, 2)') from None
        mach = np.asarray(mach, dtype=float)
        if mach.shape != (count,) or np.ndim(alpha) != 1:
            raise ModelInputError(f'alpha and mach of shapes {np.shape(alpha)} and '
                                  f'{mach.shape}: expected (K,) arrays')
        if not count:
            return np.empty((0, 8))
        # A few reductions check everything (NaN fails every comparison); the
        # checks that name the bad value run only when one fails.
        low, high = self._mach_range
        lowest, highest = mach.min(), mach.max()
        if not (lowest >= low and highest <= high and highest < 1.0):
            self.params.check_mach(mach)
        if not math.isfinite(ends[1:, 1:3].sum()):
            _check_finite('alpha and q', ends[1:, 1:3])
        shortest, longest = ends[1:, 6].min(), ends[1:, 6].max()
        if not (shortest > 0.0 and longest < math.inf):
            _check_finite('periods', ends[1:, 6])
            raise ModelInputError(f'periods = {shortest} must be > 0')
        if np.isinf(ends[:, 4:6]).any():
            raise ModelInputError('rates are infinite: expected finite rates, or NaN where '
                                  'not known')
        state = self._state
        if state is None and count:     # the first instant sets the state
            first = self.advance(float(ends[1, 1]), float(ends[1, 2]), float(mach[0]))
            rest = self.advance_run(ends[2:, 1], ends[2:, 2], mach[1:], ends[2:, 6],
                                    ends[1:, 4:6])
            return np.concatenate([np.array(first)[None], rest])
        ends[0, 1:3] = state.alpha, state.q
        ends[:, 0] = ends[:, 1] + 0.5 * ends[:, 2]
        ends[:, 3] = ends[:, 4] + 0.5 * ends[:, 5]
        known = ~np.isnan(ends[:, 3])
        cubic = known[:-1] & known[1:]
        z0 = np.array(state.z)
        if lowest == highest == state.mach and shortest == longest:
            decay, forcing = self._constant_forcing(cubic, ends, state.mach,
                                                    self.dt * float(shortest))
            z = self._constant_run(decay, forcing, z0, (state.mach, self.dt * float(shortest)))
        else:
            mid = np.empty(count)
            mid[0], mid[1:] = state.mach, mach[:-1]
            mid = 0.5 * (mid + mach)
            decay, forcing = self._varying_forcing(cubic, ends, mid, self.dt * ends[1:, 6])
            z = linear_recurrence(decay, forcing, z0, block=max(math.isqrt(count), 1))
        self._state = ModelState(tuple(z[-1].tolist()), float(ends[-1, 1]),
                                 float(ends[-1, 2]), float(mach[-1]))
        return z

    def _constant_forcing(self, cubic, ends, mid, h):
        """Return E (8,) and the forcings f (K, 8) of steps ``h`` at Mach ``mid``.

        ``f = [ends_{k-1}, ends_k] @ C``: C (12, 8) holds each lag's weights of its
        driving input's value (and slope ``h v'``, cubic hold) at both ends.
        """
        every = cubic.all()
        holds = (True,) if every else (False, True) if cubic.any() else (False,)
        pairs = np.concatenate((ends[:-1, :6], ends[1:, :6]), axis=1)     # (K, 12)
        forcing = None
        for hold in holds:
            decay, coefficients = self._forcing_matrix(hold, mid, h)
            if hold:
                # (L4) of lags.py, with the slopes h v' of the driving inputs at both ends
                values = pairs if every else np.where(np.isnan(pairs), 0.0, pairs)
                hold_forcing = values @ coefficients
                forcing = (hold_forcing if forcing is None
                           else np.where(cubic[:, None], hold_forcing, forcing))
            else:
                forcing = pairs[:, (0, 1, 2, 6, 7, 8)] @ coefficients[(0, 1, 2, 6, 7, 8), :]
        return decay, forcing

    def _forcing_matrix(self, cubic, mach_mid, h):
        """Return E (8,) and C (12, 8) of ``_constant_forcing`` (cached per hold, Mach, step)."""
        key = (cubic, mach_mid, h)
        cached = self._matrices.get(key)
        if cached is None:
            weights = np.reshape(self._step_weights(cubic, mach_mid, h), (8, -1))  # (8, 3|5)
            coefficients = np.zeros((12, 8))
            lags = np.arange(8)
            driver = np.array(_DRIVER)
            coefficients[driver, lags] = weights[:, 1]
            coefficients[6 + driver, lags] = weights[:, 2]
            if cubic:
                coefficients[3 + driver, lags] = h * weights[:, 3]
                coefficients[9 + driver, lags] = h * weights[:, 4]
            if len(self._matrices) >= _WEIGHTS_CACHED:
                self._matrices.clear()
            cached = self._matrices[key] = weights[:, 0].copy(), coefficients
        return cached

    def _varying_forcing(self, cubic, ends, mid, h):
        """Return E and f, (K, 8) each, of steps ``h`` (K,) at midpoint Mach ``mid`` (K,)."""
        lam = np.stack(decay_rates(self.params, mid), axis=-1)
        steps = h[:, None]
        drive = ends[:, _DRIVER]
        decay, p, w = hold_weights_array(lam, steps)
        forcing = p * drive[:-1] + w * drive[1:]
        if cubic.any():
            # (L4) of lags.py, with the slopes h v' of the driving inputs at both ends
            decay, w0, w1, s0, s1 = cubic_hold_weights_array(lam, steps)
            slope = ends[:, 3 + np.array(_DRIVER)]
            cubic_forcing = (w0 * drive[:-1] + w1 * drive[1:]
                             + s0 * (steps * slope[:-1]) + s1 * (steps * slope[1:]))
            forcing = np.where(cubic[:, None], cubic_forcing, forcing)
        return decay, forcing

    def _constant_run(self, decay, forcing, z0, key):
        """Solve ``z_k = E z_{k-1} + f_k`` for a constant E (8,) from z0; (K, 8).

        ``key``: the (Mach, step) of E, for the cache of its powers.
        """
        count = forcing.shape[0]
        if count > _DENSE_STEPS:
            return linear_recurrence(np.broadcast_to(decay, forcing.shape), forcing, z0,
                                     block=math.isqrt(count))
        if self._powers is None or self._powers[0] != key:
            powers = np.zeros((8, _DENSE_STEPS + 1))        # E_i^n, n < _DENSE_STEPS; then 0
            powers[:, 0] = 1.0
            powers[:, 1:-1] = np.cumprod(np.broadcast_to(decay[:, None], (8, _DENSE_STEPS - 1)),
                                         axis=1)
            self._powers = key, powers
        # z_k = sum_{j <= k} E^(k-j) f_j, k = 0 .. K-1, with E z0 added to f_0
        forcing[0] += decay * z0
        toeplitz = self._powers[1][:, _TOEPLITZ[:count, :count]]          # (8, K, K)
        return np.matmul(toeplitz, forcing.T[:, :, None])[..., 0].T


def _drive_slopes(alpha_slope, q_slope):
    """Slopes of the driving inputs (alpha_34 = alpha + q/2, alpha, q); floats or arrays."""
    return alpha_slope + 0.5 * q_slope, alpha_slope, q_slope


class Model:
    """Exact fixed-step stepper of the model, for a node's tick loop.

    Parameters
    ----------
    params : AirfoilParams
    dt : float
        Step [s], > 0.
    initial : {'steady', 'rest'}
        On the first ``step``: 'steady' puts the lags in equilibrium with the
        first inputs; 'rest' starts them at zero, so the first sample acts as a step.

    Notes
    -----
    Each ``step`` integrates exactly for inputs varying linearly from the
    previous call's to this call's (first-order hold), or as the cubic of the
    end values and the end rates when ``start_rates`` and ``end_rates`` are given
    (cubic hold, ``lags.py``). Mach-dependent coefficients are frozen at the
    step's midpoint Mach and cached while Mach and the step do not change; the
    outputs use the Mach of the new instant. Pure Python floats: eight states
    are faster without numpy's call overhead.

    Examples
    --------
    alpha ramped from 0 to 0.01 rad over one 1 ms step at M = 0.4, then held:
    the noncirculatory lift comes first, then the circulatory lift builds toward
    ``C_N_alpha alpha`` with ``C_N_alpha = 2 pi / beta``:

    >>> model = Model(AirfoilParams(), dt=0.001, initial='rest')
    >>> model.step(0.0, 0.0, 0.4).cn
    0.0
    >>> loads = model.step(0.01, 0.0, 0.4)
    >>> round(loads.cn, 4), round(loads.cm, 4)
    (0.0679, -0.0087)
    >>> for _ in range(2000):
    ...     loads = model.step(0.01, 0.0, 0.4)
    >>> round(loads.cn / 0.01, 4), round(2 * math.pi / math.sqrt(1 - 0.4 ** 2), 4)
    (6.8555, 6.8555)
    """

    def __init__(self, params: 'AirfoilParams', dt: float, initial: str = 'steady'):
        self.lags = AttachedLags(params, dt, initial)
        self._output_key = None
        self._output_coefficients = None

    @property
    def params(self) -> 'AirfoilParams':
        """Airfoil parameters (an AirfoilParams)."""
        return self.lags.params

    @property
    def initial(self) -> str:
        """'steady' or 'rest': the state the first ``step`` sets."""
        return self.lags.initial

    @property
    def dt(self) -> float:
        """Step [s]; assign to change the rate (the state carries over)."""
        return self.lags.dt

    @dt.setter
    def dt(self, value):
        self.lags.dt = float(value)

    def reset(self) -> None:
        """Forget the state: the next ``step`` sets it again from ``initial``."""
        self.lags.reset()

    @property
    def state(self) -> Optional[ModelState]:
        """ModelState, or None before the first step; assign one to restore it."""
        return self.lags.state

    @state.setter
    def state(self, value):
        self.lags.state = value

    def _outputs_at(self, mach):
        if mach != self._output_key:
            self._output_coefficients = (self.params.lift_slope(mach),
                                         self.params.aerodynamic_centre(mach))
            self._output_key = mach
        return self._output_coefficients

    def step(self, alpha: float, q: float, mach: float, periods: Union[int, float] = 1,
             start_rates: Optional[Tuple[float, float]] = None,
             end_rates: Optional[Tuple[float, float]] = None) -> Airloads:
        """Advance ``periods * dt`` to inputs (alpha, q, mach); return the new loads.

        Parameters
        ----------
        alpha : float
            Angle of attack [rad] at the new instant.
        q : float
            Nondimensional pitch rate alpha_dot c / V [-] at the new instant.
        mach : float
            Mach number [-] at the new instant.
        periods : int or float
            Steps of ``dt`` to advance in one exact step (a node catching up
            missed ticks); inputs vary linearly across the whole interval. A
            float > 0 advances a fraction or non-integer multiple of ``dt`` (a
            stamped instant of the grid before a rate change).
        start_rates, end_rates : (float, float), optional
            ``(alpha_dot [rad/s], q_dot [1/s])``, the time derivatives of alpha
            and q at the previous instant and at the new one. Given (both), the
            step is exact for inputs varying as the cubic of the end values and
            these rates (cubic hold: fourth order in the step at constant Mach;
            second when Mach varies, the lags' decay rates being frozen at the
            step's midpoint Mach); omitted, as the
            straight line between the end values (first-order hold). Note
            ``alpha_dot = q V / c`` only for pitch about the quarter chord: a
            plunge or another pitch axis adds to alpha_dot (``kinematics.py``).

        Returns
        -------
        Airloads at the new instant. The first call only sets the state.

        Raises
        ------
        ModelInputError
            Non-finite input or Mach out of range; the state is unchanged.
        """
        lags = self.lags
        z = lags.advance(alpha, q, mach, periods, start_rates, end_rates)
        state = lags._state
        cn_alpha, x_ac = self._outputs_at(state.mach)
        return lag_loads(self.params, z, state.alpha, state.q, state.mach, cn_alpha, x_ac,
                         math.sin, math.cos)

    def step_run(self, alpha, q, mach, periods=1, rates=None) -> Airloads:
        """Advance through K instants as K calls of ``step``; return their loads.

        Vectorized over the K instants (``AttachedLags.advance_run``): a replay's
        run of ordinary ticks, or the re-steps of a correction, in one pass; equal
        to the calls of ``step`` to rounding.

        Parameters
        ----------
        alpha, q, mach : (K,) array_like
            The inputs at the K new instants [rad], [-], [-].
        periods : (K,) array_like, int or float
            Each step's ``periods``.
        rates : (K + 1, 2) array_like, optional
            (alpha_dot [rad/s], q_dot [1/s]) at the state's instant and at each new
            one, NaN where not known; where both ends of a step have them it takes
            the cubic hold (``step``'s ``start_rates``, ``end_rates``).

        Returns
        -------
        Airloads of (K,) arrays: the loads at each new instant.

        Raises
        ------
        ModelInputError
            As ``step``; the state is then unchanged.

        Examples
        --------
        Five steps at once are five calls of ``step``:

        >>> alpha = 0.01 * np.arange(1.0, 6.0)
        >>> one, run = (Model(AirfoilParams(), dt=0.001) for _ in range(2))
        >>> one.step(0.0, 0.0, 0.4).cn == run.step(0.0, 0.0, 0.4).cn
        True
        >>> cn = [one.step(a, 0.0, 0.4).cn for a in alpha]
        >>> bool(np.allclose(run.step_run(alpha, np.zeros(5), np.full(5, 0.4)).cn, cn,
        ...                  rtol=1e-14, atol=1e-15))
        True
        """
        z = self.lags.advance_run(alpha, q, mach, periods, rates).T
        alpha, q, mach = (np.asarray(x, dtype=float) for x in (alpha, q, mach))
        return lag_loads(self.params, z, alpha, q, mach, self.params.lift_slope(mach),
                         self.params.aerodynamic_centre(mach), np.sin, np.cos)


def check_samples(params, t, alpha, q,
                  mach) -> Tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Check ``simulate``'s sample arrays; return (t, alpha, q, mach) as float arrays.

    alpha and q are broadcast to t's shape; mach stays a 0-d array when constant.
    Raises ModelInputError naming the first bad value.
    """
    t = _check_finite('t', t)
    alpha = _check_finite('alpha', alpha)
    q = _check_finite('q', q)
    if t.ndim != 1 or t.size < 1:
        raise ModelInputError(f't has shape {t.shape}: expected a 1-D array of samples')
    mach = params.check_mach(mach)
    for name, array in (('alpha', alpha), ('q', q), ('mach', mach)):
        if array.ndim != 0 and array.shape != t.shape:
            raise ModelInputError(
                f'{name} has {array.size} samples but t has {t.size}: lengths must match')
    steps = np.diff(t)
    if np.any(steps <= 0):
        i = int(np.argmax(steps <= 0))
        raise ModelInputError(
            f't is not strictly increasing: t[{i + 1}] = {t[i + 1]} <= t[{i}] = {t[i]}')
    return t, np.broadcast_to(alpha, t.shape), np.broadcast_to(q, t.shape), mach


def _check_rates(t, hold, alpha_dot, q_dot):
    """Check ``simulate``'s hold and rate series; return (alpha_dot, q_dot), None or arrays."""
    if hold not in HOLDS:
        raise ModelInputError(f'hold = {hold!r} is not one of {HOLDS}')
    rates = []
    for name, rate in (('alpha_dot', alpha_dot), ('q_dot', q_dot)):
        if rate is not None:
            if hold != 'cubic':
                raise ModelInputError(f"{name} is only used by hold='cubic' (hold = {hold!r})")
            rate = _check_finite(name, rate)
            if rate.ndim != 0 and rate.shape != t.shape:
                raise ModelInputError(f'{name} has {rate.size} samples but t has {t.size}: '
                                      'lengths must match')
            rate = np.broadcast_to(rate, t.shape)
        rates.append(rate)
    return tuple(rates)


def simulate(params: 'AirfoilParams', t, alpha, q, mach, initial: str = 'steady',
             hold: str = 'linear', alpha_dot=None, q_dot=None) -> Airloads:
    """Solve the model over sample arrays, vectorized, as the stepper would.

    Equal to a loop of ``Model.step`` over the same samples (to rounding): exact
    integration between samples for the chosen hold, Mach coefficients frozen at
    each interval's midpoint. Works in chunks of ``_CHUNK`` samples, so memory
    beyond the inputs and the (4, N) result stays a few tens of megabytes.

    Parameters
    ----------
    params : AirfoilParams
    t : (N,) array_like
        Sample times [s], strictly increasing (need not be uniform).
    alpha : (N,) array_like or float
        Angle of attack [rad].
    q : (N,) array_like or float
        Nondimensional pitch rate [-].
    mach : (N,) array_like or float
        Mach number [-].
    initial : {'steady', 'rest'}
    hold : {'linear', 'cubic'}
        How the inputs vary between samples. 'linear' (first-order hold, error
        O(h^2) in the step h) is the default and what ``Model.step`` does
        without rates. 'cubic': the cubic of the end values and end rates
        (error O(h^4) at constant Mach; ``Model.step`` with ``start_rates`` and
        ``end_rates``): the rates are ``alpha_dot`` and ``q_dot`` where given,
        else from the neighbouring samples (``lags.neighbour_slopes``).
    alpha_dot : (N,) array_like, optional
        d alpha / dt [rad/s] at the samples (cubic hold only). For pitch about
        the quarter chord it is ``q V / c``; a plunge adds to it.
    q_dot : (N,) array_like, optional
        d q / dt [1/s] at the samples (cubic hold only).

    Returns
    -------
    Airloads of (N,) arrays.

    Examples
    --------
    Harmonic pitch about c/4 at M = 0.4, k = 0.1, 100 samples a cycle: the
    first-order hold is off the closed form by about 2e-4 of the amplitude, the
    cubic hold (rates from the samples) by about 3e-7:

    >>> params, mach, k = AirfoilParams(), 0.4, 0.1
    >>> omega = 2 * k * mach * params.speed_of_sound / params.chord
    >>> t = np.arange(0.0, 2.0, 2 * math.pi / omega / 100)
    >>> alpha = 0.01 * np.sin(omega * t)
    >>> q = nondimensional_pitch_rate(params, 0.01 * omega * np.cos(omega * t), mach)
    >>> cn_exact = np.imag(frequency_response(params, mach, k)[0] * 0.01
    ...                    * np.exp(1j * omega * t))
    >>> late = t > 1.0                  # once the start-up transient has decayed
    >>> for hold in ('linear', 'cubic'):
    ...     cn = simulate(params, t, alpha, q, mach, hold=hold).cn
    ...     error = np.abs(cn - cn_exact)[late].max() / np.abs(cn_exact).max()
    ...     print(hold, f'{error:.0e}')
    linear 2e-04
    cubic 3e-07
    """
    check_initial(initial)
    t, alpha, q, mach = check_samples(params, t, alpha, q, mach)
    rates = _check_rates(t, hold, alpha_dot, q_dot)
    out = np.empty((4, t.size))
    for samples, z in lag_chunks(params, t, alpha, q, mach, initial, hold, rates):
        m = float(mach) if mach.ndim == 0 else mach[samples]
        loads = lag_loads(params, z, alpha[samples], q[samples], m, params.lift_slope(m),
                          params.aerodynamic_centre(m), np.sin, np.cos)
        for row, value in zip(out[:, samples], loads):
            row[...] = value
    return Airloads(*out)


def _interval_slopes(t, v, rate, start, stop):
    """Slopes (s0, s1) of intervals start..stop-1: from ``rate`` if given, else samples."""
    if rate is not None:
        h = t[start + 1:stop + 1] - t[start:stop]
        return h * rate[start:stop], h * rate[start + 1:stop + 1]
    # The stencils of these intervals reach one sample beyond them on each side.
    low, high = max(start - 1, 0), min(stop + 2, t.size)
    s0, s1 = neighbour_slopes(t[low:high], v[low:high])
    return s0[start - low:stop - low], s1[start - low:stop - low]


def lag_chunks(params, t, alpha, q, mach, initial, hold='linear',
               rates=(None, None)) -> Iterator[Tuple[slice, np.ndarray]]:
    """Yield ``(samples, z)``: the eight lags (8, n) at the slice ``samples`` of t.

    The inputs are ``simulate``'s, already checked (``check_samples``); ``rates``
    is (alpha_dot, q_dot), each None or an (N,) array (cubic hold only). The
    first chunk is the initial sample, then chunks of up to ``_CHUNK`` samples
    in order.
    """
    n = t.size
    steps = np.diff(t)
    cubic = hold == 'cubic'
    constant = mach.ndim == 0 and (n < 2 or np.ptp(steps) <= 1e-9 * steps.mean())
    if constant and n > 1:
        h = (t[-1] - t[0]) / (n - 1)
        weights = [(cubic_hold_weights if cubic else hold_weights)(rate, h)
                   for rate in decay_rates(params, float(mach))]
    mach_samples = np.broadcast_to(mach, t.shape)
    z_last = np.array(_initial_lags(initial, float(alpha[0]), float(q[0])))
    yield slice(0, 1), z_last[:, None]
    for start in range(0, n - 1, _CHUNK):
        # Intervals start .. stop-1 produce samples start+1 .. stop.
        stop = min(start + _CHUNK, n - 1)
        span = slice(start, stop + 1)
        drive = (alpha[span] + 0.5 * q[span], alpha[span], q[span])
        if not constant:
            mid = 0.5 * (mach_samples[start:stop] + mach_samples[start + 1:stop + 1])
            lanes = decay_rates(params, mid)
        if not cubic and constant:
            z = np.stack([filter_lag(weights[i], drive[d], z_last[i])
                          for i, d in enumerate(_DRIVER)])
        elif not cubic:
            # Lag by lag: contiguous columns, and each lag's weights take one branch.
            z = np.empty((8, stop - start))
            for i, d in enumerate(_DRIVER):
                decay, hold_w, ramp = hold_weights_array(lanes[i], steps[start:stop])
                forcing = hold_w * drive[d][:-1]
                forcing += ramp * drive[d][1:]
                z[i] = linear_recurrence(decay, forcing, z_last[i])
        else:
            # (L4) of lags.py: the forcing of each lag from its end values and slopes
            slopes = [_drive_slopes(*ends) for ends in zip(
                _interval_slopes(t, alpha, rates[0], start, stop),
                _interval_slopes(t, q, rates[1], start, stop))]
            if constant:
                z = np.stack([forced_lag(weights[i][0], weights[i][1] * drive[d][:-1]
                                         + weights[i][2] * drive[d][1:]
                                         + weights[i][3] * slopes[0][d]
                                         + weights[i][4] * slopes[1][d], z_last[i])
                              for i, d in enumerate(_DRIVER)])
            else:
                e, w0, w1, s0, s1 = cubic_hold_weights_array(np.stack(lanes, axis=-1),
                                                             steps[start:stop, None])
                v = np.stack([drive[d] for d in _DRIVER], axis=-1)
                slope0 = np.stack([slopes[0][d] for d in _DRIVER], axis=-1)
                slope1 = np.stack([slopes[1][d] for d in _DRIVER], axis=-1)
                z = forced_lag(e, w0 * v[:-1] + w1 * v[1:] + s0 * slope0 + s1 * slope1,
                               z_last).T
        z_last = z[:, -1]
        yield slice(start + 1, stop + 1), z
