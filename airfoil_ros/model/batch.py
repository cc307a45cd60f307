# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The attached model of N sections stepped together (a wing or blade by strip theory).

Pure numpy (no ROS). Each section is the model of ``attached.py`` with its own
``AirfoilParams`` (chord, indicial coefficients, tables...), pitch axis and
Mach number; the sections do not interact. States, as ``Model``'s for each
section:

==========  ===========  ===============================================
array       shape        meaning
==========  ===========  ===============================================
z           (N, 8)       the eight lags of each section (``STATE_NAMES``)
alpha       (N,)         angle of attack at the last instant [rad]
q           (N,)         nondimensional pitch rate alpha_dot c / V [-]
mach        (N,)         Mach number at the last instant [-]
==========  ===========  ===============================================

One ``BatchModel.step`` is the same arithmetic as ``Model.step`` of each
section in the same order, on arrays: a section equals an independent ``Model``
to rounding (the exponentials are numpy's instead of math's).
"""

from dataclasses import replace
import math
from types import SimpleNamespace
from typing import NamedTuple, Optional, Sequence, Tuple, Union

from airfoil_ros.model.attached import (
    AirfoilParams, Airloads, check_initial, check_periods, decay_rates, HOLDS,
    ModelInputError, ParameterError, simulate,
)
from airfoil_ros.model.kinematics import joint_inputs
from airfoil_ros.model.lags import cubic_hold_weights_array, hold_weights_array
import numpy as np

__all__ = ['BatchModel', 'BatchState', 'section_params', 'simulate_sections']

# Fields of AirfoilParams used as arrays (one value a section) by decay_rates and the
# output equations.
_SCALAR_FIELDS = ('chord', 'speed_of_sound', 'kr', 'a1', 'a2', 'b1', 'b2', 'a3', 'a4', 'b3',
                  'b4', 'b5')


class BatchState(NamedTuple):
    """What ``BatchModel`` carries between steps (arrays as in the module's table)."""

    z: np.ndarray
    alpha: np.ndarray
    q: np.ndarray
    mach: np.ndarray


def section_params(params: Union[AirfoilParams, Sequence[AirfoilParams]],
                   count: Optional[int] = None,
                   chords=None) -> Tuple[AirfoilParams, ...]:
    """Return one AirfoilParams a section.

    Parameters
    ----------
    params : AirfoilParams or sequence of AirfoilParams
        Shared by every section, or one a section.
    count : int, optional
        Number of sections N (needed only when nothing else gives it).
    chords : (N,) array_like, optional
        Chord of each section [m], replacing the params' chord.

    Raises
    ------
    ParameterError
        No section, a count that disagrees, or a bad chord (named by index).
    """
    if isinstance(params, AirfoilParams):
        shared = params
        params = None
    else:
        params = tuple(params)
        for index, item in enumerate(params):
            if not isinstance(item, AirfoilParams):
                raise ParameterError(f'params[{index}] = {item!r}: expected an AirfoilParams')
    sizes = {name: size for name, size in (
        ('params', None if params is None else len(params)), ('count', count),
        ('chords', None if chords is None else len(chords))) if size is not None}
    if len(set(sizes.values())) > 1:
        raise ParameterError(f'section counts disagree: {sizes}')
    if not sizes or min(sizes.values()) < 1:
        raise ParameterError(f'no sections: give a count >= 1, chords or a params list '
                             f'(got {sizes or "none"})')
    n = next(iter(sizes.values()))
    if params is None:
        params = (shared,) * n
    if chords is not None:
        updated = []
        for index, (item, chord) in enumerate(zip(params, chords)):
            try:
                updated.append(replace(item, chord=chord))
            except ParameterError as error:
                raise ParameterError(f'section {index}: {error}') from None
        params = tuple(updated)
    return params


# Internal row order of the lags: the three that enter the outputs as themselves
# (circulatory: circ_1, circ_2, circ_m_q) first, then the five that enter as
# (input - lag) (impulsive), so one slice tells them apart; STATE_NAMES order
# outside (``state``).
_ORDER = [0, 1, 6, 2, 3, 4, 5, 7]
_UNORDER = np.argsort(_ORDER)
_LAG_ITSELF = slice(0, 3)


def _drives(alpha, q):
    """(8, N): the driving input of each lag in ``_ORDER`` (alpha_34 = alpha + q/2).

    Rows 3 and 2 are alpha and q themselves.
    """
    alpha_34 = alpha + 0.5 * q
    return np.array((alpha_34, alpha_34, q, alpha, q, alpha, alpha, q))


def _as_sections(name, value, n):
    """Return a float or (N,) array as a float (N,) array; ModelInputError otherwise."""
    array = np.asarray(value, dtype=float)
    if array.ndim == 0:
        return np.full(n, float(array))
    if array.shape != (n,):
        raise ModelInputError(f'{name} has shape {array.shape}: expected ({n},), one value '
                              'a section, or one float for all')
    return array


def _first_bad(name, array):
    index = int(np.argmax(~np.isfinite(array)))
    return ModelInputError(f'{name}[{index}] = {array[index]} is not finite: expected a '
                           'finite number')


class BatchModel:
    """Exact fixed-step stepper of N independent sections at once.

    Parameters
    ----------
    params : AirfoilParams or sequence of N AirfoilParams
        Shared, or one a section (see ``section_params``).
    dt : float
        Step [s], > 0.
    initial : {'steady', 'rest'}
        As ``Model``'s, for every section.
    count : int, optional
        N, when ``params`` is shared and no other array gives it.
    chords : (N,) array_like, optional
        Chord of each section [m], replacing the params' chord.
    pitch_axes : (N,) array_like, optional
        Pitch axis of each section [fraction of chord from the leading edge],
        used by ``joint_inputs`` (default 0.25).

    Examples
    --------
    Three sections of different chords at M = 0.4, 0.5, 0.6 in a steady 2 deg:

    >>> import math
    >>> wing = BatchModel(AirfoilParams(), 0.001, chords=[0.4, 0.3, 0.2])
    >>> loads = wing.step(math.radians(2.0), 0.0, [0.4, 0.5, 0.6])
    >>> loads.cn.round(4).tolist()              # 2 pi / beta alpha
    [0.2393, 0.2533, 0.2742]
    >>> wing.state.z.shape
    (3, 8)
    """

    def __init__(self, params, dt: float, initial: str = 'steady',
                 count: Optional[int] = None, chords=None, pitch_axes=None):
        if not (isinstance(dt, (int, float)) and math.isfinite(dt) and dt > 0):
            raise ModelInputError(f'dt = {dt} must be a finite number > 0 [s]')
        check_initial(initial)
        if count is None and chords is None and isinstance(params, AirfoilParams) and (
                pitch_axes is not None):
            count = len(pitch_axes)            # the only array that gives N
        self.sections = section_params(params, count, chords)
        n = len(self.sections)
        axes = np.full(n, 0.25) if pitch_axes is None else np.asarray(pitch_axes, float)
        if axes.shape != (n,):
            raise ParameterError(f'pitch_axes has {axes.size} entries for {n} sections')
        for index, axis in enumerate(axes):
            if not 0.0 <= axis <= 1.0:
                raise ParameterError(f'pitch_axes[{index}] = {axis} is outside [0, 1] '
                                     '(fraction of the chord from the leading edge)')
        self.pitch_axes = axes
        self.dt = float(dt)
        self.initial = initial
        self._arrays = SimpleNamespace(**{
            name: np.array([getattr(p, name) for p in self.sections])
            for name in _SCALAR_FIELDS})
        low_high = np.array([p.mach_range for p in self.sections])
        self._mach_low, self._mach_high = low_high[:, 0], low_high[:, 1]
        self._weights_key = None
        self._weights = None
        self._mach_given = self._mach_checked = None
        self._weights_mach = self._weights_kind = None
        self._output_key = self._output_mach = None
        self._outputs = None
        self.reset()

    @property
    def count(self) -> int:
        """Return the number of sections N."""
        return len(self.sections)

    @property
    def chords(self) -> np.ndarray:
        """Chord of each section [m], (N,)."""
        return self._arrays.chord

    def reset(self) -> None:
        """Forget the state: the next ``step`` sets it again from ``initial``."""
        self._z = None
        self._drive = None
        self._alpha = self._q = self._mach = None

    @property
    def state(self) -> Optional[BatchState]:
        """State (a BatchState of copies), or None before the first step; assign to restore."""
        if self._z is None:
            return None
        return BatchState(self._z[_UNORDER].T, self._alpha.copy(), self._q.copy(),
                          self._mach.copy())

    @state.setter
    def state(self, value):
        if value is None:
            self.reset()
            return
        n = self.count
        z = np.array(value.z, dtype=float)
        if z.shape != (n, 8):
            raise ModelInputError(f'state z has shape {z.shape}: expected ({n}, 8)')
        if not np.all(np.isfinite(z)):
            raise ModelInputError('state z is not finite')
        alpha, q, mach = self._checked(value.alpha, value.q, value.mach)
        self._z = z.T[_ORDER]
        self._drive = _drives(alpha, q)
        self._alpha, self._q, self._mach = self._drive[3], self._drive[2], mach

    def _checked(self, alpha, q, mach):
        n = self.count
        alpha = _as_sections('alpha', alpha, n)
        q = _as_sections('q', q, n)
        if not (np.isfinite(alpha).all() and np.isfinite(q).all()):
            raise _first_bad('alpha' if not np.isfinite(alpha).all() else 'q',
                             alpha if not np.isfinite(alpha).all() else q)
        return alpha, q, self._checked_mach(mach)

    def _checked_mach(self, mach):
        mach = np.array(_as_sections('mach', mach, self.count))      # our own copy
        bad = ~((mach >= self._mach_low) & (mach <= self._mach_high) & (mach < 1.0))
        if bad.any():
            index = int(np.argmax(bad))
            reason = self.sections[index].mach_error(float(mach[index]))
            raise ModelInputError(f'section {index}: {reason}')
        return mach

    def _step_weights(self, cubic, mach, h):
        """Weights of the step from ``self._mach`` to ``mach``, cached.

        ``mach`` is the same object as ``self._mach`` while a float Mach holds
        (``step`` keeps its checked copy), so a steady run skips the key.
        """
        if mach is self._mach and mach is self._weights_mach and (
                cubic, h) == self._weights_kind:
            return self._weights
        mach_mid = 0.5 * (self._mach + mach)
        key = (cubic, mach_mid.tobytes(), h)
        if key != self._weights_key:
            rates = np.array(decay_rates(self._arrays, mach_mid))[_ORDER]  # (8, N)
            weights = cubic_hold_weights_array if cubic else hold_weights_array
            self._weights = weights(rates, h)
            self._weights_key = key
        self._weights_mach, self._weights_kind = mach, (cubic, h)
        return self._weights

    def _output_coefficients(self, mach):
        """(G, C_N_alpha) at the sections' Mach; G is (3, 8, N), cached while Mach holds.

        The output equations (``attached.lag_loads``) are linear in
        ``w = (z1, z2, v3 - z3, v4 - z4, v5 - z5, v6 - z6, z7, v8 - z8)`` (v the
        driving inputs): ``(C_N, C_M, alpha_E) = sum_i G[:, i] w_i``, one
        product-sum instead of a dozen operations on (N,) arrays. The differences
        ``v_i - z_i`` are formed first, as ``Model`` does: their 1/M factors
        would otherwise cancel in floating point at low Mach.
        """
        if mach is self._output_mach:
            return self._outputs
        key = mach.tobytes()
        self._output_mach = mach
        if key != self._output_key:
            p = self._arrays
            cna = np.array([s.lift_slope(float(m)) for s, m in zip(self.sections, mach)])
            x_ac = np.array([s.aerodynamic_centre(float(m))
                             for s, m in zip(self.sections, mach)])
            inv_m = 1.0 / mach
            zero = np.zeros_like(mach)
            cn_row = (cna * p.a1, cna * p.a2, 4.0 * inv_m, inv_m, zero, zero, zero, zero)
            cm_row = ((0.25 - x_ac) * cna * p.a1, (0.25 - x_ac) * cna * p.a2, zero, zero,
                      -p.a3 * inv_m, -p.a4 * inv_m, -cna / 16.0, -7.0 / 12.0 * inv_m)
            alpha_e_row = (p.a1, p.a2, zero, zero, zero, zero, zero, zero)
            gains = np.array([cn_row, cm_row, alpha_e_row])[:, _ORDER]     # (3, 8, N)
            self._outputs = (gains, cna)
            self._output_key = key
        return self._outputs

    def _loads(self, z, drive, alpha, mach):
        gains, cn_alpha = self._output_coefficients(mach)
        w = drive - z
        w[_LAG_ITSELF] = z[_LAG_ITSELF]
        cn, cm, alpha_e = np.einsum('kin,in->kn', gains, w)
        cc = cn_alpha * alpha_e * alpha_e
        return Airloads(cn, cm, cc, cn * np.sin(alpha) - cc * np.cos(alpha))

    def step(self, alpha, q, mach, periods: Union[int, float] = 1, start_rates=None,
             end_rates=None) -> Airloads:
        """Advance every section ``periods * dt`` to the new inputs; return their loads.

        Parameters
        ----------
        alpha, q, mach : (N,) array_like or float
            Angle of attack [rad], nondimensional pitch rate [-] and Mach [-] of
            each section at the new instant (a float: the same for all).
        periods : int or float
            As ``Model.step``'s.
        start_rates, end_rates : ((N,), (N,)), optional
            ``(alpha_dot [rad/s], q_dot [1/s])`` of each section at the previous
            and the new instant: the cubic hold, as ``Model.step``'s.

        Returns
        -------
        Airloads of (N,) arrays. The first call only sets the state.

        Raises
        ------
        ModelInputError
            A non-finite input or a Mach out of a section's range (named by
            index); the state is unchanged.
        """
        n = self.count
        alpha = _as_sections('alpha', alpha, n)
        q = _as_sections('q', q, n)
        drive = _drives(alpha, q)                                     # (8, N)
        # alpha_34 = alpha + q/2 is finite only where alpha and q are: a finite sum of
        # it means every input is (an overflowing sum goes on to the full check)
        if not math.isfinite(drive[0].sum()):
            for name, values in (('alpha', alpha), ('q', q)):
                if not np.isfinite(values).all():
                    raise _first_bad(name, values)
        if not (isinstance(mach, float) and mach == self._mach_given):
            self._mach_checked = self._checked_mach(mach)      # (an array: every step)
            self._mach_given = mach if isinstance(mach, float) else None
        mach = self._mach_checked
        cubic = self._checked_rates(start_rates, end_rates)
        if self._z is None:
            z = drive.copy() if self.initial == 'steady' else np.zeros((8, n))
        else:
            h = self.dt * check_periods(periods)
            weights = self._step_weights(cubic is not None, mach, h)
            if cubic is not None:
                # (L4) of lags.py with the slopes h v' of the driving inputs
                e, w0, w1, s0, s1 = weights
                z = (e * self._z + w0 * self._drive + w1 * drive
                     + s0 * (h * _drives(*cubic[0])) + s1 * (h * _drives(*cubic[1])))
            else:
                e, p, w = weights
                z = e * self._z + p * self._drive + w * drive
        self._z, self._drive = z, drive
        # the drive rows 3 and 2 are our copies of alpha and q (the caller may reuse its)
        self._alpha, self._q, self._mach = drive[3], drive[2], mach
        return self._loads(z, drive, drive[3], mach)

    def _checked_rates(self, start_rates, end_rates):
        """None (first-order hold) or the rates as ((alpha_dot, q_dot), (alpha_dot, q_dot))."""
        if (start_rates is None) != (end_rates is None):
            raise ModelInputError('start_rates and end_rates go together: give both (cubic '
                                  'hold) or neither (first-order hold)')
        if start_rates is None:
            return None
        checked = []
        for name, rates in (('start_rates', start_rates), ('end_rates', end_rates)):
            if len(rates) != 2:
                raise ModelInputError(f'{name} has {len(rates)} entries: expected '
                                      '(alpha_dot, q_dot)')
            pair = tuple(_as_sections(f'{name} {part}', values, self.count)
                         for part, values in zip(('alpha_dot', 'q_dot'), rates))
            for part, values in zip(('alpha_dot', 'q_dot'), pair):
                if not np.isfinite(values).all():
                    raise _first_bad(f'{name} {part}', values)
            checked.append(pair)
        return tuple(checked)

    def joint_inputs(self, theta, theta_dot, h_dot, mach, alpha_offset=0.0):
        """(alpha, q) of each section from its pitch and plunge joints (``kinematics``).

        Arguments are (N,) arrays or floats (rad, rad/s, m/s, -, rad), with each
        section's chord and pitch axis.
        """
        return joint_inputs(theta, theta_dot, h_dot, mach, self._arrays.chord,
                            self._arrays.speed_of_sound, self.pitch_axes, alpha_offset)


def simulate_sections(params, t, alpha, q, mach, initial: str = 'steady',
                      hold: str = 'linear', count: Optional[int] = None,
                      chords=None, alpha_dot=None, q_dot=None) -> Airloads:
    """``simulate`` of each section over the same sample times; Airloads of (T, N).

    Parameters
    ----------
    params, count, chords
        As ``BatchModel``'s (``section_params``).
    t : (T,) array_like
        Sample times [s], strictly increasing.
    alpha, q, mach : array_like broadcastable to (T, N)
        Per sample and section: a (T, N) array; an (N,) array is constant in
        time, a (T, 1) array the same for every section, a float both.
    initial, hold
        As ``simulate``'s.
    alpha_dot, q_dot : array_like broadcastable to (T, N), optional
        Rates for the cubic hold [rad/s, 1/s], as ``simulate``'s (default: from
        the samples).
    """
    if hold not in HOLDS:
        raise ModelInputError(f'hold = {hold!r} is not one of {HOLDS}')
    sections = section_params(params, count, chords)
    t = np.asarray(t, dtype=float)
    shape = (t.size, len(sections))
    inputs = []
    for name, value in (('alpha', alpha), ('q', q), ('mach', mach), ('alpha_dot', alpha_dot),
                        ('q_dot', q_dot)):
        if value is None:
            inputs.append(None)
            continue
        try:
            inputs.append(np.broadcast_to(np.asarray(value, dtype=float), shape))
        except ValueError:
            raise ModelInputError(f'{name} has shape {np.shape(value)}: expected an array '
                                  f'broadcastable to (samples, sections) = {shape}') from None
    out = np.empty((4,) + shape)
    for index, section in enumerate(sections):
        alpha_i, q_i, mach_i, alpha_dot_i, q_dot_i = (
            None if array is None else array[:, index] for array in inputs)
        loads = simulate(section, t, alpha_i, q_i, mach_i, initial=initial, hold=hold,
                         alpha_dot=alpha_dot_i, q_dot=q_dot_i)
        out[:, :, index] = loads
    return Airloads(*out)
