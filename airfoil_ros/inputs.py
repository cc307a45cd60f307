# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Stamped input samples aligned in time: the sample ring and the inputs at t - delay.

No ROS import and no parameter names: the node builds an ``InputConfig`` from its
parameters, logs it, and ``replay`` rebuilds the same ``InputConfig`` from the
log, so a replay runs this code on the logged samples and reproduces what the
node computed (interpolation, extrapolation, underruns).

A tick at time ``t`` (the node's clock) evaluates its inputs at ``t - delay``
between the stamped samples around that instant (linear, or cubic Hermite with
the rates the samples carry). A sample takes part in a tick only if it was
*received before* ``t`` (on the ticks' clock): receive times are in the log, so
which samples a tick saw is a function of the log, not of thread scheduling.
When no received sample is as new as ``t - delay`` the tick counts an *input
underrun*, and the underrun policy decides:

- ``extrapolate`` (default): step on time with the inputs extrapolated past the
  newest sample by the same interpolant (Hermite: positions and rates of the last
  two samples), at most ``extrapolation_limit`` past it (beyond: held at the
  limit, counted). ``stepping.Stepper`` re-steps those instants with the true
  inputs once their samples arrive, so the state is exact again;
- ``hold``: step on time with the newest sample held;
- ``wait``: leave the instant pending and step it at the first tick that has
  received a sample as new as it (late loads, the loads of the motion). Pending
  instants are bounded by age (``wait_limit``) and by count (``WAIT_CAPACITY``).

Every input the model steps on, whatever its path, is clipped to ``alpha_limit``
and ``q_limit`` (counted): a cubic through valid samples can still overshoot.
"""

from bisect import bisect_left
from collections import deque
from dataclasses import asdict, dataclass, fields, MISSING
import math

from airfoil_ros.model.kinematics import joint_inputs
from airfoil_ros.prediction import Predictor

INPUT_MODES = ('topics', 'stamped', 'joint_states')
UNDERRUN_POLICIES = ('extrapolate', 'hold', 'wait')
INTERPOLATIONS = ('hermite', 'linear')
# Past the newest sample: the linear prediction of ``prediction.Predictor`` where it
# applies (else the cubic); the cubic Hermite of the last interval; or its Taylor
# polynomial of order 2 or 1 at the newest sample. The value: the Hermite's order.
EXTRAPOLATIONS = {'prediction': 3, 'hermite': 3, 'quadratic': 2, 'linear': 1}
STAMPED_NAMES = ('alpha', 'mach', 'q')
# The ring keeps the samples a tick can still need (delay, wait limit and
# extrapolation limit plus this margin) and refuses a sample past SAMPLE_CAPACITY
# of them: 100 000 samples span 1 s of input_delay at 100 kHz (~15 MB).
SAMPLE_MARGIN_NS = 1_000_000_000
SAMPLE_CAPACITY = 100_000
WAIT_CAPACITY = 10_000          # instants a wait queue holds (10 s at 1 kHz)
# Consecutive samples "not later than the previous" but within clock_tolerance of
# the node's clock, increasing among themselves: the sender's clock stepped back
# (or one sample was stamped in the future); the ring restarts.
CLOCK_STEP_SAMPLES = 10


class InputError(ValueError):
    """A message that cannot be used as an input sample (the reason names the value)."""


class ClockError(InputError):
    """A sample stamped further in the future than the clock tolerance."""


class InputConfigError(ValueError):
    """An InputConfig value outside its choices or range (the reason names it)."""


@dataclass(frozen=True)
class InputConfig:
    """The input path's validated settings (times in ns, angles in rad).

    Attributes
    ----------
    mode : {'topics', 'stamped', 'joint_states'}
    delay_ns : int
        A tick at t evaluates the inputs at t - delay.
    clock_tolerance_ns : int
        A sample stamped further than this after its receive time is refused.
    underrun_policy : {'extrapolate', 'hold', 'wait'}
    wait_limit_ns : int
        ``wait``: an instant pending this long after its tick is dropped.
    interpolation : {'hermite', 'linear'}
        Cubic Hermite in the positions with the samples' own rates (``stamped``:
        alpha with alpha_dot = q V / c; ``joint_states``: theta and h with their
        velocities) where the samples carry them, else linear.
    extrapolation_limit_ns : int
        ``extrapolate``: how far past the newest sample the inputs are extrapolated.
    derivative_q : bool
        ``stamped``: q from the slope of the stamped alpha samples.
    pitch_joint, plunge_joint : str
        ``joint_states`` joint names ('' plunge: none).
    pitch_axis, alpha_offset : float
        ``joint_states`` kinematics (see ``model.kinematics``).
    fixed_mach : float
        ``joint_states``: Mach number; 0 takes the newest ``mach`` topic value.
    alpha_limit, q_limit : float
        |alpha| [rad] and |q| [-] a sample may have; stepped inputs are clipped to them.
    extrapolation : {'prediction', 'hermite', 'quadratic', 'linear'}
        ``extrapolate`` with Hermite interpolation: past the newest sample the
        linear prediction fitted over the last samples (``prediction``; the cubic
        where it does not apply: a wing, samples without rates, stamps off a
        uniform grid, or a prediction that did worse than the cubic on the
        latest samples), the cubic of the last interval continued, or its Taylor
        polynomial of order 2 or 1 at the newest sample (``hermite_extrapolated``).
        Logs before it: 'hermite' (the node's parameter ``extrapolation``).
    """

    mode: str
    delay_ns: int
    clock_tolerance_ns: int
    underrun_policy: str
    wait_limit_ns: int
    interpolation: str
    extrapolation_limit_ns: int
    derivative_q: bool
    pitch_joint: str
    plunge_joint: str
    pitch_axis: float
    alpha_offset: float
    fixed_mach: float
    alpha_limit: float
    q_limit: float
    extrapolation: str = 'hermite'

    def __post_init__(self):
        for name, choices in (('mode', INPUT_MODES), ('underrun_policy', UNDERRUN_POLICIES),
                              ('interpolation', INTERPOLATIONS),
                              ('extrapolation', tuple(EXTRAPOLATIONS))):
            if getattr(self, name) not in choices:
                raise InputConfigError(f'{name} = {getattr(self, name)!r} is not one of '
                                       f'{choices}')
        for name in ('delay_ns', 'clock_tolerance_ns', 'wait_limit_ns',
                     'extrapolation_limit_ns'):
            value = getattr(self, name)
            if not (isinstance(value, int) and value >= 0):
                raise InputConfigError(f'{name} = {value!r}: expected an integer >= 0 [ns]')
        for name in ('alpha_limit', 'q_limit'):
            if not getattr(self, name) > 0.0:
                raise InputConfigError(f'{name} = {getattr(self, name)!r}: expected > 0')
        if self.mode == 'joint_states' and not self.pitch_joint:
            raise InputConfigError("pitch_joint = '': joint_states needs a pitch joint name")

    @property
    def stamped(self):
        """Whether the inputs are stamped samples (``stamped``, ``joint_states``)."""
        return self.mode != 'topics'

    @property
    def horizon_ns(self):
        """How far before the newest sample a tick may still look [ns]."""
        return (self.delay_ns + self.extrapolation_limit_ns + SAMPLE_MARGIN_NS
                + (self.wait_limit_ns if self.underrun_policy == 'wait' else 0))

    def to_dict(self):
        """Plain values for the log (``from_dict`` reads them back)."""
        return asdict(self)

    @classmethod
    def from_dict(cls, values):
        """Rebuild (and re-validate) a logged InputConfig."""
        return logged_dataclass(cls, values, 'input config', InputConfigError)


def logged_dataclass(cls, values, label, error):
    """Build the dataclass ``cls`` from a logged mapping of exactly its fields.

    Raises ``error`` naming the ``label`` and the unknown and missing keys (a log
    of another version, or a tampered one); the fields are validated by ``cls``.
    """
    names = {f.name for f in fields(cls)}
    needed = {f.name for f in fields(cls) if f.default is MISSING}     # others: older logs
    unknown, missing = set(values) - names, needed - set(values)
    if unknown or missing:
        raise error(f'{label}: unknown {sorted(unknown)}, missing {sorted(missing)}')
    return cls(**values)


class SampleBuffer:
    """Stamped samples with their receive times, oldest first, bounded by age and count.

    Parameters
    ----------
    horizon_ns : int
        Samples older than the newest by more than this (keeping two) are dropped.
    capacity : int
        Samples within the horizon a buffer may hold; one more is refused.
    """

    def __init__(self, horizon_ns, capacity=SAMPLE_CAPACITY):
        self.horizon_ns, self.capacity = horizon_ns, capacity
        self.stamps, self.receives, self.values = [], [], []   # from index ``start`` on
        self.start = 0
        self.dropped = 0                # samples deleted from the lists' front since clear
        self.generation = 0             # clears so far (indices restart at each)
        self.pruned = False             # older samples were dropped: hold the oldest
        self.clock_steps = 0            # restarts after a sender clock step
        self.restart_next = False       # after a reset: a backward stamp restarts at once
        self._backward = (0, None)      # refused run: (count, newest stamp of the run)

    def __len__(self):
        """Return the number of samples held."""
        return len(self.stamps) - self.start

    def clear(self):
        """Forget every sample."""
        self.stamps, self.receives, self.values = [], [], []
        self.start, self.pruned, self._backward = 0, False, (0, None)
        self.dropped = 0
        self.generation += 1

    def push(self, stamp_ns, receive_ns, values, clock_tolerance_ns):
        """Append a sample; raise InputError if it is out of order, from the future or too many.

        A run of ``CLOCK_STEP_SAMPLES`` refused samples that agree with the node's
        clock (and with each other) restarts the ring (counted in ``clock_steps``).
        """
        if stamp_ns - receive_ns > clock_tolerance_ns:
            raise ClockError(
                f'stamp {stamp_ns} ns is {(stamp_ns - receive_ns) * 1e-6:.3f} ms after its '
                f'receive time, beyond clock_tolerance = {clock_tolerance_ns * 1e-6:g} ms '
                '(clocks out of sync)')
        stamps = self.stamps
        if len(stamps) > self.start and stamp_ns <= stamps[-1]:
            if not (self.restart_next or self._clock_stepped(stamp_ns, receive_ns,
                                                             clock_tolerance_ns)):
                raise InputError(
                    f'stamp {stamp_ns} ns is not later than the previous sample '
                    f'{stamps[-1]} ns (duplicate or out of order)')
            self.clear()
            self.clock_steps += 1
            stamps = self.stamps
        self.restart_next, self._backward = False, (0, None)
        oldest_needed = stamp_ns - self.horizon_ns
        while len(stamps) - self.start > 2 and stamps[self.start + 1] < oldest_needed:
            self.start += 1
            self.pruned = True
        if len(stamps) - self.start >= self.capacity:
            raise InputError(
                f'{self.capacity} samples within {self.horizon_ns * 1e-6:g} ms of the newest '
                '(input_delay, extrapolation and wait limits plus 1 s): the sender rate '
                'times input_delay exceeds the ring; lower input_delay or the rate')
        if self.start > 4096 and self.start > len(stamps) // 2:
            del stamps[:self.start], self.receives[:self.start], self.values[:self.start]
            self.dropped += self.start
            self.start = 0
        stamps.append(stamp_ns)
        self.receives.append(receive_ns)
        self.values.append(values)

    def _clock_stepped(self, stamp_ns, receive_ns, tolerance_ns):
        count, newest = self._backward
        if abs(stamp_ns - receive_ns) > tolerance_ns:
            self._backward = (0, None)
            return False
        count = count + 1 if newest is None or stamp_ns > newest else 1
        self._backward = (count, stamp_ns)
        return count >= CLOCK_STEP_SAMPLES

    def newest_known(self, known_ns):
        """Index of the newest sample received before ``known_ns``, or -1."""
        index = len(self.stamps) - 1
        receives, start = self.receives, self.start
        while index >= start and receives[index] >= known_ns:
            index -= 1
        return index if index >= start else -1


def hermite(s, h, p0, d0, p1, d1):
    """Cubic Hermite interpolation: position, rate and acceleration at fraction ``s``.

    The cubic through positions ``p0``, ``p1`` with rates ``d0``, ``d1`` [1/s] at
    the ends of an interval of ``h`` seconds; its error for a smooth motion is
    O(h^4) in the position and O(h^3) in the rate (linear interpolation: O(h^2)
    and O(h)). ``s`` > 1 extrapolates the same cubic. The acceleration [1/s^2]
    (second derivative) gives the rates the model's cubic hold takes.
    """
    s2 = s * s
    s3 = s2 * s
    position = ((2.0 * s3 - 3.0 * s2 + 1.0) * p0 + (s3 - 2.0 * s2 + s) * h * d0
                + (3.0 * s2 - 2.0 * s3) * p1 + (s3 - s2) * h * d1)
    rate = (6.0 * (s2 - s) * (p0 - p1) / h + (3.0 * s2 - 4.0 * s + 1.0) * d0
            + (3.0 * s2 - 2.0 * s) * d1)
    acceleration = ((12.0 * s - 6.0) * (p0 - p1) / h + (6.0 * s - 4.0) * d0
                    + (6.0 * s - 2.0) * d1) / h
    return position, rate, acceleration


def linear(s, h, p0, p1):
    """Linear interpolation (``s`` > 1: extrapolation) at fraction ``s``: position and slope.

    Exact at the ends: ``p0`` at ``s`` = 0 and ``p1`` at ``s`` = 1.
    """
    slope = (p1 - p0) / h
    if s < 1.0:
        return p0 + (p1 - p0) * s, slope
    return p1 + (p1 - p0) * (s - 1.0), slope


def hermite_extrapolated(s, h, p0, d0, p1, d1, order=3):
    """``hermite``, continued past the end (``s`` > 1) to the given polynomial ``order``.

    ``order`` 3: the cubic itself; 2: its Taylor polynomial at the end,
    p1 + d1 tau + a1 tau^2 / 2 with the cubic's acceleration there,
    a1 = (6 (p0 - p1) / h + 2 d0 + 4 d1) / h; 1: p1 + d1 tau (the rate held);
    tau = (s - 1) h [s]. Equal to ``hermite`` for ``s`` <= 1.
    """
    if order == 3 or s <= 1.0:
        return hermite(s, h, p0, d0, p1, d1)
    tau = (s - 1.0) * h
    if order == 1:
        return p1 + d1 * tau, d1, 0.0
    a1 = (6.0 * (p0 - p1) / h + 2.0 * d0 + 4.0 * d1) / h
    return p1 + (d1 + 0.5 * a1 * tau) * tau, d1 + a1 * tau, a1


def joint_motion(s, h, p0, d0, p1, d1, cubic, rates_known=None, order=3):
    """Position, rate and acceleration (None: not known) of a joint at fraction ``s``.

    Between positions ``p0``, ``p1`` with velocities ``d0``, ``d1`` (floats, or
    arrays of joints) over ``h`` seconds: Hermite with the velocities (``cubic``);
    else linear (rates from the slope where the messages carry no velocity, NaN,
    or interpolated velocities). ``rates_known``: whether the velocities are given
    (default: neither is NaN, for floats). ``order``: the cubic's past the end
    (``hermite_extrapolated``).
    """
    if not (rates_known if rates_known is not None else d0 == d0 and d1 == d1):
        return (*linear(s, h, p0, p1), None)
    if cubic:
        return hermite_extrapolated(s, h, p0, d0, p1, d1, order)
    return linear(s, h, p0, p1)[0], linear(s, h, d0, d1)[0], None


class HeldValue:
    """The last values of an unstamped input (the ``mach`` topic) by receive time.

    ``capacity`` holds 2 s of a 1 kHz topic: a tick thread that takes its inputs
    after a stall gets them all at once, received after its tick, and must still
    find the value received before it (with 64, a 65 ms stall lost it and the
    tick's instants were skipped).
    """

    def __init__(self, capacity=2048):
        self.receives = deque(maxlen=capacity)
        self.values = deque(maxlen=capacity)

    def push(self, receive_ns, value):
        """Record ``value`` received at ``receive_ns``."""
        self.receives.append(receive_ns)
        self.values.append(value)

    def value_at(self, known_ns):
        """Return the newest value received before ``known_ns``, or None."""
        index = len(self.receives) - 1
        while index >= 0 and self.receives[index] >= known_ns:
            index -= 1
        return self.values[index] if index >= 0 else None


def _check_names(names, arrays):
    """Refuse duplicate names and arrays whose length is neither 0 nor that of the names."""
    if len(set(names)) != len(names):
        duplicates = sorted({name for name in names if list(names).count(name) > 1})
        raise InputError(f'names {list(names)} repeat {duplicates}')
    for kind, array in arrays:
        if len(array) not in (0, len(names)) or (kind == 'positions'
                                                 and len(array) != len(names)):
            raise InputError(f'{len(names)} names but {len(array)} {kind}')


def stamped_sample(names, positions, velocities, derivative_q):
    """Parse a ``stamped`` input message into (alpha, mach[, q]).

    Raises
    ------
    InputError
        A needed name is missing or repeated, an array's length is neither that
        of the names (velocities: or 0), or a value is not finite.
    """
    _check_names(names, (('positions', positions), ('velocities', velocities)))
    needed = STAMPED_NAMES[:2] if derivative_q else STAMPED_NAMES
    try:
        values = tuple(float(positions[names.index(name)]) for name in needed)
    except ValueError:
        missing = [name for name in needed if name not in names]
        raise InputError(f'names {list(names)} lack {missing}') from None
    _check_finite(needed, values)
    return values


def joint_sample(names, positions, velocities, pitch_joint, plunge_joint):
    """Parse a ``joint_states`` message into (theta, theta_dot, h, h_dot).

    A velocity is NaN where the message's ``velocity`` is empty: the tick then
    takes it from the slope of the stamped positions.

    Raises
    ------
    InputError
        A joint is missing or repeated, lengths differ, or a value is not finite.
    """
    _check_names(names, (('positions', positions), ('velocities', velocities)))
    joints = (pitch_joint, plunge_joint) if plunge_joint else (pitch_joint,)
    missing = [joint for joint in joints if joint not in names]
    if missing:
        raise InputError(f'joint names {list(names)} lack {missing}')
    sample = []
    for joint in joints:
        index = names.index(joint)
        sample += [float(positions[index]),
                   float(velocities[index]) if len(velocities) else None]
    if not plunge_joint:
        sample += [0.0, 0.0]
    _check_finite(('position', 'velocity') * 2, sample)
    return tuple(math.nan if value is None else value for value in sample)


def _check_finite(names, values):
    for name, value in zip(names, values):
        if value is not None and not math.isfinite(value):
            raise InputError(f'{name} = {value}: not finite')


def input_limit_error(config, alpha, q):
    """Why (alpha [rad], q [-]) is implausible under ``config``'s limits, or None."""
    for name, value, limit in (('alpha', alpha, config.alpha_limit),
                               ('q', q, config.q_limit)):
        if not abs(value) <= limit:
            return f'{name} = {value:g}: |{name}| > {name}_limit = {limit:g}'
    return None


class AlignedInputs:
    """The model's inputs at ``t - delay`` from stamped samples, as the node's tick takes them.

    Parameters
    ----------
    config : InputConfig
        A stamped mode.
    airfoil : AirfoilParams
        Chord and speed of sound for the kinematics and q = alpha_dot c / V.
    sections : wing.SectionInputs, optional
        A wing: the samples are its (rows, N) arrays, and the inputs at an
        instant each section's, as (N,) arrays (one stamp and instant for all).
    """

    def __init__(self, config, airfoil, sections=None):
        if not config.stamped:
            raise InputConfigError(f'mode = {config.mode!r}: AlignedInputs takes the '
                                   f'stamped modes {INPUT_MODES[1:]}')
        self.config, self.airfoil = config, airfoil
        self.sections = sections
        self.predictor = self._predictor()
        self.samples = SampleBuffer(config.horizon_ns)
        self.mach = HeldValue()
        self.pending = deque()      # wait: (instant, tick) not stepped yet [ns]
        self.waited = 0             # instants stepped after waiting for their samples
        self.wait_max_ns = 0        # the longest wait, from tick to the step [ns]
        self.wait_dropped = 0       # instants dropped after wait_limit or WAIT_CAPACITY
        self.underruns = 0
        self.underrun_max_ns = 0
        self.age_total_ns = 0
        self.evaluations = 0

    @property
    def underrun_policy(self):
        """Return the configuration's underrun policy."""
        return self.config.underrun_policy

    @property
    def delay_ns(self):
        """Return the configuration's input delay [ns]."""
        return self.config.delay_ns

    def configure(self, config, airfoil, sections=None):
        """Take a new configuration (same mode and delay: those are fixed at start-up).

        The samples stay (a wing's: same sections).
        """
        self.config, self.airfoil, self.sections = config, airfoil, sections
        self.predictor = self._predictor()
        self.samples.horizon_ns = config.horizon_ns

    def _predictor(self):
        """Return the linear predictor of ``extrapolation`` 'prediction' (None: not applicable).

        It applies to a single section's samples that carry rates (the cubic
        path): ``joint_states`` (theta, theta_dot, h, h_dot) and ``stamped`` with
        q (alpha, mach, q: alpha_dot = q M a / c).
        """
        config = self.config
        if (config.extrapolation != 'prediction' or config.underrun_policy != 'extrapolate'
                or config.interpolation != 'hermite' or self.sections is not None
                or config.derivative_q):
            return None
        if config.mode == 'joint_states':
            return Predictor(((0, 1, None, 1.0), (2, 3, None, 1.0)))
        return Predictor(((0, 2, 1, self.airfoil.speed_of_sound / self.airfoil.chord),))

    def due(self, tick_ns, periods=1, period_ns=0):
        """Return the instants a tick steps, in order [ns].

        A tick at ``tick_ns`` that spans ``periods`` periods of ``period_ns`` owns
        the instants ``tick_ns - delay - j period_ns``, j = periods - 1 .. 0,
        those the input path can give (after the first sample); with ``wait`` the
        instants still pending from earlier ticks come first, and an instant stays
        pending until a sample as new as it was received. Underruns are counted
        once per instant.
        """
        delay = self.config.delay_ns
        instants = []
        for j in range(periods - 1, -1, -1):
            t_ns = tick_ns - delay - j * period_ns
            newest = self._newest_known(t_ns, tick_ns)
            if newest is not None:      # before the first sample: nothing to step
                self._count_underrun(t_ns, newest)
                instants.append(t_ns)
        if self.config.underrun_policy != 'wait':
            return instants
        pending = self.pending
        for t_ns in instants:
            if len(pending) >= WAIT_CAPACITY:
                pending.popleft()
                self.wait_dropped += 1
            pending.append((t_ns, tick_ns))
        out = []
        while pending:
            t_ns, owner = pending[0]
            newest = self._newest_known(t_ns, tick_ns)
            if newest is None or self.samples.stamps[newest] < t_ns:
                break
            pending.popleft()
            if owner != tick_ns:
                self.waited += 1
                self.wait_max_ns = max(self.wait_max_ns, tick_ns - owner)
            out.append(t_ns)
        while pending and tick_ns - pending[0][1] > self.config.wait_limit_ns:
            pending.popleft()
            self.wait_dropped += 1
        return out

    def newest_stamp(self, known_ns):
        """Stamp of the newest sample received before ``known_ns`` [ns], or None."""
        newest = self.samples.newest_known(known_ns)
        return None if newest < 0 else self.samples.stamps[newest]

    def inputs_at(self, t_ns, known_ns):
        """Return (alpha, q, mach, beyond_ns, clipped, rates) at ``t_ns``.

        From the samples received before ``known_ns``. ``beyond_ns`` is how far
        ``t_ns`` lies past the newest of those samples (0 when they cover it);
        ``clipped`` whether alpha or q was clipped to its limit; ``rates`` the
        (alpha_dot [rad/s], q_dot [1/s]) of the Hermite interpolant for the model's
        cubic hold, or None (linear interpolation, samples without rates, inputs
        held or clipped). No counting:
        ``replay`` and the re-steps of a correction call it too. None while no
        sample (or, with the ``mach`` topic, no Mach) was received
        yet, or while ``t_ns`` is still before the first sample.
        """
        return self.inputs_over((t_ns,), known_ns)[0]

    def inputs_over(self, instants_ns, known_ns):
        """Return ``[inputs_at(t_ns, known_ns) for t_ns in instants_ns]``.

        The newest sample, the Mach number and the constants of the kinematics
        are found once for all the instants (a correction of K extrapolated
        instants, a late tick's missed instants), then one interval search and
        one cubic an instant.
        """
        config, samples = self.config, self.samples
        newest = samples.newest_known(known_ns)
        mach = None
        if config.mode == 'joint_states':
            mach = config.fixed_mach or self.mach.value_at(known_ns)
        if newest < 0 or (mach is None and config.mode == 'joint_states'):
            return [None] * len(instants_ns)
        stamps = samples.stamps
        newest_stamp = stamps[newest]
        oldest = -math.inf if samples.pruned else stamps[samples.start]
        reach = config.extrapolation_limit_ns if config.underrun_policy == 'extrapolate' else 0
        held_from = newest_stamp + reach    # inputs_at's instants: held at the limit
        motion = self._motion(known_ns, newest, mach)
        clip = self.sections.clip if self.sections is not None else None
        alpha_limit, q_limit = config.alpha_limit, config.q_limit
        given = []
        for t_ns in instants_ns:
            if t_ns < oldest:               # before the first sample: nothing yet
                given.append(None)
                continue
            alpha, q, mach, rates = motion(t_ns if t_ns <= held_from else held_from)
            if clip is not None:
                clipped_alpha, clipped_q, clipped = clip(alpha, q)
            else:
                clipped_alpha = min(max(alpha, -alpha_limit), alpha_limit)
                clipped_q = min(max(q, -q_limit), q_limit)
                clipped = clipped_alpha != alpha or clipped_q != q
            beyond = t_ns - newest_stamp
            given.append((clipped_alpha, clipped_q, mach, beyond if beyond > 0 else 0, clipped,
                          None if clipped or beyond > reach else rates))   # held or clipped
        return given

    def _newest_known(self, t_ns, known_ns):
        """Index of the newest sample received before ``known_ns``; None if none is usable."""
        samples = self.samples
        newest = samples.newest_known(known_ns)
        if newest < 0:
            return None
        if t_ns < samples.stamps[samples.start] and not samples.pruned:
            return None
        if self.config.mode == 'joint_states' and not self.config.fixed_mach and (
                self.mach.value_at(known_ns) is None):
            return None
        return newest

    def _count_underrun(self, t_ns, newest):
        newest_stamp = self.samples.stamps[newest]
        if t_ns > newest_stamp:
            self.underruns += 1
            self.underrun_max_ns = max(self.underrun_max_ns, t_ns - newest_stamp)
        self.age_total_ns += t_ns + self.config.delay_ns - newest_stamp
        self.evaluations += 1

    def _motion(self, known_ns, newest, mach):
        """Return the function of an instant [ns] giving (alpha, q, mach, rates) there.

        Unclipped, from the samples up to ``newest`` (rates: see ``inputs_at``);
        ``mach``: the ``joint_states`` Mach number. An instant past ``newest`` is
        extrapolated by the last interval, one before the oldest holds it.
        """
        config, params, samples = self.config, self.airfoil, self.samples
        stamps, values, first = samples.stamps, samples.values, samples.start + 1
        newest_stamp, predictor = stamps[newest], self.predictor
        predicted = []      # once an instant past the newest asks: [(interval [ns], rows)]

        def interval(t_ns):
            """Return the samples before and after ``t_ns``, its fraction, the length [s]."""
            if t_ns > newest_stamp and predictor is not None:
                if not predicted:
                    past = predictor.samples_past(samples, newest, config.extrapolation_limit_ns)
                    predicted.append(past)
                if predicted[0] is not None:        # between the predicted samples
                    length, rows = predicted[0]
                    j = min(math.ceil((t_ns - newest_stamp) / length), len(rows) - 1)
                    return (rows[j - 1], rows[j], (t_ns - newest_stamp) / length - (j - 1),
                            length * 1e-9)
            upper = bisect_left(stamps, t_ns, first, newest + 1)
            upper = upper if upper < newest else newest
            t0 = stamps[upper - 1]
            length = stamps[upper] - t0
            return (values[upper - 1], values[upper], (t_ns - t0 if t_ns > t0 else 0) / length,
                    length * 1e-9)

        if self.sections is not None:
            return self._section_motion(interval, newest, mach)
        if newest == samples.start:                 # one sample: held, no slopes
            held = self._held_inputs(values[newest], mach)
            return lambda t_ns: held
        cubic = config.interpolation == 'hermite'
        if config.mode == 'stamped':
            return self._stamped_motion(interval, cubic)
        speed, chord, pitch_axis = mach * params.speed_of_sound, params.chord, config.pitch_axis
        arm = (pitch_axis - 0.25) * chord
        offset, plunge = config.alpha_offset, bool(config.plunge_joint)
        order = EXTRAPOLATIONS[config.extrapolation]

        def joint_motion_at(t_ns):
            before, after, s, h = interval(t_ns)
            theta, theta_dot, theta_ddot = joint_motion(s, h, before[0], before[1], after[0],
                                                        after[1], cubic, order=order)
            h_dot = h_ddot = 0.0            # no plunge joint: h = 0
            if plunge:
                _, h_dot, h_ddot = joint_motion(s, h, before[2], before[3], after[2],
                                                after[3], cubic, order=order)
            alpha, q = joint_inputs(theta, theta_dot, h_dot, mach, chord,
                                    params.speed_of_sound, pitch_axis, offset)
            if theta_ddot is None or h_ddot is None:
                return alpha, q, mach, None
            # d/dt of joint_inputs at constant V: the rates of the model's cubic hold.
            return (alpha, q, mach,
                    (theta_dot - (h_ddot + arm * theta_ddot) / speed, theta_ddot * chord / speed))

        return joint_motion_at

    def _held_inputs(self, sample, mach):
        """(alpha, q, mach, None) of a single sample, held (no slopes)."""
        config, params = self.config, self.airfoil
        if config.mode == 'stamped':
            return sample[0], 0.0 if config.derivative_q else sample[2], sample[1], None
        theta, theta_dot, _, h_dot = sample
        return joint_inputs(theta, 0.0 if theta_dot != theta_dot else theta_dot,
                            0.0 if h_dot != h_dot else h_dot, mach, params.chord,
                            params.speed_of_sound, config.pitch_axis,
                            config.alpha_offset) + (mach, None)

    def _stamped_motion(self, interval, cubic):
        """``_motion`` of the ``stamped`` samples (alpha, mach, q)."""
        config = self.config
        rate_scale = self.airfoil.speed_of_sound / self.airfoil.chord  # alpha_dot = q M a / c
        order = EXTRAPOLATIONS[config.extrapolation]

        def stamped_motion_at(t_ns):
            before, after, s, h = interval(t_ns)
            mach = linear(s, h, before[1], after[1])[0]
            if config.derivative_q:
                alpha, alpha_dot = linear(s, h, before[0], after[0])
                return alpha, alpha_dot / (mach * rate_scale), mach, None
            if not cubic:
                return linear(s, h, before[0], after[0])[0], linear(
                    s, h, before[2], after[2])[0], mach, None
            alpha, alpha_dot, alpha_ddot = hermite_extrapolated(
                s, h, before[0], before[2] * before[1] * rate_scale,
                after[0], after[2] * after[1] * rate_scale, order)
            scale = 1.0 / (mach * rate_scale)
            return alpha, alpha_dot * scale, mach, (alpha_dot, alpha_ddot * scale)

        return stamped_motion_at

    def _section_motion(self, interval, newest, mach):
        """``_motion`` of a wing: each section's (alpha, q, mach, rates), (N,) arrays."""
        samples, sections = self.samples, self.sections
        mach = mach if self.config.mode == 'joint_states' else None
        if newest == samples.start:
            held = sections.held(samples.values[newest], mach)
            return lambda t_ns: held
        return lambda t_ns: sections.between(*interval(t_ns), mach)


class LatencyBudget:
    """Latency of the stamped samples (receive time - stamp): percentiles and late share.

    Parameters
    ----------
    delay_ns : int
        The input delay: a sample later than this is an underrun (or a correction).
    histogram : callable
        Makes an empty histogram with ``add(ns)``, ``percentile_us(p)``, ``count``,
        ``clear()`` (``timing.Histogram``).
    """

    def __init__(self, delay_ns, histogram):
        self.delay_ns = delay_ns
        self.total, self.window = histogram(), histogram()
        self.late_total = self.late_window = 0
        self.last_figures = {}

    def add(self, latency_ns):
        """Count one sample's latency [ns]."""
        self.total.add(latency_ns)
        self.window.add(latency_ns)
        if latency_ns > self.delay_ns:
            self.late_total += 1
            self.late_window += 1

    def figures(self):
        """Window and since-start percentiles [ms] and late shares [%]; starts a new window.

        Also kept as ``last_figures``, the window's WARN text (or None) as ``warning``.
        """
        values = {}
        for suffix, histogram, late in (('', self.window, self.late_window),
                                        ('_total', self.total, self.late_total)):
            for name, percent in (('p50', 50), ('p99', 99), ('p999', 99.9)):
                values[f'input_latency_{name}_ms{suffix}'] = _latency_ms(histogram, percent)
            values[f'input_later_than_delay_percent{suffix}'] = (
                round(100.0 * late / histogram.count, 3) if histogram.count else 'n/a')
        self.warning = self._warning(self.window, self.late_window)
        self.window.clear()
        self.late_window = 0
        self.last_figures = values
        return values

    warning = None      # the last window's WARN text, or None

    def _warning(self, histogram, late):
        if not histogram.count or late <= 0.01 * histogram.count:
            return None
        covered = 100.0 * (1.0 - late / histogram.count)
        needed = histogram.percentile_us(99.9)
        return (f'input_delay {self.delay_ns * 1e-6:g} ms covers {covered:.1f} % of samples; '
                + (f'{needed * 1e-3 + 0.001:.3f} ms would cover 99.9 %'
                   if needed < histogram.limit_us else
                   f'more than {histogram.limit_us * 1e-3:g} ms would be needed for 99.9 %'))


def _latency_ms(histogram, percent):
    """Return a latency percentile [ms]; '>= L' where it lies in the top bin L."""
    value = histogram.percentile_us(percent)
    if value >= histogram.limit_us:
        return f'>= {histogram.limit_us * 1e-3:g}'
    return round(value * 1e-3, 3)
