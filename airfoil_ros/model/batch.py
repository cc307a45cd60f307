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

One ``BatchModel.step`` is the exact step of ``Model.step`` for each section,
on arrays, with the five lags that enter the outputs as ``v - z`` kept as that
difference (the constants below): a section equals an independent ``Model`` to
rounding (``test/test_batch.py``: 1e-13, the Mach floor 0.001 included).
"""

from dataclasses import replace
import math
from types import SimpleNamespace
from typing import NamedTuple, Optional, Sequence, Tuple, Union

from airfoil_ros.model.attached import (
    _INPUT_MAP, _new_loads, AirfoilParams, Airloads, check_initial, check_periods,
    decay_rates, HOLDS, ModelInputError, ParameterError, simulate,
)
from airfoil_ros.model.kinematics import joint_inputs
from airfoil_ros.model.lags import cubic_hold_weights_array, hold_weights_array
import numpy as np

__all__ = ['BatchModel', 'BatchState', 'Sections', 'section_params', 'simulate_sections']

# Fields of AirfoilParams used as arrays (one value a section) by decay_rates and the
# output equations.
_SCALAR_FIELDS = ('chord', 'speed_of_sound', 'kr', 'a1', 'a2', 'b1', 'b2', 'a3', 'a4', 'b3',
                  'b4', 'b5')


class BatchState:
    """What ``BatchModel`` carries between steps (arrays as in the module's table).

    ``BatchState(z, alpha, q, mach)``. A state taken from a model
    (``BatchModel.state``) keeps a copy of the model's working slots (the lags y
    and the driving inputs of both turns), so that restoring it is exact and, into
    the model it came from, a copy back; its ``z``, ``alpha`` and ``q`` are formed
    when first read.
    """

    _fields = ('z', 'alpha', 'q', 'mach')

    def __init__(self, z, alpha, q, mach):
        self._z, self._alpha, self._q, self.mach = z, alpha, q, mach
        self.working_lags = None
        self.source = self.slots = self.drives = None

    @classmethod
    def of_slots(cls, source, slots, drives, mach):
        """Return the state of ``source``'s slots 2..4 (a copy), its last inputs in ``drives``."""
        state = cls(None, None, None, mach)
        state.source, state.slots, state.drives = source, slots, drives
        state.working_lags = slots[LAGS - 2]
        return state

    @property
    def alpha(self) -> np.ndarray:
        """Return the angle of attack of each section at the last instant [rad], (N,)."""
        if self._alpha is None:
            self._alpha = self.slots[self.drives][_ALPHA_ROW]
        return self._alpha

    @property
    def q(self) -> np.ndarray:
        """Return the nondimensional pitch rate of each section at the last instant, (N,)."""
        if self._q is None:
            self._q = self.slots[self.drives][_Q_ROW]
        return self._q

    @property
    def z(self) -> np.ndarray:
        """Return the eight lags of each section, (N, 8)."""
        if self._z is None:
            lags = self.working_lags
            drives = _INPUT_MAP @ np.array((self.alpha, self.q))
            self._z = np.subtract(drives, lags, where=_AS_DIFFERENCE[:, None],
                                  out=lags.copy()).T
        return self._z

    def __iter__(self):
        """Unpack as (z, alpha, q, mach)."""
        return iter((self.z, self.alpha, self.q, self.mach))

    def __repr__(self):
        """Show the fields."""
        return 'BatchState(' + ', '.join(f'{name}={value!r}' for name, value in zip(
            self._fields, self)) + ')'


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


# The working state: each section's eight lags as the terms its outputs take. The
# output equations (``attached.lag_loads``) use circ_1, circ_2 and circ_m_q as
# themselves and the other five as ``v - z`` (v the lag's driving input): the batch
# keeps those five as ``y = v - z`` (z = v - y exact), so that the outputs are one
# product of the gains with y, with no difference formed at a step (their 1/M factors
# would cancel in floating point at low Mach if ``v`` and ``z`` were weighted apart).
# From z1 = E z0 + W0 v0 + W1 v1 (+ S0 s0 + S1 s1) of lags.py and E + W0 + W1 = 1:
#     y1 = v1 - z1 = E y0 + (1 - W1) (v1 - v0) - S0 s0 - S1 s1.
_ENTERS_ITSELF = np.array([True, True, False, False, False, False, True, False])
_AS_DIFFERENCE = ~_ENTERS_ITSELF
# Slots of the working array (7, 8, N): the working lags y in slot 3 between the two
# slots of driving inputs v, which take turns (a step's new inputs land in one, the
# previous step's stay in the other: nothing is copied), each with the slots of the
# cubic hold's driving rates v0', v1' on its outer side:
#     0 v0'   1 v1'   2 v (turn 0 new)   3 y   4 v (turn 1 new)   5 v0'   6 v1'
# so that in either turn the inputs' matrix product writes one contiguous block and
# the new lags are one product of the weights with one contiguous window of slots
# (2..4, first-order hold; 0..4 or 2..6, cubic) and one sum over it, into slot 3.
SLOTS, LAGS = 7, 3
# The weights of lags.py in this order: E, W0, W1 (first-order hold: E, P, Q), S0, S1.
_E, _W0, _W1, _S0, _S1 = range(5)


