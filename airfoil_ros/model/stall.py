# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Beddoes-Leishman dynamic stall on top of the attached Leishman-Nguyen model.

Pure numpy (no ROS). Leishman & Beddoes (1989), "A semi-empirical model for
dynamic stall", J. American Helicopter Society 34(3) [LB], in the continuous
state-space form of Leishman & Crouse (1989), AIAA 89-0022 [LC], as LADAC's
``airfoilDynStall.m`` [LADAC] implements it on the same eight attached states.
OpenFAST UnsteadyAero (``UnsteadyAero.f90``, UAMod 1) [OF] supplies the moment
of the vortex. The pitching moment's own separation point f_m, which reattaches
faster and later than f'', is [LC]'s (as ``BL_TEseparation.m``/``sigmaf.m`` of
laurapla/BLcode2.0 implement [LC]). The equation set, its sources and the
choices where they differ are in ``doc/dynamic_stall.md``; the tags (S1)...
below refer to it.

States (the eight attached lags of ``attached.py`` unchanged, plus five lags and a
latch). Time
constants are in semichords of travel, ``S = 2 V t / c``; ``w = 2 V / c``:

=========  ==========================================  ==================  ===========
state      meaning                                     driving input       time const.
=========  ==========================================  ==================  ===========
z1..z8     attached lags (``attached.STATE_NAMES``)    alpha_34, alpha, q  attached
cn_prime   C_N', normal force with the leading-edge    C_N^P (attached     T_p
           pressure lag                                C_N)
f_lagged   f'', separation point with the boundary-    f'(alpha_f) =       T_f
           layer lag                                   f(C_N'/C_Na + a0)
cn_vortex  C_N^v, vortex lift                          increments of C_V = T_v
                                                       C_N^C (1-K_N) while
                                                       fed, else none
tau_v      vortex time since stall onset [semichords]  1 while |C_N'| is   (counter)
                                                       beyond C_N1 / C_N2
f_moment   f_m, separation point of the moment         f' moving away from T_f (T_f / 5
           (centre of pressure) [LC]                   alpha0, f(alpha +   reattaching)
                                                       delta_alpha1 (1 -
                                                       f'')^1/4) toward it
stall_     (S29) 1 from a stall onset until the angle  the stalled flag,   (latch)
memory     moves away from alpha0 unstalled, else 0    q (alpha - alpha0)
=========  ==========================================  ==================  ===========

