# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""A wing of N sections in one node (strip theory): geometry, inputs, outputs, wrench.

No ROS import. The airloads node with ``sections`` steps every section together
(``model.batch.BatchModel``); this module holds what is not the model:

- ``WingConfig``: the validated section arrays (an error names the entry);
- ``SectionInputs``: per-section input samples from one ``joint_states`` or
  ``inputs`` message, interpolated at the tick's instant (all sections share one
  sample stamp and one instant), turned into each section's (alpha, q) by
  ``model.kinematics`` with its chord, pitch axis and twist, and clipped;
- ``field_names`` / ``section_fields``: the ``<section>/<field>`` layout of the
  ``airloads`` message (section-major: every field of the first section, then
  of the next...);
- ``wing_wrench``: the integrated wrench about the frame origin.

==================  ======  ==================================================
array (one a        unit    meaning
section)
==================  ======  ==================================================
names               -       section names, unique, no ``/`` nor whitespace
chords              m       chord c_i
spans               m       span width b_i the section stands for (its strip)
pitch_axes          -       pitch axis, fraction of the chord from the LE
twists              rad     incidence added to the pitch of the section
positions           m       spanwise station y_i of its quarter chord
pitch_joints        -       ``joint_states``: the section's pitch joint
plunge_joints       -       ``joint_states``: its plunge joint ('' = none)
==================  ======  ==================================================

Wing frame (``airfoil``, REP 103): the y axis is the line of the sections'
quarter chords, x along the chord of a section of zero twist toward the leading
edge, z up. Section i sits at (0, y_i, 0) with its chord turned nose up by its
twist tau_i (a rotation about -y); its loads (``model.loads``, in its own chord
frame) are turned into the wing frame and summed with their lever arms:

    F_x = sum (X_i cos tau_i - Z_i sin tau_i)       X_i = q_i c_i b_i C_C,i
    F_z = sum (X_i sin tau_i + Z_i cos tau_i)       Z_i = q_i c_i b_i C_N,i
    T_x = sum y_i F_z,i,   T_y = sum -q_i c_i^2 b_i C_M,i,   T_z = -sum y_i F_x,i