class _Turn(NamedTuple):
    """Where a step's inputs go and which weights meet which slot, in one turn."""

    new: int                # slot of the new driving inputs
    old: int                # slot of the previous step's
    linear: slice           # the first-order hold's window of slots
    linear_order: tuple     # its weights, slot by slot
    cubic: slice            # the cubic hold's window of slots
    cubic_order: tuple
    cubic_block: slice      # the slots its inputs' product writes
    cubic_drives: np.ndarray


class _Plan(NamedTuple):
    """The arrays of one hold in one turn (views of the working array)."""

    drives: np.ndarray      # the inputs' matrix, (8, 2) or (24, 6)
    driven: np.ndarray      # the slots it writes, (8 or 24, N)
    new: np.ndarray         # the new driving inputs v, (8, N)
    window: np.ndarray      # the weights' window of slots
    terms: np.ndarray       # the products of the weights and the window
    terms_rows: np.ndarray  # the same, a row a slot, (3 or 5, 8 N)
    ones: np.ndarray        # (3 or 5,) ones: the sum over the slots, one product


# The rows of v that are alpha and q themselves (``_INPUT_MAP``).
_ALPHA_ROW, _Q_ROW = 2, 3


def _drives(*blocks):
    # One matrix product turns the inputs into the driving inputs a step needs, each
    # product by 0, 0.5 or 1 exact and alpha + 0.5 q rounded once, as in Model:
    # [alpha; q] (2, N) -> (8, N), or [alpha; q; alpha_dot0; q_dot0; alpha_dot1;
    # q_dot1] (6, N) -> the three slots of ``blocks`` (input pairs 0, 1, 2), (24, N).
    drives = np.zeros((24, 6))
    for row, pair in enumerate(blocks):
        drives[8 * row:8 * row + 8, 2 * pair:2 * pair + 2] = _INPUT_MAP
    return drives


_TURNS = (
    _Turn(2, 4, slice(2, 5), (_W1, _E, _W0), slice(0, 5), (_S0, _S1, _W1, _E, _W0),
          slice(0, 3), _drives(1, 2, 0)),
    _Turn(4, 2, slice(2, 5), (_W0, _E, _W1), slice(2, 7), (_W0, _E, _W1, _S0, _S1),
          slice(4, 7), _drives(0, 1, 2)),
)
# Added to alpha: the arguments of sin(alpha) and cos(alpha) = sin(alpha + pi/2), (2, 1).
_QUARTER_TURN = np.array([[0.0], [0.5 * math.pi]])
# The weight of the dot product that tells finite inputs (``BatchModel._inputs``).
_TINY = 2.0 ** -1000
# Cached weights of distinct (hold, Mach, step) kept at most (a Mach that varies at
# every step recomputes them anyway).
_WEIGHTS_CACHE_SIZE = 16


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


def _read_only(array):
    array.flags.writeable = False
    return array


class Sections:
    """N sections of a wing: their AirfoilParams and pitch axes, validated.

    The part ``BatchModel`` and ``batch_stall.BatchStallModel`` share: the
    sections' parameters (``section_params``), their chords and pitch axes, and
    the inputs (alpha, q) of each from its pitch and plunge joints.

    Parameters
    ----------
    params, count, chords
        As ``section_params``'.
    pitch_axes : (N,) array_like, optional
        Pitch axis of each section [fraction of chord from the leading edge]
        (default 0.25).
    """

    def __init__(self, params, count=None, chords=None, pitch_axes=None):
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
        self._arrays = SimpleNamespace(**{
            name: np.array([getattr(p, name) for p in self.sections])
            for name in _SCALAR_FIELDS})

    @property
    def count(self) -> int:
        """Return the number of sections N."""
        return len(self.sections)

    @property
    def chords(self) -> np.ndarray:
        """Chord of each section [m], (N,)."""
        return self._arrays.chord

    def joint_inputs(self, theta, theta_dot, h_dot, mach, alpha_offset=0.0):
        """(alpha, q) of each section from its pitch and plunge joints (``kinematics``).

        Arguments are (N,) arrays or floats (rad, rad/s, m/s, -, rad), with each
        section's chord and pitch axis.
        """
        return joint_inputs(theta, theta_dot, h_dot, mach, self._arrays.chord,
                            self._arrays.speed_of_sound, self.pitch_axes, alpha_offset)