Stepping: each lag is integrated exactly for a driving input that varies
linearly across the step (first-order hold), as the attached lags are. The
chain is triangular (attached -> C_N' -> f'' -> C_N^v, f'' -> f_m), so each lag's input at
the end of the step is known once the lags before it are updated: the step is
second order in dt where the inputs are smooth. tau_v adds ``w h`` per step
while stalled and resets to 0 when not; the vortex is fed (its lift follows the
increments of C_V, [LB eq. 26]) only while stalled and tau_v < T_vl. T_f and T_v
switch by OpenFAST's factors (S18), and f_m's by [LC]'s (S19), decided from the
state at each step's start.

Refinements fitted on NASA's frames (issue 16, off at their zero defaults): (S20)
f' read at alpha_f shifted by pitch-rate delays of reattachment and separation, (S21)
the critical C_N raised with the pitch rate. Both depend on the inputs (alpha, q) at
the same instant only, so the chain and its exact steps are unchanged. (S26) the
moment constants K1, K2 shifted in the unsteady moment only (an output equation; held
angles still return the table). (S29) the reattachment delay of (S20) gated by the stall
memory (a latch set by the stalled flag, known before f', so the steps stay exact). The
refinements measured and not kept, (S22)-(S25), (S27), (S28), are removed
(``REMOVED_CONSTANTS``; ``doc/dynamic_stall.md``).
"""

from dataclasses import dataclass, fields
from functools import lru_cache, partial
import math
from types import SimpleNamespace
from typing import NamedTuple, Tuple

from airfoil_ros.model.airfoil_table import AirfoilTable
from airfoil_ros.model.attached import (
    AirfoilParams, Airloads, AttachedLags, check_initial, check_samples, lag_chunks, Model,
    ModelInputError, ModelState, noncirculatory, ParameterError,
)
from airfoil_ros.model.lags import (
    filter_lag, hold_weights, hold_weights_array, linear_recurrence,
)
import numpy as np

__all__ = ['CONSTANT_NAMES', 'REMOVED_CONSTANTS', 'STALL_FIELDS', 'STALL_STATE_NAMES',
           'StallModel', 'StallParams', 'StallState', 'build_model', 'load_stall_params',
           'simulate_stall']

# The constants of ``StallParams`` (every field but the table), in order; those that
# may be 0 (the others must be > 0).
CONSTANT_NAMES = ('t_p', 't_f', 't_v', 't_vl', 'x_cp_vortex', 'delta_alpha1_deg',
                  'reattach_delay_deg', 'onset_delay_deg', 'rate_saturation',
                  'moment_k1_shift', 'moment_k2_shift', 'reattach_gate',
                  'hysteresis_onset_deg')
NONNEGATIVE_CONSTANTS = ('delta_alpha1_deg', 'reattach_delay_deg', 'onset_delay_deg',
                         'reattach_gate', 'hysteresis_onset_deg')
SIGNED_CONSTANTS = ('moment_k1_shift', 'moment_k2_shift')
# Constants of refinements measured and not kept, (S22)-(S25), (S27), (S28) of
# ``doc/dynamic_stall.md``, with the value that switched each off. Older table files and
# logs name them: at that value they are accepted and ignored, any other is refused.
REMOVED_CONSTANTS = {'cn1_shift': 0.0, 'onset_rate_saturation': 0.0, 'onset_release': 0.0,
                     'chord_offset': 0.0, 'onset_deceleration': 0.0, 'onset_break': 0.0}
STALL_STATE_NAMES = ('cn_prime', 'f_lagged', 'cn_vortex', 'tau_v', 'f_moment')
# The stall states a node publishes beside the loads (``StallModel.extra_values``).
STALL_FIELDS = ('f_lagged', 'cn_vortex')


@dataclass(frozen=True)
class StallParams:
    """The stall model's table and time constants (validated on construction).

    Parameters
    ----------
    table : AirfoilTable
        Static polars: C_N_alpha, alpha0, f, C_N1, C_N2, C_d0, C_m0, K0-K2 come from it.
    t_p : float
        Leading-edge pressure lag T_p [semichords]; LB Table 1 and OF default 1.7.
    t_f : float
        Boundary-layer (separation point) lag T_f [semichords]; LB, OF default 3.
    t_v : float
        Vortex lift decay T_v [semichords]; LB, OF default 6.
    t_vl : float
        Vortex passage time, leading to trailing edge, T_vl [semichords]: 7, Leishman &
        Beddoes' value for the NACA 0012 at M 0.3 (the M 0.3 column of their Table 1,
        with T_p 1.7, T_f 3, T_v 6); OpenFAST's default 11 is its wind-turbine value.
    x_cp_vortex : float
        Vortex centre-of-pressure amplitude x_cp_bar [chord]; OF default 0.2
        (LADAC's 0.2 as well): the vortex c.p. moves 2 x_cp_bar aft over T_vl.
    delta_alpha1_deg : float
        Reattachment delay of the moment's separation point [deg], >= 0 (S19): while
        the angle moves toward alpha0, f_m follows the table's f at the angle moved
        away from alpha0 by ``delta_alpha1 (1 - f'')^(1/4)``. 2.1, Leishman & Crouse's
        value for the NACA 0012 at M 0.3 (the M 0.3 column of their NACA 0012 table,
        as laurapla/BLcode2.0's ``input_NACA0012.m`` lists it).
    reattach_delay_deg : float
        Pitch-rate reattachment delay [deg], >= 0 (S20, a refinement; 0: off): while the
        angle moves toward alpha0, f' is the table's f at alpha_f moved away from alpha0
        by ``reattach_delay_deg * min(|r| / rate_saturation, 1)``, r = q / 2 the reduced
        pitch rate.
    onset_delay_deg : float
        Pitch-rate separation delay [deg], >= 0 (S20; 0: off): while the angle moves
        away from alpha0, f' is the table's f at alpha_f moved toward alpha0 by
        ``onset_delay_deg * min(|r| / rate_saturation, 1)``.
    rate_saturation : float
        Reduced pitch rate r0 > 0 at which both delays of (S20) reach their full value
        [-]; 0.01 (the r0 of Sheng et al.'s onset criterion as others quote it).
    moment_k1_shift, moment_k2_shift : float
        Shifts dK1, dK2 of the table's moment constants K1, K2 in the unsteady moment
        only (S26, a refinement; 0: off; any sign): C_M gains
        ``-C_N^m g(f_m) + C_N^s g(f(alpha_f))``, ``g(f) = dK1 (1 - f) + dK2 sin(pi f^2)``,
        ``C_N^s = C_N' K(f(alpha_f)) + dC_N`` the static normal force at alpha_f, so held
        angles still return the table (the static part of the moment stays the table's).
    reattach_gate : float
        g in [0, 1] (S29, a refinement; 0: off): the reattachment delay of (S20) is
        multiplied by ``1 - g (1 - m)``, m the stall memory (``StallState.stall_memory``):
        1 from a stall onset until the angle moves away from alpha0 again unstalled, 0
        otherwise. g = 1: a flow that has not stalled reattaches without delay.
    hysteresis_onset_deg : float
        Separation delay independent of the pitch rate [deg], >= 0 (S30, a refinement; 0:
        off): while the angle moves away from alpha0 (at any q != 0) it is added to the
        onset delay of (S20), and C_N_alpha times it to the onset margin of (S21): a
        hysteresis of the separation point; held angles (q = 0) still return the table.
    The factors on T_f and T_v (S18) are OpenFAST's (``T_F_FACTORS``, ``T_V_FACTORS``).
    """

    table: AirfoilTable
    t_p: float = 1.7
    t_f: float = 3.0
    t_v: float = 6.0
    t_vl: float = 7.0
    x_cp_vortex: float = 0.2
    delta_alpha1_deg: float = 2.1
    reattach_delay_deg: float = 0.0
    onset_delay_deg: float = 0.0
    rate_saturation: float = 0.01
    moment_k1_shift: float = 0.0
    moment_k2_shift: float = 0.0
    reattach_gate: float = 0.0
    hysteresis_onset_deg: float = 0.0

    def __post_init__(self):
        if not isinstance(self.table, AirfoilTable):
            raise ParameterError(f'table = {self.table!r}: expected an AirfoilTable')
        for name in CONSTANT_NAMES:
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ParameterError(f'{name} = {value!r}: expected a number')
            if name in SIGNED_CONSTANTS:
                if not math.isfinite(value):
                    raise ParameterError(f'{name} = {value} must be a finite number')
            elif name in NONNEGATIVE_CONSTANTS:
                if not (math.isfinite(value) and value >= 0.0):
                    raise ParameterError(f'{name} = {value} must be a finite number >= 0')
            elif not (math.isfinite(value) and value > 0.0):
                raise ParameterError(f'{name} = {value} must be a finite number > 0')
            object.__setattr__(self, name, float(value))
        if self.reattach_gate > 1.0:
            raise ParameterError(f'reattach_gate = {self.reattach_gate} must lie in [0, 1]')
        # Derived values, computed once (the stepper reads them every step).
        delays = tuple(math.radians(getattr(self, name)) for name in (
            'reattach_delay_deg', 'onset_delay_deg', 'hysteresis_onset_deg'))
        delays = delays if any(delays) else None
        object.__setattr__(self, '_derived', (math.radians(self.delta_alpha1_deg), delays))

    @property
    def delta_alpha1(self):
        """Return the moment's reattachment delay [rad] (S19)."""
        return self._derived[0]

    @property
    def rate_delays(self):
        """Return (S20)'s (reattachment, onset) and (S30)'s delays [rad]; None if all 0."""
        return self._derived[1]

    def constants(self):
        """Return {name: value} of the constants (everything but the table)."""
        return {name: getattr(self, name) for name in CONSTANT_NAMES}

    def mach_error(self, params, mach):
        """Return why ``mach`` is invalid for the airfoil or the table, or None."""
        return params.mach_error(mach) or self.table.mach_error(mach)

    def to_dict(self):
        """Return plain values (the table's polars as given), e.g. for a log's metadata."""
        values = {item.name: getattr(self, item.name) for item in fields(self)}
        values['table'] = self.table.to_dict()
        return values

    @classmethod
    def from_dict(cls, values):
        """Inverse of ``to_dict``; an older log's removed constants at 0 are dropped."""
        values = _without_removed(values)
        values['table'] = AirfoilTable.from_dict(values['table'])
        return cls(**values)


def _without_removed(constants, where=''):
    """Return a copy of the mapping ``constants`` without its ``REMOVED_CONSTANTS``.

    A removed constant at its off value is dropped (the model without it is the same);
    any other value raises ParameterError naming it (prefixed by ``where``, e.g. a path).
    """
    values = dict(constants)
    for name, off in REMOVED_CONSTANTS.items():
        if name in values and values.pop(name) != off:
            raise ParameterError(f'{where}{name} = {constants[name]}: this refinement was '
                                 'removed (measured, not kept: doc/dynamic_stall.md)')
    return values


@lru_cache(maxsize=8)
def load_stall_params(path):
    """Return ``StallParams`` of the table file ``path``.

    A YAML table may carry a ``stall_constants`` mapping (what ``airfoil-ros calibrate``
    writes): those constants replace the defaults; the other formats, and a YAML file
    without it, get the defaults.
    """
    table = AirfoilTable.load(path)
    constants = {}
    if str(path).lower().endswith(('.yaml', '.yml')):
        import yaml
        with open(path) as stream:
            constants = (yaml.safe_load(stream) or {}).get('stall_constants') or {}
        if not isinstance(constants, dict):
            raise ParameterError(f'{path}: stall_constants must be a mapping of names to '
                                 'numbers')
        constants = _without_removed(constants, f'{path}: stall_constants: ')
        unknown = sorted(set(constants) - set(CONSTANT_NAMES))
        if unknown:
            raise ParameterError(f'{path}: stall_constants has unknown names '
                                 f'{", ".join(unknown)}: expected some of '
                                 f'{", ".join(CONSTANT_NAMES)}')
    return StallParams(table, **constants)


def build_model(params, dt, initial='steady', stall=None):
    """Return the stepper: ``Model``, or ``StallModel`` when ``stall`` (StallParams) is given.

    The one place a node, a recorder and a replay build their model, so a stalled
    run replays with the same model it ran.
    """
    if stall is None:
        return Model(params, dt, initial)
    return StallModel(params, stall, dt, initial)


class StallState(NamedTuple):
    """What the stall stepper carries: the attached state, five stall lags, a latch.

    ``stall_memory`` (S29): 1.0 from a stall onset until the angle moves away from alpha0
    unstalled, else 0.0; only (S29) reads it (a state without it, e.g. from a log written
    before it, restores as 0).
    """

    z: Tuple[float, ...]
    alpha: float
    q: float
    mach: float
    cn_prime: float
    f_lagged: float
    cn_vortex: float
    tau_v: float
    f_moment: float
    stall_memory: float = 0.0


def _stalled(cn_prime, polar, margin=0.0):
    # (S11) leading-edge separation: C_N' beyond the critical value [LB], moved away
    # from zero by the pitch-rate onset margin of (S21).
    return cn_prime > polar.cn1 + margin or cn_prime < polar.cn2 - margin


def _onset_margin(stall, cn_alpha, alpha0, alpha, q):
    """(S21): the onset margin, C_N_alpha times the onset delay while moving away from alpha0.

    Arrays alpha, q (``cn_alpha``, ``alpha0`` arrays or floats); floats: the stepper's
    ``_onset_margin_float``.
    """
    delays = stall.rate_delays
    if delays is None or delays[1] == delays[2] == 0.0:
        return 0.0
    amount = cn_alpha * (delays[1] * np.minimum(abs(q) * (0.5 / stall.rate_saturation), 1.0)
                         + delays[2])                                          # (S30)
    return np.where(q * (alpha - alpha0) > 0.0, amount, 0.0)


def _onset_margin_float(stall, polar, alpha, q):
    """(S21) ``_onset_margin`` for floats (the stepper)."""
    delays = stall.rate_delays
    if (delays is None or delays[1] == delays[2] == 0.0
            or not q * (alpha - polar.alpha0) > 0.0):
        return 0.0
    return polar.cn_alpha * (delays[1] * min(abs(q) * (0.5 / stall.rate_saturation), 1.0)
                             + delays[2])                                      # (S30)


def _circulatory(params, z, polar):
    # (S1) C_N^C = C_N_alpha (alpha_E - alpha0), alpha_E = A1 z1 + A2 z2 [LN, LB].
    alpha_e = params.a1 * z[0] + params.a2 * z[1]
    return alpha_e, polar.cn_alpha * (alpha_e - polar.alpha0)


class _Ops(NamedTuple):
    sin: object
    cos: object
    sqrt: object
    minimum: object
    where: object


def _choose(condition, if_true, if_false):
    return if_true if condition else if_false


_FLOAT_OPS = _Ops(math.sin, math.cos, math.sqrt, min, _choose)
_ARRAY_OPS = _Ops(np.sin, np.cos, np.sqrt, np.minimum, np.where)

# (S18) OpenFAST UnsteadyAero (UAMod 1, ``UA_UpdateDiscOtherState``): T_f = T_f0 / sigma1,
# T_v = T_v0 / sigma3. The factors on T_f and T_v below are 1 / sigma.
T_F_FACTORS = (1.0, 0.5, 1.0 / 1.75, 2.0, 4.0, 1.0 / 0.75)
T_V_FACTORS = (1.0, 0.5, 1.0 / 3.0, 0.25)
# (S19) [LC] (``sigmaf.m`` of BLcode2.0: sigma_fM = 5): the moment's separation point
# reattaches with T_f / 5; it separates with f'''s factors.
T_M_REATTACHING_FACTOR = 0.2
T_M_FACTORS = T_F_FACTORS + (T_M_REATTACHING_FACTOR,)


def _moment_factor(separating, factor_f):
    """(S19) factor on T_f for f_m [LC]: the factor of f'' while f'' separates, 5 otherwise.

    [LC] (``sigmaf.m``) decides both factors from the direction of f'' (the lift's
    separation point); floats or arrays.
    """
    return np.where(separating, factor_f, T_M_REATTACHING_FACTOR)


def _moment_drive(stall, alpha, q, alpha0, f_lagged, f_static, table, mach):
    """(S19) f_m's driving input over samples [LC].

    Moving away from alpha0, f'; toward it, the table's f at alpha moved away from
    alpha0 by ``delta_alpha1 (1 - f'')^(1/4)``. Arrays (``alpha0`` and ``mach`` arrays
    or floats); ``StallModel._moment_drive`` is the same for floats.
    """
    offset = alpha - alpha0
    toward = np.nonzero(q * offset < 0.0)[0]
    drive = f_static.copy()
    if toward.size:
        shift = stall.delta_alpha1 * np.sqrt(np.sqrt(np.maximum(1.0 - f_lagged[toward],
                                                                0.0)))
        angle = alpha[toward] + np.where(offset[toward] >= 0.0, shift, -shift)
        drive[toward] = table.static(angle, mach if np.ndim(mach) == 0 else mach[toward],
                                     ('f',))[0]
    return drive


def _separation_input_float(stall, polar, alpha_f, alpha, q, memory):
    """(S5), (S20), (S29): (f', dC_N, dC_M, f) at one instant; ``_separation_input``'s floats."""
    f_static, dcn, dcm = polar.static(alpha_f)
    delays = stall.rate_delays
    moving = q * (alpha - polar.alpha0)
    if delays is None or moving == 0.0:
        return f_static, dcn, dcm, f_static
    if moving < 0.0:
        amount = delays[0] * min(abs(q) * (0.5 / stall.rate_saturation), 1.0)
        if stall.reattach_gate:
            amount *= 1.0 - stall.reattach_gate * (1.0 - memory)               # (S29)
    else:
        amount = -delays[1] * min(abs(q) * (0.5 / stall.rate_saturation), 1.0) \
            - delays[2]                                                        # (S30)
    shifted = alpha_f + (amount if alpha - polar.alpha0 >= 0.0 else -amount)
    return polar.separation(shifted), dcn, dcm, f_static


def _separation_input(stall, table, alpha_f, alpha, q, alpha0, mach, memory):
    """(S5), (S20): f' = f(alpha_f +- the pitch-rate delay), and (dC_N, dC_M, f) at alpha_f.

    Moving toward alpha0 (q (alpha - alpha0) < 0) f' is read at alpha_f moved away from
    alpha0 by the reattachment delay, moving away at alpha_f moved toward alpha0 by the
    onset delay, each times ``min(|r| / r0, 1)``, the reattachment delay also times
    ``1 - g (1 - memory)`` (S29, ``memory`` the stall memory); the residuals stay at
    alpha_f, so held angles (q = 0) still return the table. Arrays (``alpha0``, ``mach``
    arrays or floats).
    """
    f_static, dcn, dcm = table.static(alpha_f, mach)
    delays = stall.rate_delays
    if delays is None:
        return f_static, dcn, dcm, f_static
    offset = alpha - alpha0
    moving = q * offset
    saturated = np.minimum(np.abs(q) * 0.5 / stall.rate_saturation, 1.0)
    reattach = delays[0] * saturated
    if stall.reattach_gate:
        reattach = reattach * (1.0 - stall.reattach_gate * (1.0 - memory))    # (S29)
    amount = np.where(moving < 0.0, reattach,
                      np.where(moving > 0.0, -(delays[1] * saturated + delays[2]),  # (S30)
                               0.0))
    shifted = alpha_f + np.where(offset >= 0.0, amount, -amount)
    return table.static(shifted, mach, ('f',))[0], dcn, dcm, f_static


def _time_factors(kafactor, separating, stalled, f_lagged, tau_v, t_vl, ops):
    """(S18) factors on T_f and T_v from the state at a step's start [OF sigma1, sigma3].

    ``kafactor`` is q (alpha - alpha0): < 0 moving toward alpha0, > 0 away from it;
    ``separating`` (OpenFAST's TESF) is f' < f'', the separation point moving toward
    the leading edge; ``stalled`` is LESF; the vortex is over the chord (VRTX) while
    0 < tau_v <= T_vl. Floats or arrays (``ops``).
    """
    where = ops.where
    toward, away = kafactor < 0.0, kafactor > 0.0
    over_chord = (tau_v > 0.0) & (tau_v <= t_vl)
    # Separating: faster toward alpha0 or after leading-edge separation [OF sigma1 2, 1.75].
    separating_f = where(toward, 0.5, where(stalled, where(f_lagged <= 0.7, 0.5, 1.0 / 1.75),
                                            1.0))
    # Reattaching: slower, slowest while the vortex is over the chord; 0.75 moving away.
    reattaching_f = where(away, 1.0 / 0.75, where(over_chord, 4.0, where(stalled, 1.0, 2.0)))
    factor_f = where(separating, separating_f, reattaching_f)
    # Vortex decay: faster once it has passed the trailing edge (T_vl <= tau_v <= 2 T_vl),
    # faster still when reattaching; faster over the chord when moving toward alpha0.
    shed = (tau_v >= t_vl) & (tau_v <= 2.0 * t_vl)
    factor_v = where(shed, where(separating, 1.0 / 3.0, 0.25),
                     where(over_chord, where(toward, 0.5, 1.0), where(toward, 0.25, 1.0)))
    return factor_f, factor_v


def _time_factors_float(kafactor, separating, stalled, f_lagged, tau_v, t_vl):
    """(S18) ``_time_factors`` for floats (the stepper), as plain branches."""
    if separating:
        if kafactor < 0.0:
            factor_f = 0.5
        elif stalled:
            factor_f = 0.5 if f_lagged <= 0.7 else 1.0 / 1.75
        else:
            factor_f = 1.0
    elif kafactor > 0.0:
        factor_f = 1.0 / 0.75
    elif 0.0 < tau_v <= t_vl:
        factor_f = 4.0
    else:
        factor_f = 1.0 if stalled else 2.0
    if t_vl <= tau_v <= 2.0 * t_vl:
        factor_v = 1.0 / 3.0 if separating else 0.25
    elif kafactor < 0.0:
        factor_v = 0.5 if 0.0 < tau_v <= t_vl else 0.25
    else:
        factor_v = 1.0
    return factor_f, factor_v


# Airloads without NamedTuple's Python-level __new__ (the stepper builds one every step).
_new_loads = partial(tuple.__new__, Airloads)


def _loads(stall, s, alpha, attached, lags, statics, ops):
    """Output equations (S7)-(S17); floats (stepper) or arrays (simulate_stall).

    ``s`` has the table's scalars at the instant's Mach; ``attached`` is
    (alpha_E, C_N^C, C_N^I, C_M^I) of the attached lags; ``lags`` is (C_N', f'',
    C_N^v, tau_v, f_m); ``statics`` is (dC_N, dC_M, f) at alpha_f (f, the table's, used by
    (S26) only); ``ops`` the math functions for floats or arrays.
    """
    sin, cos = ops.sin, ops.cos
    alpha_e, cn_c, cn_i, cm_i = attached
    _, f_lagged, cn_vortex, tau_v, f_moment = lags
    dcn, dcm, f_alpha_f = statics
    root = ops.sqrt(f_lagged)
    k_n = (1.0 + root) * (1.0 + root) * 0.25                 # (S7) [LB eq. 27]
    cn_f = cn_c * k_n + dcn                                  # (S8) separated circulatory
    cn = cn_f + cn_i + cn_vortex                             # (S12)
    cc = cn_c * alpha_e * root                               # (S13) [LB, eta = 1]
    root_m = ops.sqrt(f_moment)                              # (S19) the moment's f_m [LC]
    cn_m = cn_c * (1.0 + root_m) * (1.0 + root_m) * 0.25 + dcn
    x_cp = s.k0 + s.k1 * (1.0 - f_moment) + s.k2 * sin(math.pi * f_moment * f_moment)  # (S14)
    travel = ops.minimum(tau_v / stall.t_vl, 1.0)             # the vortex has left at T_vl
    cm_v = -stall.x_cp_vortex * (1.0 - cos(math.pi * travel)) * cn_vortex   # (S16) [OF]
    cm = s.cm0 - cn_m * x_cp + dcm + cm_i + cm_v             # (S15)
    dk1, dk2 = stall.moment_k1_shift, stall.moment_k2_shift
    if dk1 or dk2:                                           # (S26) dK1, dK2, unsteady only
        root_s = ops.sqrt(f_alpha_f)
        cn_s = lags[0] * (1.0 + root_s) * (1.0 + root_s) * 0.25 + dcn
        cm = cm - cn_m * (dk1 * (1.0 - f_moment) + dk2 * sin(math.pi * f_moment * f_moment)) \
            + cn_s * (dk1 * (1.0 - f_alpha_f) + dk2 * sin(math.pi * f_alpha_f * f_alpha_f))
    return _new_loads((cn, cm, cc, cn * sin(alpha) - cc * cos(alpha) + s.cd0))   # (S17)


def _attached_terms(params, z, alpha, q, inv_m, s):
    """(S1)-(S2): (alpha_E, C_N^C, C_N^I, C_M^I) of the attached lags."""
    alpha_e, cn_c = _circulatory(params, z, s)
    cn_i, cm_i = noncirculatory(params, z, alpha, q, inv_m, s.cn_alpha)
    return alpha_e, cn_c, cn_i, cm_i


class StallModel:
    """Exact fixed-step stepper of the stall model, with ``Model``'s interface.

    Parameters
    ----------
    params : AirfoilParams
        Chord, speed of sound, kr and the indicial coefficients. Its ``cn_alpha``
        and ``x_ac`` are not used: the table's C_N_alpha and K0 replace them.
    stall : StallParams
    dt : float
        Step [s], > 0.
    initial : {'steady', 'rest'}
        'steady': every lag in equilibrium with the first inputs (C_N^v = 0; tau_v
        = T_vl when already stalled, i.e. the vortex has long left); 'rest': the
        attached lags, C_N' and C_N^v at zero, f'' = f_m = 1.

    Attributes
    ----------
    onsets : int
        Stall onsets so far (C_N' crossing beyond C_N1 or C_N2); ``reset`` keeps it.
    """

    def __init__(self, params, stall, dt, initial='steady'):
        if not isinstance(stall, StallParams):
            raise ParameterError(f'stall = {stall!r}: expected a StallParams')
        self._attached = AttachedLags(params, dt, initial)
        self.params, self.stall = params, stall
        self.initial = initial
        self._weights_key = None
        self._weights = None
        self.onsets = 0
        self.reset()

    @property
    def dt(self):
        """Sample interval [s] (the attached model's: one clock for both)."""
        return self._attached.dt

    @dt.setter
    def dt(self, value):
        self._attached.dt = float(value)

    def reset(self):
        """Forget the state: the next ``step`` sets it again from ``initial``."""
        self._attached.reset()
        self._lags = None
        self._drives = None
        self._stalled = False
        self._memory = 0.0

    @property
    def state(self):
        """StallState, or None before the first step; assign one to restore it."""
        attached = self._attached.state
        if attached is None:
            return None
        return StallState(attached.z, attached.alpha, attached.q, attached.mach, *self._lags,
                          self._memory)

    @state.setter
    def state(self, value):
        if value is None:
            self.reset()
            return
        lags = tuple(float(x) for x in (value.cn_prime, value.f_lagged, value.cn_vortex,
                                        value.tau_v, value.f_moment))
        if not all(math.isfinite(x) for x in lags):
            raise ModelInputError(f'stall state {lags} is not finite')
        for name, value_f in (('f_lagged', lags[1]), ('f_moment', lags[4])):
            if not 0.0 <= value_f <= 1.0:
                raise ModelInputError(f'stall state {name} = {value_f} must lie in [0, 1]')
        if lags[3] < 0.0:
            raise ModelInputError(f'stall state tau_v = {lags[3]} must be >= 0')
        memory = float(value.stall_memory)
        if memory not in (0.0, 1.0):
            raise ModelInputError(f'stall state stall_memory = {memory} must be 0 or 1')
        self._check(float(value.mach))
        self._attached.state = ModelState(value.z, value.alpha, value.q, value.mach)
        restored = self._attached.state
        polar = self.stall.table.at_mach(restored.mach)
        self._lags, self._memory = lags, memory
        self._stalled = _stalled(lags[0], polar, _onset_margin_float(
            self.stall, polar, restored.alpha, restored.q))
        self._drives = self._drives_at(restored.z, restored.alpha, restored.q, restored.mach,
                                       polar, lags, memory)[0]

    def _check(self, mach):
        low, high = self.stall.table.mach_range
        if not low <= mach <= high:
            raise ModelInputError(self.stall.table.mach_error(mach))

    def _drives_at(self, z, alpha, q, mach, polar, lags, memory):
        # Driving inputs of the four lags at one instant: (S3) C_N^P, (S5)-(S6) f',
        # (S9) C_V, (S19) f_m's; also (dC_N, dC_M) at alpha_f for the outputs.
        _, cn_c = _circulatory(self.params, z, polar)
        cn_i, _ = noncirculatory(self.params, z, alpha, q, 1.0 / mach, polar.cn_alpha)
        cn_prime, f_lagged = lags[:2]
        alpha_f = cn_prime / polar.cn_alpha + polar.alpha0
        f_static, dcn, dcm, f_alpha_f = _separation_input_float(
            self.stall, polar, alpha_f, alpha, q, memory)
        root = math.sqrt(f_lagged)
        c_v = cn_c * (1.0 - (1.0 + root) * (1.0 + root) * 0.25)
        f_drive = self._moment_drive(alpha, q, polar, f_lagged, f_static)
        return (cn_c + cn_i, f_static, c_v, f_drive), (dcn, dcm, f_alpha_f)

    def _moment_drive(self, alpha, q, polar, f_lagged, f_static):
        # (S19) as _moment_drive, for floats.
        offset = alpha - polar.alpha0
        if q * offset >= 0.0:
            return f_static
        shift = self.stall.delta_alpha1 * math.sqrt(math.sqrt(max(1.0 - f_lagged, 0.0)))
        return polar.separation(alpha + (shift if offset >= 0.0 else -shift))

    def _step_weights(self, w_mid, h):
        # {factor: weights} of the three lags, for every time-constant factor (S18).
        key = (w_mid, h)
        if key != self._weights_key:
            st = self.stall
            self._weights = tuple(
                {factor: hold_weights(-w_mid / (t * factor), h) for factor in factors}
                for t, factors in ((st.t_p, (1.0,)), (st.t_f, T_M_FACTORS),
                                   (st.t_v, T_V_FACTORS)))
            self._weights_key = key
        return self._weights

    def step(self, alpha, q, mach, periods=1):
        """Advance ``periods * dt`` to inputs (alpha, q, mach); return the new loads.

        Same contract as ``Model.step``: alpha [rad], q = alpha_dot c / V [-] and
        Mach at the new instant; the first call only sets the state; a bad input
        raises ModelInputError and leaves the state unchanged.

        Returns
        -------
        Airloads (C_N, C_M, C_C, C_D) at the new instant.
        """
        alpha, q, mach = float(alpha), float(q), float(mach)
        model = self._attached
        low, high = self.stall.table.mach_range
        if not low <= mach <= high:
            model.check(alpha, q, mach)          # the airfoil's message first (NaN, alpha)
            raise ModelInputError(self.stall.table.mach_error(mach))
        polar = self.stall.table.at_mach(mach)
        previous = model.state
        z = model.advance(alpha, q, mach, periods)       # checks alpha, q (state unchanged)
        # (S1)-(S2), as _attached_terms, for floats
        p = self.params
        cn_alpha, alpha0 = polar.cn_alpha, polar.alpha0
        alpha_e = p.a1 * z[0] + p.a2 * z[1]
        cn_c = cn_alpha * (alpha_e - alpha0)
        cn_i, cm_i = noncirculatory(p, z, alpha, q, 1.0 / mach, cn_alpha)
        attached = (alpha_e, cn_c, cn_i, cm_i)
        cn_p = cn_c + cn_i                                                     # (S3)
        margin = _onset_margin_float(self.stall, polar, alpha, q)              # (S21)
        if previous is None:
            lags = _initial_stall_lags(self.initial, cn_p, polar, self.stall.t_vl, margin)
            stalled = _stalled(lags[0], polar, margin)
            memory = 1.0 if stalled else 0.0                                   # (S29)
            drives, statics = self._drives_at(z, alpha, q, mach, polar, lags, memory)
            if self.initial == 'steady':
                lags = lags[:4] + (drives[3],)      # f_m in equilibrium with its input
        else:
            st = self.stall
            h = self.dt * periods
            w_mid = (previous.mach + mach) * p.speed_of_sound / p.chord
            weights_p, weights_f, weights_v = self._step_weights(w_mid, h)
            cn_p0, f_static0, c_v0, f_drive0 = self._drives
            cn_prime0, f_lagged0, cn_vortex0, tau_v0, f_moment0 = self._lags
            # (S18), (S19) time-constant factors from the state at the step's start
            separating = f_static0 < f_lagged0
            factor_f, factor_v = _time_factors_float(
                previous.q * (previous.alpha - alpha0), separating, self._stalled, f_lagged0,
                tau_v0, st.t_vl)
            e_p, p_p, q_p = weights_p[1.0]
            e_f, p_f, q_f = weights_f[factor_f]
            e_v, p_v, q_v = weights_v[factor_v]
            cn_prime = e_p * cn_prime0 + p_p * cn_p0 + q_p * cn_p             # (S4)
            stalled = (cn_prime > polar.cn1 + margin
                       or cn_prime < polar.cn2 - margin)                       # (S11)
            tau_v = tau_v0 + w_mid * h if stalled else 0.0
            memory = 1.0 if stalled else (0.0 if q * (alpha - alpha0) > 0.0
                                          else self._memory)                   # (S29)
            alpha_f = cn_prime / cn_alpha + alpha0                             # (S5)
            f_static, dcn, dcm, f_alpha_f = _separation_input_float(
                st, polar, alpha_f, alpha, q, memory)                          # (S20)
            f_lagged = e_f * f_lagged0 + p_f * f_static0 + q_f * f_static     # (S6)
            root = math.sqrt(f_lagged)
            c_v = cn_c * (1.0 - (1.0 + root) * (1.0 + root) * 0.25)           # (S9)
            if stalled and tau_v < st.t_vl:
                cn_vortex = e_v * cn_vortex0 + (1.0 - q_v) * (c_v - c_v0)      # (S10)
            else:
                cn_vortex = e_v * cn_vortex0
            f_drive = self._moment_drive(alpha, q, polar, f_lagged, f_static)
            e_m, p_m, q_m = weights_f[factor_f if separating else T_M_REATTACHING_FACTOR]
            f_moment = e_m * f_moment0 + p_m * f_drive0 + q_m * f_drive      # (S19)
            lags = (cn_prime, f_lagged, cn_vortex, tau_v, f_moment)
            drives = (cn_p, f_static, c_v, f_drive)
            statics = (dcn, dcm, f_alpha_f)
            if stalled and not self._stalled:
                self.onsets += 1
        self._stalled, self._memory = stalled, memory
        self._lags, self._drives = lags, drives
        return _loads(self.stall, polar, alpha, attached, lags, statics, _FLOAT_OPS)

    @property
    def stalled(self):
        """Whether C_N' is beyond the critical C_N1 (or C_N2) now."""
        return self._stalled

    @property
    def extra_values(self):
        """(f'', C_N^v) now, the values of ``STALL_FIELDS`` (zeros before the first step)."""
        return (self._lags[1], self._lags[2]) if self._lags is not None else (0.0, 0.0)


def _initial_stall_lags(initial, cn_p, polar, t_vl, margin):
    """(C_N', f'', C_N^v, tau_v, f_m) at the first sample (see ``StallModel``)."""
    if initial == 'rest':
        return (0.0, 1.0, 0.0, 0.0, 1.0)
    f_static = polar.static(cn_p / polar.cn_alpha + polar.alpha0)[0]
    return (cn_p, f_static, 0.0, t_vl if _stalled(cn_p, polar, margin) else 0.0, f_static)


def _vortex_feed(cn_c, f_lagged):
    """(S9) C_V = C_N^C (1 - K_N), the circulatory lift lost to separation (arrays)."""
    root = np.sqrt(f_lagged)
    return cn_c * (1.0 - (1.0 + root) ** 2 * 0.25)


def _separation_lag(stall, w_mid, h, f_static, f_static0, f_lagged0, kafactor, stalled_prev,
                    tau_prev):
    """(S6) with (S18): f'' over samples, the (T_f, T_v) factors and f_m's weights (S19).

    T_f's factor at a step depends on whether f'' was separating (f' < f'') at the
    step's start, i.e. on f'' itself: the factors are iterated to a fixed point. The
    recurrence is causal, so each pass fixes at least the first step that changed;
    it converges in a few passes (one per switch that moves), exactly to the stepper's
    sequence; each pass recomputes the lag and the factors only from the first step
    whose factor changed, and the weights only where a factor changed.
    """
    f_static_prev = np.concatenate([[f_static0], f_static[:-1]])
    drive = np.concatenate([[f_static0], f_static])
    f_lagged = np.full(f_static.shape, f_lagged0)
    rates = -w_mid / stall.t_f
    f_lagged_prev = np.concatenate([[f_lagged0], f_lagged[:-1]])
    separating = f_static_prev < f_lagged_prev
    factor_f, factor_v = _time_factors(kafactor, separating, stalled_prev, f_lagged_prev,
                                       tau_prev, stall.t_vl, _ARRAY_OPS)
    weights = hold_weights_array(rates / factor_f, h)
    start = 0
    for _ in range(f_static.size + 1):
        f_lagged[start:] = _lag(tuple(column[start:] for column in weights), drive[start:],
                                f_lagged0 if start == 0 else f_lagged[start - 1], False)
        # the factors up to `start` are final (their f'' before it is): only the tail moves
        prev_tail = (f_lagged[start - 1:-1] if start
                     else np.concatenate([[f_lagged0], f_lagged[:-1]]))
        tail = slice(start, None)
        separating[tail] = f_static_prev[tail] < prev_tail
        new_f, factor_v[tail] = _time_factors(kafactor[tail], separating[tail],
                                              stalled_prev[tail], prev_tail, tau_prev[tail],
                                              stall.t_vl, _ARRAY_OPS)
        changed = np.nonzero(new_f != factor_f[tail])[0] + start
        if not changed.size:
            break
        factor_f[tail] = new_f
        start = int(changed[0])
        for column, value in zip(weights, hold_weights_array(
                rates[changed] / factor_f[changed], h[changed])):
            column[changed] = value
    factors = (factor_f, factor_v)
    # (S19) f_m's weights: those of f'' while it separates, T_f / 5 elsewhere [LC]
    moment = tuple(column.copy() for column in weights)
    other = np.nonzero(_moment_factor(separating, factors[0]) != factors[0])[0]
    for column, value in zip(moment, hold_weights_array(
            rates[other] / T_M_REATTACHING_FACTOR, h[other])):
        column[other] = value
    return f_lagged, factors, moment


def _lag(weights, drive, z0, constant):
    """Run a first-order-hold lag over samples; drive[0] is the previous sample's input."""
    if constant:
        return filter_lag(weights, drive, z0)
    decay, hold, ramp = weights
    return linear_recurrence(decay, hold * drive[:-1] + ramp * drive[1:], z0,
                             _block(decay.size))


def _block(n):
    # linear_recurrence's block: about sqrt(n) balances its two sequential sweeps (the
    # sweep within the blocks and the carry across them), at most its default 256.
    return int(min(max(math.isqrt(max(n, 1)), 16), 256))


def _stall_memory(stalled, away, memory0):
    """(S29) the stall memory over samples, vectorized.

    1 where the last stalled sample is later than the last sample moving away from alpha0
    unstalled, 0 where it is earlier, ``memory0`` (the carry) before either.
    """
    index = np.arange(stalled.size)
    last_set = np.maximum.accumulate(np.where(stalled, index, -1))
    last_reset = np.maximum.accumulate(np.where(away & ~stalled, index, -1))
    return np.where(last_set > last_reset, 1.0, np.where(last_reset < 0, memory0, 0.0))


def _vortex_time(stalled, ds, tau0):
    """tau[k] = tau[k-1] + ds[k] while stalled[k], else 0, vectorized (S11)."""
    total = np.cumsum(ds)
    index = np.arange(stalled.size)
    last_reset = np.maximum.accumulate(np.where(stalled, -1, index))
    at_reset = np.where(last_reset >= 0, total[np.maximum(last_reset, 0)], 0.0)
    tau = np.where(last_reset >= 0, total - at_reset, tau0 + total)
    return np.where(stalled, tau, 0.0)


def simulate_stall(params, stall, t, alpha, q, mach, initial='steady', states=False):
    """Solve the stall model over sample arrays, as ``StallModel.step`` would.

    Equal to a loop of ``StallModel.step`` over the same samples up to rounding.
    Parameters as ``simulate`` (``attached.py``), plus ``stall`` (StallParams).

    Parameters
    ----------
    states : bool
        Also return a dict of (N,) arrays: the five stall states and ``stalled``.

    Returns
    -------
    Airloads of (N,) arrays [, dict].

    Examples
    --------
    Three cycles of deep stall (12 +- 10 deg, k = 0.1, M 0.3) with the shipped NACA 0012
    table (source tree), solved at once and stepped; both give the same loads:

    >>> from pathlib import Path
    >>> import numpy as np
    >>> import airfoil_ros
    >>> from airfoil_ros.model import AirfoilParams
    >>> from airfoil_ros.model.stall import load_stall_params, simulate_stall, StallModel
    >>> table = Path(airfoil_ros.__file__).parents[1] / 'config/airfoils/naca0012.yaml'
    >>> stall = load_stall_params(str(table))
    >>> params = AirfoilParams(chord=0.61, speed_of_sound=340.0)
    >>> omega = 2 * 0.1 * 0.3 * 340.0 / 0.61            # k = omega c / (2 V) = 0.1
    >>> t = np.linspace(0.0, 3 * 2 * np.pi / omega, 1501)
    >>> alpha = np.radians(12 + 10 * np.sin(omega * t))
    >>> q = np.radians(10) * omega * np.cos(omega * t) * 0.61 / (0.3 * 340.0)
    >>> loads, states = simulate_stall(params, stall, t, alpha, q, 0.3, states=True)
    >>> model = StallModel(params, stall, t[1] - t[0])
    >>> stepped = np.array([model.step(a, b, 0.3).cn for a, b in zip(alpha, q)])
    >>> bool(np.max(np.abs(loads.cn - stepped)) < 1e-9)
    True
    >>> model.onsets == int(np.count_nonzero(np.diff(states['stalled'].astype(int)) == 1))
    True
    >>> bool(states['stalled'].any()), 2 <= model.onsets <= 3     # one onset a cycle
    (True, True)
    """
    if not isinstance(stall, StallParams):
        raise ParameterError(f'stall = {stall!r}: expected a StallParams')
    if not isinstance(params, AirfoilParams):
        raise ParameterError(f'params = {params!r}: expected an AirfoilParams')
    check_initial(initial)
    t, alpha, q, mach = check_samples(params, t, alpha, q, mach)
    table = stall.table
    bad = (mach < table.mach_range[0]) | (mach > table.mach_range[1])
    if np.any(bad):
        raise ModelInputError(table.mach_error(float(mach[bad].flat[0] if mach.ndim
                                                     else mach)))
    n = t.size
    steps = np.diff(t)
    constant = mach.ndim == 0 and (n < 2 or np.ptp(steps) <= 1e-9 * steps.mean())
    mach_samples = np.broadcast_to(mach, t.shape)
    w_samples = 2.0 * mach_samples * params.speed_of_sound / params.chord
    out = np.empty((4, n))
    record = np.empty((6, n)) if states else None
    carry = None
    for samples, z in lag_chunks(params, t, alpha, q, mach, initial):
        m = float(mach) if mach.ndim == 0 else mach_samples[samples]
        s = SimpleNamespace(**table.scalars(m))
        a, qs = alpha[samples], q[samples]
        inv_m = 1.0 / m
        attached = _attached_terms(params, z, a, qs, inv_m, s)
        cn_c = attached[1]
        cn_p = cn_c + attached[2]
        if carry is None:
            polar = table.at_mach(float(mach_samples[0]))
            margin0 = _onset_margin_float(stall, polar, float(a[0]), float(qs[0]))
            lags0 = _initial_stall_lags(initial, float(cn_p[0]), polar, stall.t_vl, margin0)
            cn_prime, f_lagged, cn_vortex, tau_v, _ = (np.array([x]) for x in lags0)
            alpha_f = cn_prime / s.cn_alpha + s.alpha0
            stalled = np.array([_stalled(lags0[0], polar, margin0)])
            memory = stalled.astype(float)                                     # (S29)
            f_static, dcn, dcm, f_alpha_f = _separation_input(stall, table, alpha_f, a, qs,
                                                              s.alpha0, m, memory)
            c_v = _vortex_feed(cn_c, f_lagged)
            f_drive = _moment_drive(stall, a, qs, s.alpha0, f_lagged, f_static, table, m)
            f_moment = f_drive if initial == 'steady' else np.array([lags0[4]])
        else:
            drives0, lags0, stalled0, memory0 = carry
            k = np.arange(samples.start, samples.stop)
            w_mid = 0.5 * (w_samples[k - 1] + w_samples[k])
            h = steps[k - 1]
            if constant:
                h_mean = (t[-1] - t[0]) / (n - 1)
                weights_p = hold_weights(-float(w_mid[0]) / stall.t_p, h_mean)
            else:
                weights_p = hold_weights_array(-w_mid / stall.t_p, h)
            cn_prime = _lag(weights_p, np.concatenate([[drives0[0]], cn_p]), lags0[0],
                            constant)                                          # (S4)
            margin = _onset_margin(stall, s.cn_alpha, s.alpha0, a, qs)            # (S21)
            stalled = (cn_prime > s.cn1 + margin) | (cn_prime < s.cn2 - margin)
            tau_v = _vortex_time(stalled, w_mid * h, lags0[3])                 # (S11)
            memory = _stall_memory(stalled, qs * (a - s.alpha0) > 0.0, memory0)  # (S29)
            alpha_f = cn_prime / s.cn_alpha + s.alpha0                         # (S5)
            f_static, dcn, dcm, f_alpha_f = _separation_input(
                stall, table, alpha_f, a, qs, s.alpha0, m, memory)             # (S20)
            # (S18) time-constant factors from the state at each step's start
            alpha0_prev = s.alpha0 if np.ndim(s.alpha0) == 0 else np.concatenate(
                [[s.alpha0[0]], s.alpha0[:-1]])
            kafactor = q[k - 1] * (alpha[k - 1] - alpha0_prev)
            stalled_prev = np.concatenate([[stalled0], stalled[:-1]])
            tau_prev = np.concatenate([[lags0[3]], tau_v[:-1]])
            f_lagged, factors, weights_m = _separation_lag(
                stall, w_mid, h, f_static, drives0[1], lags0[1], kafactor, stalled_prev,
                tau_prev)                                                      # (S6)
            c_v = _vortex_feed(cn_c, f_lagged)                                 # (S9)
            f_drive = _moment_drive(stall, a, qs, s.alpha0, f_lagged, f_static, table, m)
            weights_v = hold_weights_array(-w_mid / (stall.t_v * factors[1]), h)
            feeding = stalled & (tau_v < stall.t_vl)
            increments = np.diff(np.concatenate([[drives0[2]], c_v]))
            cn_vortex = linear_recurrence(weights_v[0], np.where(
                feeding, (1.0 - weights_v[2]) * increments, 0.0), lags0[2],
                _block(increments.size))                                       # (S10)
            f_moment = _lag(weights_m, np.concatenate([[drives0[3]], f_drive]), lags0[4],
                            False)                                             # (S19)
        lags = (cn_prime, f_lagged, cn_vortex, tau_v, f_moment)
        loads = _loads(stall, s, a, attached, lags, (dcn, dcm, f_alpha_f), _ARRAY_OPS)
        for row, value in zip(out[:, samples], loads):
            row[...] = value
        if states:
            for row, value in zip(record[:, samples], lags + (stalled,)):
                row[...] = value
        carry = ((float(cn_p[-1]), float(f_static[-1]), float(c_v[-1]), float(f_drive[-1])),
                 tuple(float(x[-1]) for x in lags), bool(stalled[-1]), float(memory[-1]))
    if states:
        names = STALL_STATE_NAMES + ('stalled',)
        values = dict(zip(names, record))
        values['stalled'] = values['stalled'].astype(bool)
        return Airloads(*out), values
    return Airloads(*out)
