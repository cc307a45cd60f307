# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Static airfoil tables and the Beddoes-Leishman quantities derived from them.

Pure numpy (no ROS). ``AirfoilTable.load(path)`` reads one of three formats:

YAML (``.yaml``/``.yml``)::

    name: NACA 0012                  # free text
    source: where the numbers come from
    mach_range: [0.25, 0.35]         # optional, see below
    linear_range_deg: [-8, 8]        # optional: where C_N_alpha is fitted
    polars:                          # one polar, or one per Mach number
      - mach: 0.3
        alpha_deg: [...]             # strictly increasing [deg]
        cl: [...]
        cd: [...]
        cm: [...]                    # quarter chord, nose up positive

CSV (``.csv``): ``#`` comment lines, then a header naming the columns
``alpha_deg, cl, cd, cm`` and optionally ``mach`` (one polar per distinct Mach,
rows of a polar consecutive). Comment lines ``# mach_range: 0.25 0.35`` and
``# linear_range_deg: -8 8`` set the options.

OpenFAST AeroDyn airfoil file (``.dat``, the format of AeroDyn 15's
``AFNames``): ``value  Key  ! comment`` lines; ``InCol_Alfa``, ``InCol_Cl``,
``InCol_Cd``, ``InCol_Cm`` (0 = no moment column) select the columns; the one
table (``NumTabs = 1``) follows ``NumAlf``. Its unsteady-aerodynamics block, if
present, is ignored: everything is derived from the polar.

Plausibility: angles within +-180 deg, every coefficient within +-10 (``COEFFICIENT_LIMIT``)
and a fitted C_N_alpha of at most 100 /rad; a table outside these is refused, naming
the value and the limit. Large tables load at numpy speed (a 10^6-row CSV in ~3 s on a
2-core VM: ``airfoil-ros bench --table``).

Mach validity: several polars cover the Mach range from the first to the last
(quantities are interpolated linearly in Mach between them). A single polar
applies at every Mach in ``mach_range`` (default: any Mach) without scaling.