(r x F with r = (0, y, 0); q_i = 1/2 rho (M_i a)^2). The elastic pitch of a
section (its own joint) is not turned: small angles, as the model's own
linearisation.
"""

from dataclasses import asdict, dataclass
from functools import cached_property
import json
import math
from types import SimpleNamespace
from typing import Tuple

from airfoil_ros.inputs import hermite, InputError, joint_motion, linear, logged_dataclass
from airfoil_ros.model import ParameterError
from airfoil_ros.model.loads import dynamic_pressure
import numpy as np

__all__ = ['WingConfig', 'WingError', 'SectionInputs', 'field_names', 'section_fields',
           'check_layout', 'flat_values', 'logged_wing', 'wing_summary', 'METADATA_KEY',
           'wing_wrench', 'coefficient_wrench', 'SECTION_LIMITS', 'MAX_SECTIONS', 'WRENCH_FIELDS']

# The most sections a node steps (the message is 7 values a section; see doc/wing.md).
MAX_SECTIONS = 10_000
# (parameter, WingConfig field, low, high, unit, the shared single-section parameter)
SECTION_LIMITS = (
    ('section_chords', 'chords', 1e-3, 100.0, 'm', 'chord'),
    ('section_spans', 'spans', 0.0, 1000.0, 'm', 'span'),
    ('section_pitch_axes', 'pitch_axes', -10.0, 10.0, 'fraction of the chord', 'pitch_axis'),
    ('section_twists', 'twists', -math.pi, math.pi, 'rad', None),
    ('section_positions', 'positions', -1e4, 1e4, 'm', None),
)
SECTION_JOINTS = (('section_pitch_joints', 'pitch_joints', 'pitch_joint'),
                  ('section_plunge_joints', 'plunge_joints', 'plunge_joint'))
# The six values of a section's wrench (section_wrenches) and of the integrated one.
WRENCH_FIELDS = ('force_x', 'force_y', 'force_z', 'torque_x', 'torque_y', 'torque_z')


# Appended to a message's values: what a sample takes where the message has nothing.
_ZERO_NAN = np.array((0.0, math.nan))
# A rigid wing's |alpha| bound (``SectionInputs._rigid_within``) is compared with the
# limit enlarged by this relative margin's complement: above the few roundings of the
# sections' own alpha, so that a bound within the limit is a check passed.
_BOUND_MARGIN = 1e-12
# The rows of a sample (in errors).
_STAMPED_ROWS = ('alpha', 'mach', 'q')
_JOINT_ROWS = ('pitch position', 'pitch velocity', 'plunge position', 'plunge velocity')


class WingError(ParameterError):
    """A section array entry that cannot be used (the message names the entry and limit)."""


@dataclass(frozen=True)
class WingConfig:
    """The validated sections of a wing (see the module table; tuples, one entry a section).

    Raises
    ------
    WingError
        A length that is not the number of sections, a name repeated, empty or
        holding ``/`` or whitespace, a value outside its range (NaN included), a
        pitch joint name empty; the message names the entry, e.g.
        ``section_chords[2] = -0.1 (section 'mid')``.
    """

    names: Tuple[str, ...]
    chords: Tuple[float, ...]
    spans: Tuple[float, ...]
    pitch_axes: Tuple[float, ...]
    twists: Tuple[float, ...]
    positions: Tuple[float, ...]
    pitch_joints: Tuple[str, ...]
    plunge_joints: Tuple[str, ...]

    def __post_init__(self):
        names = tuple(self.names)
        if not 1 <= len(names) <= MAX_SECTIONS:
            raise WingError(f'sections has {len(names)} names: expected 1 to {MAX_SECTIONS}')
        first = {}
        for index, name in enumerate(names):
            if not isinstance(name, str) or not name or '/' in name or any(
                    c.isspace() for c in name):
                raise WingError(f'sections[{index}] = {name!r}: a section name is a '
                                'non-empty string without / or whitespace')
            if name in first:
                raise WingError(f'sections[{index}] = {name!r} repeats sections'
                                f'[{first[name]}]: section names must be unique')
            first[name] = index
        object.__setattr__(self, 'names', names)
        for parameter, attribute, low, high, unit, _ in SECTION_LIMITS:
            values = self._checked_length(parameter, getattr(self, attribute))
            for index, value in enumerate(values):
                if isinstance(value, bool) or not isinstance(value, (int, float)) or not (
                        low <= value <= high):
                    raise WingError(f'{parameter}[{index}] = {value!r} (section '
                                    f'{names[index]!r}): expected a number in '
                                    f'[{low:g}, {high:g}] [{unit}]')
            object.__setattr__(self, attribute, tuple(float(v) for v in values))
        for parameter, attribute, _ in SECTION_JOINTS:
            values = self._checked_length(parameter, getattr(self, attribute))
            for index, value in enumerate(values):
                if not isinstance(value, str) or (attribute == 'pitch_joints' and not value):
                    raise WingError(f'{parameter}[{index}] = {value!r} (section '
                                    f'{names[index]!r}): expected a joint name')
            object.__setattr__(self, attribute, tuple(values))

    def _checked_length(self, parameter, values):
        values = tuple(values)
        if len(values) != len(self.names):
            raise WingError(f'{parameter} has {len(values)} entries for {len(self.names)} '
                            'sections: give one a section (or none for the shared value)')
        return values

    @property
    def count(self):
        """Return the number of sections N."""
        return len(self.names)

    @property
    def layout(self):
        """Return what is fixed at start-up: the section names and their joints."""
        return self.names, self.pitch_joints, self.plunge_joints

    @cached_property
    def arrays(self):
        """Return the numeric arrays as float (N,) numpy arrays by field name (read-only)."""
        built = {}
        for _, attribute, *_ in SECTION_LIMITS:
            built[attribute] = np.array(getattr(self, attribute), dtype=float)
            built[attribute].setflags(write=False)
        return built

    @cached_property
    def wrench_weights(self):
        """Return what ``coefficient_wrench`` multiplies: the weights of the coefficients.

        ``of_coefficients`` (6, 3, N): the weight of each section's C_N, C_M and
        C_C times M_i^2 (the order of the ``airloads`` fields) in each wrench
        component (``WRENCH_FIELDS``) over 1/2 rho a^2: c_i b_i times the twist's
        turn, then r x F, and T_y = -c_i^2 b_i C_M,i (the module docstring);
        ``of_coefficients_flat`` (6, 3 N) the same.
        """
        arrays = self.arrays
        chord, twist, y = arrays['chords'], arrays['twists'], arrays['positions']
        cos, sin = np.cos(twist), np.sin(twist)
        zero = np.zeros_like(chord)
        of_loads = np.array((
            (cos, -sin, zero),                  # F_x
            (zero, zero, zero),                 # F_y
            (sin, cos, zero),                   # F_z
            (y * sin, y * cos, zero),           # T_x = y F_z
            (zero, zero, -chord),               # T_y
            (-y * cos, y * sin, zero)))         # T_z = -y F_x
        of_coefficients = of_loads[:, (1, 2, 0)] * (chord * arrays['spans'])
        of_coefficients.setflags(write=False)
        return SimpleNamespace(of_coefficients=of_coefficients,
                               of_coefficients_flat=of_coefficients.reshape(6, -1))

    def to_dict(self):
        """Plain lists for the log (``from_dict`` reads them back, re-validated)."""
        return {key: list(value) for key, value in asdict(self).items()}

    @classmethod
    def from_dict(cls, values):
        """Rebuild (and re-validate) a logged WingConfig."""
        return logged_dataclass(cls, values, 'wing config', WingError)

    @classmethod
    def from_parameters(cls, values):
        """Build the wing of the node parameter values; None when ``sections`` is empty.

        Each ``section_*`` array is empty (every section takes the shared
        single-section parameter: ``chord``, ``span``, ``pitch_axis``,
        ``pitch_joint``, ``plunge_joint``; twist and position 0) or has one entry
        a section.
        """
        names = list(values['sections'])
        if not names:
            for parameter, *_ in SECTION_LIMITS + SECTION_JOINTS:
                if len(values[parameter]):
                    raise WingError(f'{parameter} has {len(values[parameter])} entries but '
                                    'sections is empty (a single section): set sections, '
                                    f'or leave {parameter} empty')
            return None
        arrays = {}
        for parameter, attribute, *_, shared in SECTION_LIMITS:
            given = list(values[parameter])
            arrays[attribute] = given if given else [
                values[shared] if shared else 0.0] * len(names)
        for parameter, attribute, shared in SECTION_JOINTS:
            given = list(values[parameter])
            arrays[attribute] = given if given else [values[shared]] * len(names)
        return cls(names=tuple(names), **arrays)


def check_layout(started, wing):
    """Refuse a change of the sections or their joints after start-up (WingError).

    ``started`` and ``wing``: the WingConfig at start-up and the new one (or None).
    """
    before = None if started is None else started.layout
    if before != (None if wing is None else wing.layout):
        raise WingError('sections, section_pitch_joints and section_plunge_joints are fixed '
                        'at start-up (they shape the messages and the inputs): restart the '
                        'node to change them')


def field_names(wing, fields_):
    """Return the ``airloads`` names ``<section>/<field>``, section-major."""
    return tuple(f'{section}/{name}' for section in wing.names for name in fields_)


def section_fields(flat, count, field_count):
    """Return the (field_count, N) values of one ``airloads`` position array (or (T, ...))."""
    array = np.asarray(flat, dtype=float)
    shape = array.shape[:-1]
    return np.moveaxis(array.reshape(shape + (count, field_count)), -1, -2)


def flat_values(values):
    """Return the message layout (section-major, (F * N,)) of (F, N) section values."""
    return np.ascontiguousarray(np.asarray(values, dtype=float).T).ravel()


def wing_wrench(wing, cn, cc, cm, mach, speed_of_sound, density, per_section=False):
    """Return the integrated wrench about the frame origin and, if asked, each section's.

    Parameters
    ----------
    wing : WingConfig
        The sections (chords, spans, twists, positions).
    cn, cc, cm : (N,) or (T, N) array_like
        Each section's normal-force, chord-force and quarter-chord moment
        coefficients [-] (at one step, or at T steps).
    mach : (N,) or (T, N) array_like or float
        Mach number of each section [-].
    speed_of_sound, density : float
        a [m/s] and rho [kg/m^3].
    per_section : bool
        Also return each section's share.

    Returns
    -------
    total : (6,) or (6, T) ndarray
        force x, y, z [N], torque x, y, z [N m] (``WRENCH_FIELDS``), about the origin.
    sections : (6, N) or (6, T, N) ndarray or None
        Each section's force and torque about the origin (lever arm included).
    """
    try:                                # the usual call: three arrays of one shape
        coefficients = np.array((cn, cm, cc), dtype=float)
    except ValueError:                  # shapes that only broadcast together
        coefficients = np.array(np.broadcast_arrays(cn, cm, cc), dtype=float)
    return coefficient_wrench(wing, coefficients, mach, speed_of_sound, density, per_section)


def coefficient_wrench(wing, coefficients, mach, speed_of_sound, density, per_section=False):
    """``wing_wrench`` of the coefficients' rows (C_N, C_M, C_C), as a step's ``airloads``.

    ``coefficients``: (3, N) or (3, T, N); the rest as ``wing_wrench``'s. One step
    costs four numpy calls: M^2, its product with the rows, one matrix-vector
    product for the six components and their factor 1/2 rho a^2
    (``q_i c_i b_i C = 1/2 rho a^2 c_i b_i M_i^2 C``); with one Mach for all (a
    float) three, the same floats.
    """
    weights = wing.wrench_weights
    if not isinstance(mach, float):
        mach = np.asarray(mach, dtype=float)
    scaled = coefficients * (mach * mach)             # (3, [T,] N)
    if scaled.ndim == 2:                # one step: one product-sum for all six
        total = weights.of_coefficients_flat @ scaled.reshape(-1)
    else:
        total = weights.of_coefficients_flat @ scaled.transpose(1, 0, 2).reshape(
            scaled.shape[1], -1).T
    pressure = dynamic_pressure(density, 1.0, speed_of_sound)     # 1/2 rho a^2
    total *= pressure
    if not per_section:
        return total, None
    of = weights.of_coefficients if scaled.ndim == 2 else weights.of_coefficients[:, :, None]
    sections = of[:, 0] * scaled[0] + of[:, 1] * scaled[1] + of[:, 2] * scaled[2]
    sections *= pressure
    return total, sections


class SectionInputs:
    """Each section's inputs from one stamped message a sample (``AlignedInputs``' wing part).

    Parameters
    ----------
    wing : WingConfig
    speed_of_sound : float
        a [m/s] (shared by the sections).
    config : InputConfig
        A stamped mode: ``stamped`` reads ``<section>/alpha``, ``<section>/mach``
        and ``<section>/q`` (not with ``derivative_q``) from ``inputs``;
        ``joint_states`` each section's pitch and plunge joint, with the node's
        ``alpha_offset`` added to every section's twist.
    mach_range : (float, float)
        The Mach numbers a stamped sample may carry.

    A sample is an ndarray: (3, N) alpha, mach, q (``stamped``; q NaN with
    ``derivative_q``) or (4, N) theta, theta_dot, h, h_dot (``joint_states``;
    velocities NaN where the message has none). A rigid wing (one pitch and one
    plunge joint for every section, ``rigid``) keeps its sample as those four
    floats, interpolated as the single section's, the sections differing only in
    the kinematics (a few array operations a step whatever N).
    """

    def __init__(self, wing, speed_of_sound, config, mach_range=(0.0, 1.0)):
        self.wing = wing
        self.chords = wing.arrays['chords']
        self.pitch_axes = wing.arrays['pitch_axes']
        # (pitch_axis - 1/4) c: the lever of the pitch rate in alpha (model.kinematics)
        self._lever = (self.pitch_axes - 0.25) * self.chords
        self.speed_of_sound = float(speed_of_sound)
        self.mach_range = mach_range
        self._names = None              # the last message's names and their picks
        self._velocity = self._picks = self._rigid_picks = None
        self._within = None             # (alpha, q) of the last rigid inputs within the limits
        self.configure(config)

    def configure(self, config):
        """Take a new input configuration (limits, alpha_offset; same mode)."""
        self.config = config
        self.rigid = config.mode == 'joint_states' and len(set(self.wing.pitch_joints)) == 1 \
            and len(set(self.wing.plunge_joints)) == 1
        self.offsets = self.wing.arrays['twists'] + config.alpha_offset
        # A rigid wing's inputs are affine in the joints' four terms (``_rigid_terms``):
        # alpha = offset + c1 - lever c2, q = c c2, alpha_dot = d1 - lever d2,
        # q_dot = c d2: rows (alpha, q, alpha_dot, q_dot) x (1, c1, c2, d1, d2), one
        # matrix-vector product an instant (the first two rows and three terms without
        # the rates).
        n, zero, one = self.wing.count, np.zeros(self.wing.count), np.ones(self.wing.count)
        self._rigid_rows = np.concatenate((
            np.column_stack((self.offsets, one, -self._lever, zero, zero)),
            np.column_stack((zero, zero, self.chords, zero, zero)),
            np.column_stack((zero, zero, zero, one, -self._lever)),
            np.column_stack((zero, zero, zero, zero, self.chords))))
        self._rigid_rows_held = np.ascontiguousarray(self._rigid_rows[:2 * n, :3])
        self._reach = (float(np.abs(self.offsets).max()), float(np.abs(self._lever).max()),
                       float(self.chords.max()))

    # --- one message to one sample ------------------------------------------------------

    def sample(self, names, positions, velocities, mach=None):
        """Parse one message into the sample array; raise InputError naming the entry.

        ``mach``: ``joint_states``, the Mach number the sample's own alpha and q
        are checked at (None: not checked).
        """
        picks, velocity = self._picks_of(names, len(positions), len(velocities))
        if self.rigid:
            sample = self._rigid_sample(positions, velocities, velocity)
            if sample is not None:
                if mach:
                    rates = (sample[1], sample[3]) if velocity else (0.0, 0.0)
                    c1, c2 = self._rigid_terms(sample[0], rates[0], rates[1], mach)
                    if not self._rigid_within(c1, c2):
                        self._check_limits(*self.kinematics(sample[0], rates[0], rates[1],
                                                            mach))
                return sample
        # one gather from the message's values followed by the constants 0 and NaN
        values = np.concatenate((positions, velocities, _ZERO_NAN))
        sample = values[picks]
        if self.config.mode == 'stamped':
            checked = sample[:2] if self.config.derivative_q else sample
            if not np.isfinite(checked).all():
                self._report_nonfinite(checked, _STAMPED_ROWS)
            low, high = self.mach_range
            self._check_range('mach', sample[1], low, high)
            self._check_limits(sample[0], None if self.config.derivative_q else sample[2])
            return sample
        checked = sample if velocity else sample[::2]
        if not np.isfinite(checked).all():
            self._report_nonfinite(checked, _JOINT_ROWS if velocity else _JOINT_ROWS[::2])
        if self.rigid:
            sample = tuple(sample[:, 0].tolist())
        if mach:
            rates = (sample[1], sample[3]) if velocity else (0.0, 0.0)
            self._check_limits(*self.kinematics(sample[0], rates[0], rates[1], mach))
        return sample

    def _rigid_sample(self, positions, velocities, velocity):
        """Return a rigid wing's sample (theta, theta_dot, h, h_dot) as floats, or None.

        (None: a value is not finite; the array path then names it.)
        """
        merged = (*positions, *velocities, 0.0, math.nan)
        sample = tuple(float(merged[index]) for index in self._rigid_picks)
        checked = sample if velocity else sample[::2]
        return sample if all(map(math.isfinite, checked)) else None

    def _rigid_terms(self, theta, theta_dot, h_dot, mach):
        """Return (c1, c2) = (theta - h_dot / V, theta_dot / V) of a rigid wing (floats)."""
        speed = mach * self.speed_of_sound
        return theta - h_dot / speed, theta_dot / speed

    def _rigid_within(self, c1, c2):
        """Whether every section's alpha and q of the terms (c1, c2) are within the limits.

        A bound, no array: |alpha_i| <= max|offset| + |c1| + max|lever| |c2|, and
        max |c_i c2| is (max c) |c2| exactly (rounding is monotonic). False: some
        section may be beyond (``_check_limits`` or ``clip`` then tell).
        """
        offset, lever, chord = self._reach
        config = self.config
        return ((offset + abs(c1) + lever * abs(c2)) <= config.alpha_limit * (
            1.0 - _BOUND_MARGIN) and chord * abs(c2) <= config.q_limit)

    def _picks_of(self, names, position_count, velocity_count):
        """Index arrays of the message's names, cached while the names repeat."""
        if position_count != len(names) or velocity_count not in (0, len(names)):
            raise InputError(f'{len(names)} names but {position_count} positions and '
                             f'{velocity_count} velocities')
        velocity = velocity_count > 0
        # (the names of a decoded message are a tuple, of an rclpy message a list)
        names = names if type(names) is tuple else tuple(names)
        if names != self._names or velocity != self._velocity:
            index = {}
            for position, name in enumerate(names):
                if index.setdefault(name, position) != position:
                    raise InputError(f'names repeat {name!r}')
            self._picks = self._build_picks(index, len(names), velocity)
            self._rigid_picks = tuple(int(i) for i in self._picks[:, 0])
            self._names, self._velocity = names, velocity
        return self._picks, velocity

    def _build_picks(self, index, count, velocity):
        """Return the (rows, N) indices of a sample into (positions, velocities, 0, NaN).

        Without velocities every rate is NaN (taken from the slopes).
        """
        wing = self.wing
        zero = 2 * count if velocity else count
        nan = zero + 1
        if self.config.mode == 'stamped':
            needed = ('alpha', 'mach') if self.config.derivative_q else ('alpha', 'mach', 'q')
            rows = []
            for name in _STAMPED_ROWS:
                wanted = [f'{section}/{name}' for section in wing.names]
                missing = [w for w in wanted if w not in index]
                if missing and name in needed:
                    raise InputError(f'inputs lack {len(missing)} names: '
                                     + ', '.join(repr(m) for m in missing[:3])
                                     + (' ...' if len(missing) > 3 else ''))
                rows.append([nan] * wing.count if missing else [index[w] for w in wanted])
            return np.array(rows)
        missing = []
        for kind, joints in (('pitch', wing.pitch_joints), ('plunge', wing.plunge_joints)):
            for section, joint in zip(wing.names, joints):
                if joint and joint not in index:
                    missing.append(f'{joint!r} (the {kind} joint of section {section!r})')
        if missing:
            raise InputError('joint_states lack ' + ', '.join(missing[:3])
                             + (f' and {len(missing) - 3} more' if len(missing) > 3 else ''))

        def rates(joints):
            if not velocity:
                return [nan] * len(joints)
            return [count + index[joint] if joint else zero for joint in joints]
        return np.array([[index[joint] for joint in wing.pitch_joints],
                         rates(wing.pitch_joints),
                         [index[joint] if joint else zero for joint in wing.plunge_joints],
                         rates(wing.plunge_joints)])

    def _report_nonfinite(self, rows, row_names):
        row, column = np.argwhere(~np.isfinite(rows))[0]
        raise InputError(f'{row_names[row]} of section '
                         f'{self.wing.names[column]!r} = {rows[row, column]}: not finite')

    def _check_range(self, name, values, low, high):
        bad = ~((values >= low) & (values <= high) & (values < 1.0))
        if bad.any():
            column = int(np.argmax(bad))
            raise InputError(f'{name} of section {self.wing.names[column]!r} = '
                             f'{values[column]}: outside [{low}, {high}]')

    def _check_limits(self, alpha, q):
        config = self.config
        for name, values, limit in (('alpha', alpha, config.alpha_limit),
                                    ('q', q, config.q_limit)):
            if values is None or np.abs(values).max() <= limit:    # (NaN: not <=)
                continue
            bad = ~(np.abs(values) <= limit)
            if bad.any():
                column = int(np.argmax(bad))
                raise InputError(f'{name} of section {self.wing.names[column]!r} = '
                                 f'{values[column]:g}: |{name}| > {name}_limit = {limit:g}')

    # --- samples to the inputs at an instant ------------------------------------------

    def kinematics(self, theta, theta_dot, h_dot, mach):
        """Each section's (alpha, q) from its joints (``model.kinematics.joint_inputs``).

        The joints are (N,) arrays or, for a rigid wing, floats.
        """
        if self.rigid:
            c1, c2 = self._rigid_terms(theta, theta_dot, h_dot, mach)
            alpha, q = np.dot(self._rigid_rows_held, (1.0, c1, c2)).reshape(2, -1)
            if self._rigid_within(c1, c2):
                self._within = alpha, q
            return alpha, q
        speed = mach * self.speed_of_sound
        alpha = self.offsets + (theta - h_dot / speed) - self._lever * (theta_dot / speed)
        return alpha, self.chords * (theta_dot / speed)

    def held(self, sample, mach):
        """(alpha, q, mach, rates=None) of one sample held (no slopes: rates 0 where unknown)."""
        if self.config.mode == 'stamped':
            q = np.zeros(self.wing.count) if self.config.derivative_q else sample[2]
            return sample[0], q, sample[1], None
        theta, theta_dot, _, h_dot = sample
        if math.isnan(theta_dot if self.rigid else theta_dot[0]):   # no velocities
            theta_dot = h_dot = 0.0
        alpha, q = self.kinematics(theta, theta_dot, h_dot, mach)
        return alpha, q, float(mach), None

    def between(self, before, after, s, h, mach):
        """(alpha, q, mach, rates) at fraction ``s`` of an interval of ``h`` seconds.

        As ``AlignedInputs``' single section, on (N,) arrays: ``mach`` is the
        ``joint_states`` Mach number (unused by ``stamped``), returned as that
        float (``stamped``: each section's); ``rates`` are the (alpha_dot [rad/s],
        q_dot [1/s]) arrays of the model's cubic hold, or None.
        """
        cubic = self.config.interpolation == 'hermite'
        if self.config.mode == 'stamped':
            mach_ = linear(s, h, before[1], after[1])[0]
            rate_scale = self.speed_of_sound / self.chords          # alpha_dot = q M a / c
            if self.config.derivative_q:
                alpha, alpha_dot = linear(s, h, before[0], after[0])
                return alpha, alpha_dot / (mach_ * rate_scale), mach_, None
            if not cubic:
                return (linear(s, h, before[0], after[0])[0],
                        linear(s, h, before[2], after[2])[0], mach_, None)
            alpha, alpha_dot, alpha_ddot = hermite(
                s, h, before[0], before[2] * before[1] * rate_scale,
                after[0], after[2] * after[1] * rate_scale)
            scale = 1.0 / (mach_ * rate_scale)
            return alpha, alpha_dot * scale, mach_, (alpha_dot, alpha_ddot * scale)
        if self.rigid:                   # one joint of each kind: floats
            theta, theta_dot, theta_ddot = joint_motion(s, h, before[0], before[1],
                                                        after[0], after[1], cubic)
            _, h_dot, h_ddot = joint_motion(s, h, before[2], before[3], after[2], after[3],
                                            cubic)
            if theta_ddot is None or h_ddot is None:
                return (*self.kinematics(theta, theta_dot, h_dot, mach), float(mach), None)
            c1, c2 = self._rigid_terms(theta, theta_dot, h_dot, mach)
            speed = mach * self.speed_of_sound
            alpha, q, alpha_dot, q_dot = np.dot(self._rigid_rows, (
                1.0, c1, c2, theta_dot - h_ddot / speed, theta_ddot / speed)).reshape(4, -1)
            if self._rigid_within(c1, c2):
                self._within = alpha, q
            return alpha, q, float(mach), (alpha_dot, q_dot)
        else:                            # rows (theta, h) of position, rate, acceleration
            known = not (math.isnan(before[1, 0]) or math.isnan(after[1, 0]))
            position, rate, acceleration = joint_motion(
                s, h, before[0::2], before[1::2], after[0::2], after[1::2], cubic, known)
            theta, theta_dot, h_dot = position[0], rate[0], rate[1]
        alpha, q = self.kinematics(theta, theta_dot, h_dot, mach)
        mach_ = float(mach)         # one Mach for all: the model's cached path
        if acceleration is None:
            return alpha, q, mach_, None
        theta_ddot, h_ddot = acceleration
        # d/dt of the kinematics at constant V: the rates of the model's cubic hold
        speed = mach * self.speed_of_sound
        alpha_dot = (theta_dot - h_ddot / speed) - self._lever * (theta_ddot / speed)
        return alpha, q, mach_, (alpha_dot, self.chords * (theta_ddot / speed))

    def clip(self, alpha, q):
        """Clip every section's alpha and q to the limits; return (alpha, q, clipped)."""
        config = self.config
        within = self._within
        if within is not None and alpha is within[0] and q is within[1]:
            return alpha, q, False                   # a rigid wing's bound: no array
        if np.abs(alpha).max() <= config.alpha_limit and np.abs(q).max() <= config.q_limit:
            return alpha, q, False                   # the usual case: two checks
        return (np.clip(alpha, -config.alpha_limit, config.alpha_limit),
                np.clip(q, -config.q_limit, config.q_limit), True)


# The key of the ``airfoil_ros`` metadata record holding the logged WingConfig (JSON).
METADATA_KEY = 'wing_config'


def logged_wing(record):
    """Return the WingConfig of an ``airfoil_ros`` metadata record, or None (one section)."""
    logged = record.get(METADATA_KEY)
    return None if logged is None else WingConfig.from_dict(json.loads(logged))


def wing_summary(record):
    """One line on the sections of an ``airfoil_ros`` metadata record, or None (one section).

    For ``airfoil-ros info``: the count, the names (the first and last few of a
    long list), the span they cover and the chord range.
    """
    if METADATA_KEY not in record:
        return None
    try:
        wing = WingConfig.from_dict(json.loads(record[METADATA_KEY]))
    except (ValueError, TypeError) as error:
        return f'sections: unreadable ({type(error).__name__}: {error})'
    names = list(wing.names)
    shown = ', '.join(names if len(names) <= 8 else names[:4] + ['...'] + names[-3:])
    y, chord = np.array(wing.positions), np.array(wing.chords)
    return (f'sections: {wing.count} ({shown}); y {y.min():g} .. {y.max():g} m, '
            f'chord {chord.min():g} .. {chord.max():g} m, span {sum(wing.spans):g} m')