def state_lags(value, count) -> np.ndarray:
    """Return a state's lags ``value.z`` as a new (count, 8) array, checked.

    Raises ModelInputError naming the shape when it is not (count, 8), or when a
    lag is not finite.
    """
    z = np.array(value.z, dtype=float)
    if z.shape != (count, 8):
        raise ModelInputError(f'state z has shape {z.shape}: expected ({count}, 8)')
    if not np.all(np.isfinite(z)):
        raise ModelInputError('state z is not finite')
    return z


class BatchModel(Sections):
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

    Notes
    -----
    A step costs a fixed number of numpy calls whatever N (11: the inputs
    stacked and checked by one dot product, one matrix product for every driving
    input, one product and one matrix product (a sum) for the eight lags, one
    matrix product for C_N, C_M and alpha_E, then C_C, and C_D from one sine of
    2 N values, a product and a difference); the weights and output gains are
    computed once per Mach and step and cached.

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
        super().__init__(params, count, chords, pitch_axes)
        n = self.count
        self.dt = float(dt)
        self.initial = initial
        low_high = np.array([p.mach_range for p in self.sections])
        self._mach_low, self._mach_high = low_high[:, 0], low_high[:, 1]
        self._slots = slots = np.zeros((SLOTS, 8, n))
        self._lags = slots[LAGS]
        self._lags_flat = self._lags.reshape(-1)
        terms = np.empty((5, 8, n))
        self._plans = tuple(tuple(
            _Plan(drives, driven, slots[turn.new], slots[window], terms[:size],
                  terms[:size].reshape(size, -1), np.ones(size))
            for drives, driven, window, size in (
                (_INPUT_MAP, slots[turn.new], turn.linear, 3),
                (turn.cubic_drives, slots[turn.cubic_block].reshape(24, n), turn.cubic, 5)))
            for turn in _TURNS)
        self._tiny = {(rows, n): np.full((rows, n), _TINY) for rows in (2, 6)}
        self._weights_cache = {}
        self._weights = self._weights_mach = self._weights_kind = None
        self._mach_given = self._mach_checked = None
        self._output_key = self._output_mach = None
        self._outputs = None
        self.reset()

    def reset(self) -> None:
        """Forget the state: the next ``step`` sets it again from ``initial``."""
        self._mach = None                # None: no state
        self._turn = 0

    @property
    def state(self) -> Optional[BatchState]:
        """State, or None before the first step; assign to restore.

        ``z`` is a new array; alpha, q and mach are read-only arrays that no
        later step changes.
        """
        if self._mach is None:
            return None
        # one copy of the slots 2..4: the driving inputs of both turns and the lags
        kept = self._slots[2:5].copy()
        kept.flags.writeable = False
        return BatchState.of_slots(self, kept, _TURNS[self._turn].old - 2, self._mach)

    @state.setter
    def state(self, value):
        if value is None:
            self.reset()
            return
        if getattr(value, 'source', None) is self:      # taken from this model: copied back
            np.copyto(self._slots[_TURNS[self._turn].old], value.slots[value.drives])
            np.copyto(self._lags, value.working_lags)
            self._mach = value.mach
            return
        lags = getattr(value, 'working_lags', None)
        if lags is None or lags.shape != self._lags.shape:
            lags = None
            z = state_lags(value, self.count).T
        alpha, q = self._checked_inputs(value.alpha, value.q, None, None)
        mach = self._checked_mach(value.mach)
        drives = self._slots[_TURNS[self._turn].old]
        np.dot(_INPUT_MAP, (alpha, q), out=drives)
        if lags is not None:                    # taken from a model: exact
            np.copyto(self._lags, lags)
        else:
            np.copyto(self._lags, z)
            np.subtract(drives, z, where=_AS_DIFFERENCE[:, None], out=self._lags)
        self._mach = mach

    def _drive(self, plan, alpha, q, start_rates, end_rates):
        """Write the step's driving inputs (``plan.driven``) from its inputs, checked finite.

        The usual call (arrays of N floats) costs one stacking, one dot product
        with ``_TINY`` (finite for finite values, at most 6 N 2**24; NaN or
        infinite otherwise, and no floating-point warning but for +inf and -inf
        together, where a product with zeros would warn at any inf) and the
        matrix product. Otherwise ``_checked_inputs`` names the first bad input.
        """
        if (start_rates is None) != (end_rates is None):
            raise ModelInputError('start_rates and end_rates go together: give both (cubic '
                                  'hold) or neither (first-order hold)')
        try:
            inputs = np.array((alpha, q) if start_rates is None else (
                alpha, q, *start_rates, *end_rates), dtype=float)
        except (TypeError, ValueError):
            inputs = None
        tiny = self._tiny.get(None if inputs is None else inputs.shape)
        if tiny is None or not math.isfinite(np.vdot(inputs, tiny)):
            inputs = np.array(self._checked_inputs(alpha, q, start_rates, end_rates))
        np.dot(plan.drives, inputs, out=plan.driven)

    def _checked_inputs(self, alpha, q, start_rates, end_rates):
        """(alpha, q[, rates...]) as (N,) arrays; ModelInputError naming the first bad."""
        n = self.count
        inputs = [_as_sections('alpha', alpha, n), _as_sections('q', q, n)]
        for name, values in zip(('alpha', 'q'), inputs):
            if not np.isfinite(values).all():
                raise _first_bad(name, values)
        for name, rates in (('start_rates', start_rates), ('end_rates', end_rates)):
            if rates is None:
                continue
            if len(rates) != 2:
                raise ModelInputError(f'{name} has {len(rates)} entries: expected '
                                      '(alpha_dot, q_dot)')
            for part, values in zip(('alpha_dot', 'q_dot'), rates):
                values = _as_sections(f'{name} {part}', values, n)
                if not np.isfinite(values).all():
                    raise _first_bad(f'{name} {part}', values)
                inputs.append(values)
        return inputs

    def _mach_of(self, mach):
        """Return the checked Mach array: the same object while the given Mach holds."""
        if isinstance(mach, float):
            if mach != self._mach_given:
                self._mach_checked = self._checked_mach(mach)
                self._mach_given = mach
            return self._mach_checked
        self._mach_given = None
        checked = self._mach_checked
        if (checked is None or type(mach) is not np.ndarray or mach.shape != checked.shape
                or (mach != checked).any()):
            self._mach_checked = checked = self._checked_mach(mach)
        return checked

    def _checked_mach(self, mach):
        mach = np.array(_as_sections('mach', mach, self.count))      # our own copy
        bad = ~((mach >= self._mach_low) & (mach <= self._mach_high) & (mach < 1.0))
        if bad.any():
            index = int(np.argmax(bad))
            reason = self.sections[index].mach_error(float(mach[index]))
            raise ModelInputError(f'section {index}: {reason}')
        return _read_only(mach)

    def _step_weights(self, cubic, mach, h):
        """Weights of the slots for the step from ``self._mach`` to ``mach``, by turn.

        A pair (turn 0, turn 1) of (3 or 5, 8, N) arrays, each in the order of its
        turn's window of slots. Cached by hold, Mach and step; while a Mach holds,
        ``mach`` is the same object as ``self._mach`` and ``step`` skips the key.
        """
        mach_mid = 0.5 * (self._mach + mach)
        key = (cubic, mach_mid.tobytes(), h)
        weights = self._weights_cache.get(key)
        if weights is None:
            rates = np.array(decay_rates(self._arrays, mach_mid))          # (8, N)
            if cubic:
                # (L4) of lags.py, the slopes h v' taken as h times the driving rates
                e, w0, w1, s0, s1 = cubic_hold_weights_array(rates, h)
                weights = np.array((e, w0, w1, s0 * h, s1 * h))
            else:
                weights = np.array(hold_weights_array(rates, h))
            # the lags kept as y = v - z (the module's constants): E y0 + (1 - W1)
            # (v1 - v0) - S0 s0 - S1 s1
            difference = weights[:, _AS_DIFFERENCE]
            gain = 1.0 - difference[2]
            difference[1], difference[2], difference[3:] = -gain, gain, -difference[3:]
            weights[:, _AS_DIFFERENCE] = difference
            order = 'cubic_order' if cubic else 'linear_order'
            weights = tuple(weights[list(getattr(turn, order))] for turn in _TURNS)
            if len(self._weights_cache) >= _WEIGHTS_CACHE_SIZE:
                self._weights_cache.clear()
            self._weights_cache[key] = weights
        self._weights, self._weights_mach, self._weights_kind = weights, mach, (cubic, h)
        return weights

    def _output_gains(self, mach):
        """Return (G, shared): the gains of the outputs' rows on y, cached while Mach holds.

        The output equations (``attached.lag_loads``) are linear in the working
        lags y (the module's constants): ``(C_N, C_N_alpha alpha_E, C_M, alpha_E) =
        sum_i G[:, i] y_i``. When every section has the same gains (one Mach and
        one airfoil but the chord: the decay rates depend on the chord, the gains
        do not), G is (4, 8) and the outputs are one matrix product; otherwise
        G is (4, 8, N), one ``einsum``.
        """
        key = mach.tobytes()
        self._output_mach = mach
        if key != self._output_key:
            p = self._arrays
            cna = np.array([s.lift_slope(float(m)) for s, m in zip(self.sections, mach)])
            x_ac = np.array([s.aerodynamic_centre(float(m))
                             for s, m in zip(self.sections, mach)])
            inv_m = 1.0 / mach
            zero = np.zeros_like(mach)
            cn_c_row = (cna * p.a1, cna * p.a2, zero, zero, zero, zero, zero, zero)
            cn_row = cn_c_row[:2] + (4.0 * inv_m, inv_m, zero, zero, zero, zero)
            cm_row = ((0.25 - x_ac) * cna * p.a1, (0.25 - x_ac) * cna * p.a2, zero, zero,
                      -p.a3 * inv_m, -p.a4 * inv_m, -cna / 16.0, -7.0 / 12.0 * inv_m)
            alpha_e_row = (p.a1, p.a2, zero, zero, zero, zero, zero, zero)
            gains = np.array([cn_row, cn_c_row, cm_row, alpha_e_row])
            shared = bool((gains == gains[:, :, :1]).all())
            self._outputs = (np.ascontiguousarray(gains[:, :, 0]) if shared else gains, shared)
            self._output_key = key
        return self._outputs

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
        Airloads of (N,) arrays (new arrays at every step). The first call only
        sets the state.

        Raises
        ------
        ModelInputError
            A non-finite input or a Mach out of a section's range (named by
            index); the state is unchanged.
        """
        cubic = start_rates is not None
        turn = self._turn
        plan = self._plans[turn][cubic]
        self._drive(plan, alpha, q, start_rates, end_rates)
        mach = self._mach_of(mach)
        lags = self._lags
        if self._mach is None:                  # the first step: z = v or z = 0
            np.multiply(plan.new, _ENTERS_ITSELF[:, None] == (self.initial == 'steady'),
                        out=lags)
        else:
            h = self.dt if periods == 1 else self.dt * check_periods(periods)
            if mach is self._mach and mach is self._weights_mach and (
                    cubic, h) == self._weights_kind:
                weights = self._weights              # the usual step: nothing changed
            else:
                weights = self._step_weights(cubic, mach, h)
            np.multiply(weights[turn], plan.window, out=plan.terms)
            np.dot(plan.ones, plan.terms_rows, out=self._lags_flat)     # the sum over slots
        self._turn = 1 - turn
        self._mach = mach
        gains, shared = self._outputs if mach is self._output_mach else (
            self._output_gains(mach))
        outputs = np.dot(gains, lags) if shared else np.einsum('kin,in->kn', gains, lags)
        cn, cc, cm, alpha_e = outputs
        # C_C = (C_N_alpha alpha_E) alpha_E; C_D = C_N sin(alpha) - C_C cos(alpha) is
        # one product of the rows C_N, C_C with (sin, cos)(alpha) = sin(alpha + (0,
        # pi/2)): one sine of 2 N values (cos within an ulp of pi/2 in its argument)
        np.multiply(cc, alpha_e, out=cc)
        trig = np.add(plan.new[_ALPHA_ROW], _QUARTER_TURN)
        lift, chord = np.multiply(outputs[:2], np.sin(trig, out=trig), out=trig)
        return _new_loads((cn, cm, cc, lift - chord))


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