Derived per polar (Leishman & Beddoes 1989, J. AHS 34(3), the "static" part of
the model; the same definitions as OpenFAST UnsteadyAero's airfoil inputs):

- ``C_N = C_L cos a + C_D sin a``, ``C_C = C_L sin a - C_D cos a``.
- ``C_N_alpha``, ``alpha0``: least-squares line ``C_N = C_N_alpha (a - alpha0)``
  over ``linear_range_deg`` (default: +-6 deg about the zero crossing of C_L).
- ``f(a)``: Kirchhoff inversion ``C_N = C_N_alpha (a - alpha0) ((1 + sqrt f) / 2)^2``,
  i.e. ``f = (2 sqrt(C_N / (C_N_alpha (a - alpha0))) - 1)^2`` clipped to [0, 1]
  (f = 0 where the ratio is below 1/4 or negative, f = 1 at alpha0).
- ``C_N1`` (``C_N2``): the static C_N where f first falls to 0.7 above (below)
  alpha0, OpenFAST's definition of alpha1 (alpha2); +inf (-inf) when f stays above.
- ``C_d0 = C_D(alpha0)``, ``C_m0 = C_M(alpha0)``.
- ``K0, K1, K2``: least-squares fit of the centre of pressure aft of the quarter
  chord, ``C_m0 - C_M = C_N (K0 + K1 (1 - f) + K2 sin(pi f^2))`` (Leishman &
  Beddoes 1989; OpenFAST ``x_cp_hat`` with k3 = 2).
- Residuals ``dC_N(a)``, ``dC_M(a)``: what the Kirchhoff forms above miss of the
  table (zero where f is not clipped and the fit is exact). The stall model adds
  them, so that in steady flow it returns the table itself.
"""

from array import array
from bisect import bisect_right
from dataclasses import dataclass
import math
from pathlib import Path
import re
from typing import Optional, Tuple
import warnings

from airfoil_ros.model.attached import ModelInputError, ParameterError
import numpy as np

__all__ = ['AirfoilTable', 'Polar', 'TableError', 'TableWarning', 'ONSET_F']

# f at the stall angles alpha1, alpha2 (OpenFAST UnsteadyAero's definition).
ONSET_F = 0.7
_MIN_POINTS = 5
_DEFAULT_LINEAR_HALF_WIDTH_DEG = 6.0
# Plausibility limits of a static 2-D polar: no section reaches |C| = 10 (a flat plate
# gives C_D ~ 2 at 90 deg, high-lift sections C_L ~ 4-5), angles span one turn at most
# (AeroDyn tables run -180..180 deg), and a fitted slope above 100 /rad (16 times
# 2 pi) is the same limit as the ``cn_alpha`` parameter of airloads_node.
COEFFICIENT_LIMIT = 10.0
ALPHA_LIMIT_DEG = 180.0
CN_ALPHA_LIMIT = 100.0


class TableError(ParameterError):
    """An airfoil table is malformed (the message names the value and the limit)."""


class TableWarning(UserWarning):
    """An airfoil table is usable but inconsistent in a way worth checking."""


def _finite_array(name, values, mach):
    try:
        array = np.asarray(values, dtype=float)
    except (TypeError, ValueError) as error:
        raise TableError(f'polar at mach = {mach}: {name} is not a list of numbers') from error
    if array.ndim != 1:
        raise TableError(f'polar at mach = {mach}: {name} must be a 1-D list, '
                         f'got shape {array.shape}')
    return array


def _polar_mach(mach):
    if mach is None:
        return None
    try:
        value = float(mach)
    except (TypeError, ValueError) as error:
        raise TableError(f'polar mach = {mach!r} is not a number') from error
    if not 0.0 <= value <= 1.0:
        raise TableError(f'polar mach = {value}: expected 0 <= mach <= 1')
    return value


def _check_plausible(alpha_deg, columns, label):
    worst = int(np.argmax(np.abs(alpha_deg)))
    if abs(alpha_deg[worst]) > ALPHA_LIMIT_DEG:
        raise TableError(f'polar at mach = {label}: alpha = {alpha_deg[worst]} deg (row '
                         f'{worst}) is outside [-{ALPHA_LIMIT_DEG:g}, {ALPHA_LIMIT_DEG:g}] deg')
    for name, column in columns.items():
        worst = int(np.argmax(np.abs(column)))
        if abs(column[worst]) > COEFFICIENT_LIMIT:
            raise TableError(f'polar at mach = {label}: {name} = {column[worst]:.6g} at alpha '
                             f'= {alpha_deg[worst]} deg is implausible: |{name}| must be <= '
                             f'{COEFFICIENT_LIMIT:g}')


def _mach_range(mach_range):
    if mach_range is None:
        return 0.0, 1.0
    try:
        low, high = (float(x) for x in mach_range)
    except (TypeError, ValueError) as error:
        raise TableError(f'mach_range = {mach_range!r}: expected [low, high] with '
                         '0 <= low < high <= 1') from error
    if not 0.0 <= low < high <= 1.0:
        raise TableError(f'mach_range = [{low}, {high}]: expected 0 <= low < high <= 1')
    return low, high


@dataclass(frozen=True, eq=False)
class Polar:
    """One static polar and its derived Beddoes-Leishman quantities.

    Attributes
    ----------
    mach : float or None
        Mach number of the measurement [-] (None: unspecified).
    alpha : ndarray
        Angles of attack [rad], strictly increasing.
    cl, cd, cm : ndarray
        Static lift, drag and quarter-chord moment coefficients [-].
    cn, cc : ndarray
        Normal and chord force coefficients [-].
    cn_alpha, alpha0 : float
        Fitted normal-force slope [1/rad] and zero-lift angle [rad].
    f : ndarray
        Kirchhoff separation point [-] in [0, 1].
    cn1, cn2 : float
        Critical C_N of leading-edge separation above and below alpha0 [-].
    cd0, cm0 : float
        C_D and C_M at alpha0 [-].
    k0, k1, k2 : float
        Centre-of-pressure fit [fraction of chord aft of c/4].
    dcn, dcm : ndarray
        Residuals of the Kirchhoff forms against the table [-].
    alpha_deg : ndarray
        The angles as given [deg] (kept exactly, for ``to_dict``).
    linear_range_deg : (float, float)
        Where C_N_alpha was fitted [deg].
    linear_rms : float
        Rms residual of the linear fit over the linear range [-].
    cl_alpha : float
        Slope of C_L over the same range [1/rad] (for the consistency check).
    """

    mach: Optional[float]
    alpha: np.ndarray
    cl: np.ndarray
    cd: np.ndarray
    cm: np.ndarray
    cn: np.ndarray
    cc: np.ndarray
    cn_alpha: float
    alpha0: float
    f: np.ndarray
    cn1: float
    cn2: float
    cd0: float
    cm0: float
    k0: float
    k1: float
    k2: float
    dcn: np.ndarray
    dcm: np.ndarray
    alpha_deg: np.ndarray
    linear_range_deg: Tuple[float, float]
    linear_rms: float
    cl_alpha: float

    @classmethod
    def from_arrays(cls, alpha_deg, cl, cd, cm, mach=None, linear_range_deg=None):
        """Validate the columns and derive everything (see the module docstring)."""
        mach = _polar_mach(mach)
        label = 'unspecified' if mach is None else mach
        alpha_deg = _finite_array('alpha_deg', alpha_deg, label)
        columns = {'cl': _finite_array('cl', cl, label), 'cd': _finite_array('cd', cd, label),
                   'cm': _finite_array('cm', cm, label)}
        n = alpha_deg.size
        if n < _MIN_POINTS:
            raise TableError(f'polar at mach = {label} has {n} points: '
                             f'at least {_MIN_POINTS} are needed')
        for name, column in columns.items():
            if column.size != n:
                raise TableError(f'polar at mach = {label}: {name} has {column.size} values '
                                 f'but alpha_deg has {n}')
        for name, column in [('alpha_deg', alpha_deg)] + list(columns.items()):
            bad = ~np.isfinite(column)
            if np.any(bad):
                i = int(np.argmax(bad))
                where = f'row {i}' if name == 'alpha_deg' else f'alpha = {alpha_deg[i]} deg'
                raise TableError(f'polar at mach = {label}: {name} = {column[i]} at {where} '
                                 'is not finite')
        _check_plausible(alpha_deg, columns, label)
        steps = np.diff(alpha_deg)
        if np.any(steps <= 0):
            i = int(np.argmax(steps <= 0))
            raise TableError(
                f'polar at mach = {label}: alpha must be strictly increasing, but '
                f'alpha = {alpha_deg[i + 1]} deg (row {i + 1}) follows {alpha_deg[i]} deg')
        alpha = np.radians(alpha_deg)
        cl, cd, cm = columns['cl'], columns['cd'], columns['cm']
        cn = cl * np.cos(alpha) + cd * np.sin(alpha)
        cc = cl * np.sin(alpha) - cd * np.cos(alpha)

        low, high = _linear_range(alpha_deg, cl, linear_range_deg, label)
        inside = (alpha_deg >= low) & (alpha_deg <= high)
        if np.count_nonzero(inside) < 3:
            raise TableError(
                f'polar at mach = {label}: the linear range [{low}, {high}] deg holds '
                f'{np.count_nonzero(inside)} points: at least 3 are needed')
        slope, intercept = np.polyfit(alpha[inside], cn[inside], 1)
        if not 0 < slope <= CN_ALPHA_LIMIT:
            raise TableError(f'polar at mach = {label}: fitted C_N_alpha = {slope:.4g} /rad '
                             f'over the linear range must be > 0 and <= {CN_ALPHA_LIMIT:g}')
        alpha0 = -intercept / slope
        linear_rms = float(np.sqrt(np.mean(
            (cn[inside] - slope * (alpha[inside] - alpha0)) ** 2)))
        cl_alpha = float(np.polyfit(alpha[inside], cl[inside], 1)[0])

        f = separation_point(cn, slope * (alpha - alpha0))
        cd0 = float(np.interp(alpha0, alpha, cd))
        cm0 = float(np.interp(alpha0, alpha, cm))
        cn1 = _critical_cn(alpha, cn, f, alpha0, above=True)
        cn2 = _critical_cn(alpha, cn, f, alpha0, above=False)
        basis = np.stack([np.ones_like(f), 1.0 - f, np.sin(math.pi * f * f)], axis=-1)
        (k0, k1, k2), *_ = np.linalg.lstsq(-cn[:, None] * basis, cm - cm0, rcond=1e-10)
        kirchhoff = slope * (alpha - alpha0) * ((1.0 + np.sqrt(f)) / 2.0) ** 2
        dcn = cn - kirchhoff
        dcm = cm - (cm0 - cn * (basis @ np.array([k0, k1, k2])))
        return cls(mach, alpha, cl, cd, cm, cn, cc,
                   float(slope), float(alpha0), f, cn1, cn2, cd0, cm0, float(k0), float(k1),
                   float(k2), dcn, dcm, alpha_deg, (float(low), float(high)),
                   linear_rms, cl_alpha)

    def to_dict(self):
        """Return the polar as given (plain lists), e.g. for JSON; ``from_dict`` inverts it."""
        return {'mach': self.mach, 'alpha_deg': self.alpha_deg.tolist(),
                'cl': self.cl.tolist(), 'cd': self.cd.tolist(), 'cm': self.cm.tolist(),
                'linear_range_deg': list(self.linear_range_deg)}

    @classmethod
    def from_dict(cls, values):
        """Rebuild a polar from ``to_dict``'s output (the derivation runs again)."""
        return cls.from_arrays(values['alpha_deg'], values['cl'], values['cd'], values['cm'],
                               values['mach'], values['linear_range_deg'])

    def consistency_warnings(self):
        """Return human-readable warnings about this polar (empty when it looks sound)."""
        label = 'unspecified' if self.mach is None else self.mach
        out = []
        if float(np.max(self.f)) < 0.99:
            out.append(f'polar at mach = {label}: f never reaches 1 (max {np.max(self.f):.3f}): '
                       'the fitted C_N_alpha is steeper than the table anywhere; '
                       'check linear_range_deg')
        span = float(np.ptp(self.cn)) or 1.0
        if self.linear_rms > 0.02 * span:
            out.append(f'polar at mach = {label}: the linear range is not linear '
                       f'(rms residual {self.linear_rms:.4f} > 2 % of the C_N span {span:.3f})')
        if abs(self.cl_alpha - self.cn_alpha) > 0.05 * self.cn_alpha:
            out.append(f'polar at mach = {label}: C_L_alpha = {self.cl_alpha:.3f} /rad is more '
                       f'than 5 % from C_N_alpha = {self.cn_alpha:.3f} /rad')
        if math.isinf(self.cn1):
            out.append(f'polar at mach = {label}: f stays above {ONSET_F} for alpha > alpha0: '
                       'no critical C_N1, the model never stalls above alpha0')
        return out

    def summary(self):
        """Return the derived scalars as a dict (degrees for angles)."""
        return {'mach': self.mach, 'alpha_min_deg': math.degrees(self.alpha[0]),
                'alpha_max_deg': math.degrees(self.alpha[-1]), 'cn_alpha': self.cn_alpha,
                'alpha0_deg': math.degrees(self.alpha0), 'cn1': self.cn1, 'cn2': self.cn2,
                'cd0': self.cd0, 'cm0': self.cm0, 'k0': self.k0, 'k1': self.k1, 'k2': self.k2}


def separation_point(cn, cn_linear):
    """Kirchhoff inversion ``f = (2 sqrt(cn / cn_linear) - 1)^2`` clipped to [0, 1].

    Where ``|cn_linear| <= 1e-9`` (at alpha0) f = 1; where the ratio is below 1/4 (the
    Kirchhoff form's minimum at f = 0) or negative, f = 0.
    """
    cn = np.asarray(cn, dtype=float)
    cn_linear = np.asarray(cn_linear, dtype=float)
    zero = np.abs(cn_linear) <= 1e-9
    ratio = np.where(zero, 1.0, cn / np.where(zero, 1.0, cn_linear))
    root = 2.0 * np.sqrt(np.maximum(ratio, 0.0)) - 1.0
    return np.clip(np.where(root > 0.0, root * root, 0.0), 0.0, 1.0)


def _linear_range(alpha_deg, cl, linear_range_deg, label):
    if linear_range_deg is not None:
        try:
            low, high = (float(x) for x in linear_range_deg)
        except (TypeError, ValueError) as error:
            raise TableError(f'linear_range_deg = {linear_range_deg!r}: expected [low, high] '
                             'in degrees') from error
        if not (math.isfinite(low) and math.isfinite(high) and low < high):
            raise TableError(f'linear_range_deg = [{low}, {high}]: expected finite low < high')
        return low, high
    crossings = np.nonzero(np.diff(np.sign(cl)) > 0)[0]
    if crossings.size == 0:
        raise TableError(f'polar at mach = {label}: C_L never crosses zero upward: '
                         'give linear_range_deg')
    i = int(crossings[0])
    zero = alpha_deg[i] - cl[i] * (alpha_deg[i + 1] - alpha_deg[i]) / (cl[i + 1] - cl[i])
    return zero - _DEFAULT_LINEAR_HALF_WIDTH_DEG, zero + _DEFAULT_LINEAR_HALF_WIDTH_DEG


def _critical_cn(alpha, cn, f, alpha0, above):
    order = np.nonzero(alpha > alpha0)[0] if above else np.nonzero(alpha < alpha0)[0][::-1]
    previous = None
    for i in order:
        if f[i] <= ONSET_F:
            if previous is None or f[previous] == f[i]:
                return float(cn[i])
            w = (f[previous] - ONSET_F) / (f[previous] - f[i])
            return float(cn[previous] + w * (cn[i] - cn[previous]))
        previous = i
    return math.inf if above else -math.inf


@dataclass(frozen=True, eq=False)
class MachPolar:
    """The static quantities at one Mach number, as Python floats for the stepper.

    ``alpha`` holds the breakpoints [rad]; ``f``, ``dcn``, ``dcm`` the values there, as
    ``array('d')``: indexing gives Python floats (fast scalar stepping, ``bisect`` works
    on it) at 8 bytes a value, a quarter of a tuple of floats.
    """

    mach: float
    alpha: array
    f: array
    dcn: array
    dcm: array
    cn_alpha: float
    alpha0: float
    cn1: float
    cn2: float
    cd0: float
    cm0: float
    k0: float
    k1: float
    k2: float

    def static(self, alpha):
        """Return (f, dC_N, dC_M) at ``alpha`` [rad], held at the ends of the table."""
        grid = self.alpha
        if alpha <= grid[0]:
            return self.f[0], self.dcn[0], self.dcm[0]
        if alpha >= grid[-1]:
            return self.f[-1], self.dcn[-1], self.dcm[-1]
        i = bisect_right(grid, alpha)
        w = (alpha - grid[i - 1]) / (grid[i] - grid[i - 1])
        f, dcn, dcm = self.f, self.dcn, self.dcm
        return (f[i - 1] + w * (f[i] - f[i - 1]), dcn[i - 1] + w * (dcn[i] - dcn[i - 1]),
                dcm[i - 1] + w * (dcm[i] - dcm[i - 1]))

    def separation(self, alpha):
        """Return f at ``alpha`` [rad] alone (``static``'s first value), held at the ends."""
        grid, f = self.alpha, self.f
        if alpha <= grid[0]:
            return f[0]
        if alpha >= grid[-1]:
            return f[-1]
        i = bisect_right(grid, alpha)
        return f[i - 1] + (alpha - grid[i - 1]) / (grid[i] - grid[i - 1]) * (f[i] - f[i - 1])


def _float_array(values):
    return array('d', np.ascontiguousarray(values, dtype=float).tobytes())


_CSV_OPTION = re.compile(r'[ \t]*#[ \t]*(mach_range|linear_range_deg)[ \t]*:(.*)$')


def _refuse_nul(text, path):
    if '\0' in text:
        raise TableError(f'{path}: not a text table: it holds NUL bytes')


def _read_rows(path, delimiter, comments, skip, max_rows=None):
    """Return the numeric rows after ``skip`` lines as a 2-D array, None if numpy refuses.

    None means a cell is not a number or the rows differ in length: the caller finds the
    line and says what is wrong with it.
    """
    with warnings.catch_warnings():
        warnings.simplefilter('ignore', UserWarning)      # "input contained no data"
        try:
            data = np.loadtxt(path, dtype=float, delimiter=delimiter, comments=comments,
                              skiprows=skip, max_rows=max_rows, ndmin=2, encoding='utf-8')
        except ValueError:
            return None
    return data


def _numbers(tokens):
    try:
        return [float(t) for t in tokens]
    except ValueError:
        return None


def _csv_row_error(path, header_line, width):
    """Return the message for the first data line of a CSV table that is not ``width`` numbers."""
    with open(path, encoding='utf-8') as lines:
        for number, line in enumerate(lines, 1):
            stripped = line.split('#')[0].strip()
            if number <= header_line or not stripped:
                continue
            cells = [c.strip() for c in stripped.split(',')]
            if len(cells) != width:
                return f'{path}: line {number} has {len(cells)} cells: expected {width}'
            for cell in cells:
                if _numbers([cell]) is None:
                    return f'{path}: line {number}: {cell!r} is not a number'
    return f'{path}: the rows are not a table of {width} numbers'


def _aerodyn_rows(path, start, count):
    """Read up to ``count`` numeric rows from line ``start`` on, skipping text lines.

    Rows of different lengths are cut to the shortest (AeroDyn's own reader reads the
    columns it needs).
    """
    rows = []
    with open(path, encoding='utf-8') as lines:
        for index, line in enumerate(lines):
            tokens = line.split('!')[0].split()
            row = _numbers(tokens) if index >= start and tokens else None
            if row is not None:
                rows.append(row)
                if len(rows) == count:
                    break
    if not rows:
        return np.empty((0, 0))
    width = min(len(r) for r in rows)
    return np.array([r[:width] for r in rows])


_SCALARS = ('cn_alpha', 'alpha0', 'cn1', 'cn2', 'cd0', 'cm0', 'k0', 'k1', 'k2')


class AirfoilTable:
    """Static polars against Mach number, with the derived quantities.

    Parameters
    ----------
    polars : sequence of Polar
        One polar, or several with strictly increasing Mach numbers.
    mach_range : (float, float), optional
        Where a single polar applies (default (0, 1)); ignored (must be None)
        with several polars, which cover [first Mach, last Mach].
    name, source : str
        Free text, kept for reports.
    """

    def __init__(self, polars, mach_range=None, name='', source=''):
        polars = list(polars)
        if not polars:
            raise TableError('an airfoil table needs at least one polar')
        self.name, self.source = str(name), str(source)
        if len(polars) == 1:
            low, high = _mach_range(mach_range)
        else:
            if mach_range is not None:
                raise TableError('mach_range applies to a single polar only: several polars '
                                 'cover [first Mach, last Mach]')
            machs = [p.mach for p in polars]
            if any(m is None for m in machs):
                raise TableError('with several polars every polar needs its mach')
            for a, b in zip(machs, machs[1:]):
                if not b > a:
                    raise TableError(f'polar Mach numbers must be strictly increasing: '
                                     f'{b} follows {a}')
            low, high = machs[0], machs[-1]
        self.polars = tuple(polars)
        self.mach_range = (low, high)
        self.alpha_range = (max(p.alpha[0] for p in polars), min(p.alpha[-1] for p in polars))
        self._grid = np.unique(np.concatenate([p.alpha for p in polars]))
        self._cache_key = None
        self._cache = None
        self.warnings = [w for p in polars for w in p.consistency_warnings()]
        for message in self.warnings:
            warnings.warn(message, TableWarning, stacklevel=2)

    # ----------------------------------------------------------------- loading
    def to_dict(self):
        """Return the table as plain values (JSON-ready); ``from_dict`` inverts it."""
        return {'name': self.name, 'source': self.source,
                'mach_range': list(self.mach_range) if len(self.polars) == 1 else None,
                'polars': [p.to_dict() for p in self.polars]}

    @classmethod
    def from_dict(cls, values):
        """Rebuild a table from ``to_dict``'s output (warnings are not repeated)."""
        polars = [Polar.from_dict(p) for p in values['polars']]
        with warnings.catch_warnings():
            warnings.simplefilter('ignore', TableWarning)
            return cls(polars, values['mach_range'], values['name'], values['source'])

    @classmethod
    def load(cls, path):
        """Read a YAML, CSV or OpenFAST AeroDyn airfoil file (see the module docstring).

        Every error is a ``TableError`` whose message starts with the file's path.
        """
        path = Path(path)
        suffix = path.suffix.lower()
        readers = {'.yaml': cls._from_yaml, '.yml': cls._from_yaml, '.csv': cls._from_csv,
                   '.dat': cls._from_aerodyn, '.txt': cls._from_aerodyn,
                   '.inp': cls._from_aerodyn}
        if suffix not in readers:
            raise TableError(f'{path}: unknown table format {suffix!r}: expected .yaml, .csv '
                             'or an AeroDyn .dat file')
        try:
            return readers[suffix](path)
        except OSError as error:
            raise TableError(f'cannot read airfoil table {path}: {error}') from error
        except UnicodeDecodeError as error:
            raise TableError(f'{path}: not a text table: byte 0x{error.object[error.start]:02x} '
                             f'is not UTF-8 ({error.reason})') from error
        except TableError as error:
            if str(error).startswith(f'{path}:'):
                raise
            raise TableError(f'{path}: {error}') from error

    @classmethod
    def _from_yaml(cls, path):
        import yaml
        text = path.read_text(encoding='utf-8')
        _refuse_nul(text, path)
        try:      # the C loader when PyYAML has it: ~10 times faster on large tables
            data = yaml.load(text, Loader=getattr(yaml, 'CSafeLoader', yaml.SafeLoader))
        except yaml.YAMLError as error:
            raise TableError(f'{path}: not valid YAML: {error}') from error
        if not isinstance(data, dict) or not isinstance(data.get('polars'), list):
            raise TableError(f'{path}: expected a mapping with a list "polars"')
        linear = data.get('linear_range_deg')
        polars = []
        for i, entry in enumerate(data['polars']):
            if not isinstance(entry, dict):
                raise TableError(f'{path}: polars[{i}] is not a mapping')
            missing = [k for k in ('alpha_deg', 'cl', 'cd', 'cm') if k not in entry]
            if missing:
                raise TableError(f'{path}: polars[{i}] lacks {", ".join(missing)}')
            polars.append(Polar.from_arrays(entry['alpha_deg'], entry['cl'], entry['cd'],
                                            entry['cm'], entry.get('mach'), linear))
        return cls(polars, data.get('mach_range'), data.get('name', path.stem),
                   data.get('source', ''))

    @classmethod
    def _from_csv(cls, path):
        # One pass streams the lines for the header and the option comments; numpy's C
        # reader parses the rows (no Python object per cell, the text never held whole);
        # only a file it refuses is walked again, for the message naming the line.
        options, header, header_line = {}, None, 0
        with open(path, encoding='utf-8') as lines:
            for number, line in enumerate(lines, 1):
                _refuse_nul(line, path)
                if '#' in line:
                    option = _CSV_OPTION.match(line)
                    if option and option.group(2).strip():
                        options[option.group(1)] = option.group(2).replace(',', ' ').split()
                stripped = line.strip()
                if header is None and stripped and not stripped.startswith('#'):
                    header = [c.strip().lower() for c in stripped.split(',')]
                    header_line = number
        if header is None:
            raise TableError(f'{path}: no header line')
        missing = [k for k in ('alpha_deg', 'cl', 'cd', 'cm') if k not in header]
        if missing:
            raise TableError(f'{path}: header line {header_line} lacks {", ".join(missing)}')
        data = _read_rows(path, delimiter=',', comments='#', skip=header_line)
        if data is None or data.shape[1] != len(header):
            raise TableError(_csv_row_error(path, header_line, len(header)))
        column = {name: data[:, i] for i, name in enumerate(header)}
        groups = [(None, np.arange(len(data)))]
        if 'mach' in column:
            values, starts = np.unique(column['mach'], return_index=True)
            groups = [(float(m), np.nonzero(column['mach'] == m)[0])
                      for m in values[np.argsort(starts)]]
        linear = options.get('linear_range_deg')
        polars = [Polar.from_arrays(column['alpha_deg'][i], column['cl'][i], column['cd'][i],
                                    column['cm'][i], mach, linear) for mach, i in groups]
        return cls(polars, options.get('mach_range'), path.stem, '')

    @classmethod
    def _from_aerodyn(cls, path):
        keys, table_start, first_row = {}, None, None
        with open(path, encoding='utf-8') as lines:
            for index, line in enumerate(lines):
                _refuse_nul(line, path)
                tokens = line.split('!')[0].split() if table_start is not None else line.split()
                if table_start is None:
                    if len(tokens) >= 2 and not tokens[0].startswith('!'):
                        keys.setdefault(tokens[1], tokens[0])
                        if tokens[1] == 'NumAlf':
                            table_start = index + 1
                elif tokens and _numbers(tokens) is not None:
                    first_row = index
                    break
        if table_start is None:
            raise TableError(f'{path}: no NumAlf line: not an AeroDyn airfoil file')
        num_tabs = int(float(keys.get('NumTabs', '1')))
        if num_tabs != 1:
            raise TableError(f'{path}: NumTabs = {num_tabs}: only one table is supported '
                             '(AeroDyn indexes tables by Reynolds number, not Mach)')
        try:
            count = int(float(keys['NumAlf']))
            columns = {name: int(float(keys.get(f'InCol_{name}', default))) for name, default
                       in (('Alfa', 1), ('Cl', 2), ('Cd', 3), ('Cm', 4))}
        except ValueError as error:
            raise TableError(f'{path}: bad header value: {error}') from error
        if count < _MIN_POINTS:
            raise TableError(f'{path}: NumAlf = {count}: at least {_MIN_POINTS} table rows '
                             'are needed')
        for name, index in columns.items():
            lowest = 0 if name == 'Cm' else 1
            if index < lowest:
                raise TableError(f'{path}: InCol_{name} = {index}: expected a column number '
                                 f'>= {lowest}')
        data = None if first_row is None else _read_rows(path, delimiter=None, comments='!',
                                                         skip=first_row, max_rows=count)
        if data is None:      # ragged rows or text lines inside the table: row by row
            data = _aerodyn_rows(path, table_start, count)
        if len(data) != count:
            raise TableError(f'{path}: NumAlf = {count} but {len(data)} table rows follow')
        width = data.shape[1]

        def col(name):
            index = columns[name]
            if index == 0:
                return np.zeros(count)
            if index > width:
                raise TableError(f'{path}: InCol_{name} = {index} but rows have {width} columns')
            return data[:, index - 1]

        polar = Polar.from_arrays(col('Alfa'), col('Cl'), col('Cd'), col('Cm'))
        return cls([polar], None, path.stem, f'OpenFAST AeroDyn airfoil file {path.name}')

    # --------------------------------------------------------------- evaluation
    def mach_error(self, mach):
        """Return why the float ``mach`` is outside the table, or None."""
        low, high = self.mach_range
        if low <= mach <= high:
            return None
        return f"mach = {mach} is outside the airfoil table's Mach range [{low}, {high}]"

    def covers(self, alpha):
        """Return True when ``alpha`` [rad] lies inside every polar's angle range."""
        return self.alpha_range[0] <= alpha <= self.alpha_range[1]

    def _weights(self, mach):
        if len(self.polars) == 1:
            return 0, 0, 0.0
        machs = [p.mach for p in self.polars]
        i = min(max(bisect_right(machs, mach), 1), len(machs) - 1)
        return i - 1, i, (mach - machs[i - 1]) / (machs[i] - machs[i - 1])

    def at_mach(self, mach):
        """Return the MachPolar at the float ``mach`` (the last one is cached)."""
        if mach == self._cache_key:
            return self._cache
        error = self.mach_error(mach)
        if error is not None:
            raise ModelInputError(error)
        i, j, w = self._weights(mach)
        a, b = self.polars[i], self.polars[j]
        grid = a.alpha if i == j else self._grid

        def blend(name):
            low = np.interp(grid, a.alpha, getattr(a, name))
            high = np.interp(grid, b.alpha, getattr(b, name))
            return _float_array(low + w * (high - low))

        scalars = {name: getattr(a, name) + w * (getattr(b, name) - getattr(a, name))
                   if i != j else getattr(a, name) for name in _SCALARS}
        polar = MachPolar(float(mach), _float_array(grid), blend('f'),
                          blend('dcn'), blend('dcm'), **scalars)
        self._cache_key, self._cache = mach, polar
        return polar

    def scalars(self, mach):
        """Return the dict of derived scalars at ``mach`` (float or array), interpolated."""
        if len(self.polars) == 1:
            return {name: getattr(self.polars[0], name) + 0.0 * np.asarray(mach)
                    for name in _SCALARS}
        machs = [p.mach for p in self.polars]
        return {name: np.interp(mach, machs, [getattr(p, name) for p in self.polars])
                for name in _SCALARS}

    def static(self, alpha, mach, names=('f', 'dcn', 'dcm')):
        """Return (f, dC_N, dC_M) at arrays ``alpha`` [rad] and ``mach`` (or floats).

        ``names`` selects the quantities (e.g. ``('f',)`` for the separation point only).
        """
        alpha = np.asarray(alpha, dtype=float)
        if len(self.polars) == 1:
            p = self.polars[0]
            return tuple(np.interp(alpha, p.alpha, getattr(p, name)) for name in names)
        machs = np.array([p.mach for p in self.polars])
        mach = np.broadcast_to(np.asarray(mach, dtype=float), alpha.shape)
        j = np.clip(np.searchsorted(machs, mach, side='right'), 1, len(machs) - 1)
        w = (mach - machs[j - 1]) / (machs[j] - machs[j - 1])
        out = []
        for name in names:
            values = np.stack([np.interp(alpha, p.alpha, getattr(p, name))
                               for p in self.polars])
            take = np.arange(alpha.size)
            flat_j = j.reshape(-1)
            low = values.reshape(len(machs), -1)[flat_j - 1, take]
            high = values.reshape(len(machs), -1)[flat_j, take]
            out.append((low + w.reshape(-1) * (high - low)).reshape(alpha.shape))
        return tuple(out)

    def report(self):
        """Return a multi-line text summary of the derived quantities and warnings."""
        lines = [f'{self.name}: {len(self.polars)} polar(s), Mach {self.mach_range[0]:g}'
                 f'..{self.mach_range[1]:g}, alpha {math.degrees(self.alpha_range[0]):.1f}'
                 f'..{math.degrees(self.alpha_range[1]):.1f} deg']
        for p in self.polars:
            s = p.summary()
            lines.append(
                f"  mach {s['mach']}: C_N_alpha {s['cn_alpha']:.4f} /rad, alpha0 "
                f"{s['alpha0_deg']:.3f} deg, C_N1 {s['cn1']:.4f}, C_N2 {s['cn2']:.4f}, "
                f"C_d0 {s['cd0']:.4f}, C_m0 {s['cm0']:.4f}, K0 {s['k0']:.4f}, "
                f"K1 {s['k1']:.4f}, K2 {s['k2']:.4f}")
        lines += [f'  warning: {w}' for w in self.warnings]
        return '\n'.join(lines)
