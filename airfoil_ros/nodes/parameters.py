# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The airloads node's parameters: one ``ParameterSpec`` table for declarations and docs.

The node declares ``PARAMETERS`` through ``parameter_spec.ParameterTable`` with
``node_config`` as its validation (naming the bad value and its limit), and
``markdown_table`` writes the documentation's list from the same table.
"""

from dataclasses import dataclass
import math
from typing import Optional

from airfoil_ros.inputs import (
    EXTRAPOLATIONS, INPUT_MODES, InputConfig, INTERPOLATIONS, UNDERRUN_POLICIES,
)
from airfoil_ros.model import AirfoilParams, ParameterError
from airfoil_ros.model.stall import load_stall_params, StallParams
from airfoil_ros.nodes import parameter_spec
from airfoil_ros.nodes.parameter_spec import ParameterSpec
from airfoil_ros.nodes.wing_parameters import WING_PARAMETERS
from airfoil_ros.stepping import RunConfig
from airfoil_ros.wing import WingConfig, WingError

__all__ = ['PARAMETERS', 'NodeConfig', 'InputConfig', 'ParameterError', 'ParameterSpec',
           'node_config', 'input_config', 'input_error', 'defaults', 'markdown_table',
           'check_values', 'MAX_CATCH_UP', 'CN_ALPHA_MAX']

# The largest lift-curve slope accepted, by cn_alpha and every cn_alpha_table slope [1/rad].
CN_ALPHA_MAX = 100.0
# Default bound of a late tick's catch-up [s] (as motion_node's, section_node's).
MAX_CATCH_UP = 1.0


_AIRFOIL = AirfoilParams()

PARAMETERS = (
    ParameterSpec('rate_hz', 1000.0, 'model step and publication rate [Hz]', 1.0, 10000.0),
    ParameterSpec('chord', _AIRFOIL.chord, 'chord c [m]', 1e-3, 100.0),
    ParameterSpec('speed_of_sound', _AIRFOIL.speed_of_sound, 'speed of sound a [m/s]',
                  1.0, 2000.0),
    ParameterSpec('cn_alpha', 0.0, 'lift-curve slope [1/rad]; 0 = linear theory 2 pi/beta '
                  '(unused while cn_alpha_table is set)', 0.0, CN_ALPHA_MAX),
    ParameterSpec('x_ac', _AIRFOIL.x_ac, 'aerodynamic centre [fraction of chord] (unused while '
                  'x_ac_table is set)', 0.0, 1.0),
    ParameterSpec('kr', _AIRFOIL.kr, 'factor on the noncirculatory time constants '
                  '(0.75 paper, 1 theory)', 0.01, 10.0),
    ParameterSpec('mach_min', 0.05, 'lowest accepted Mach number [-]', 0.0, 1.0),
    ParameterSpec('mach_max', 0.95, 'highest accepted Mach number [-]', 0.0, 1.0),
    ParameterSpec('initial', 'steady', 'state on start and reset: steady (equilibrium with '
                  'the first inputs) or rest (zero lags: the first inputs act as a step)',
                  choices=('steady', 'rest')),
    ParameterSpec('q_source', 'topic', "pitch rate from the 'q' topic, or 'derivative' of "
                  'alpha between ticks (alpha_dot c / V)', choices=('topic', 'derivative')),
    # --- input path: modes, joints, time alignment ---
    ParameterSpec('input_mode', 'topics', "topics: Float64 'alpha', 'q', 'mach'; stamped: "
                  "sensor_msgs/JointState on 'inputs' with names alpha, mach, q; "
                  "joint_states: ros2_control 'joint_states' (pitch and plunge joints)",
                  choices=INPUT_MODES, read_only=True),
    ParameterSpec('pitch_joint', 'pitch', 'joint_states: revolute pitch joint (position '
                  'theta [rad], nose up positive)', read_only=True),
    ParameterSpec('plunge_joint', '', 'joint_states: prismatic plunge joint (position h [m], '
                  "up positive); '' = none", read_only=True),
    ParameterSpec('pitch_axis', 0.25, 'joint_states: pitch axis [fraction of chord from the '
                  'leading edge]', -10.0, 10.0),
    ParameterSpec('alpha_offset', 0.0, 'joint_states: incidence at theta = 0 [rad]',
                  -math.pi, math.pi),
    ParameterSpec('mach', 0.0, "joint_states: fixed Mach number [-]; 0 = take the 'mach' "
                  'topic', 0.0, 1.0),
    ParameterSpec('input_delay', 0.002, 'stamped, joint_states: a tick at t evaluates the '
                  'inputs at t - input_delay by interpolation and stamps the loads so [s] '
                  '(diagnostics report the delay that would cover 99.9 % of the samples)',
                  0.0, 1.0, read_only=True),
    ParameterSpec('underrun_policy', 'extrapolate', 'stamped, joint_states: when no sample '
                  'reaches t - input_delay, extrapolate (on time, up to extrapolation_limit '
                  'past the newest sample; re-stepped with the true inputs when they arrive), '
                  'hold the newest and step on time, or wait for the samples and step (and '
                  'publish) that instant late, for at most input_timeout',
                  choices=UNDERRUN_POLICIES, read_only=True),
    ParameterSpec('extrapolation_limit', 0.01, 'stamped, joint_states with underrun_policy '
                  'extrapolate: how far past the newest sample the inputs are extrapolated; '
                  'beyond, they are held (counted) [s]', 0.0, 1.0),
    ParameterSpec('extrapolation', 'prediction', 'stamped, joint_states with underrun_policy '
                  'extrapolate and hermite interpolation: past the newest sample, a linear '
                  'prediction fitted over the last 128 samples (where it predicted the latest '
                  'samples better than the cubic; else the cubic), the cubic Hermite of the '
                  'last interval continued, or its Taylor polynomial of order 2 or 1',
                  choices=tuple(EXTRAPOLATIONS), read_only=True),
    ParameterSpec('interpolation', 'hermite', 'stamped (q topic), joint_states (with '
                  'velocities): between two samples cubic Hermite in alpha (theta, h) with the '
                  'rates the samples carry, O(dt^4), and the model steps with a cubic hold; or '
                  'linear in each value, O(dt^2) (samples without rates are always linear)',
                  choices=INTERPOLATIONS, read_only=True),
    ParameterSpec('clock_tolerance', 0.05, 'stamped, joint_states: a sample stamped further '
                  'than this in the future is rejected (clocks out of sync) [s]', 0.0, 3600.0),
    ParameterSpec('input_timeout', 0.5, 'an input older than this is stale [s]', 1e-3, 3600.0),
    ParameterSpec('stale_policy', 'hold', 'on a stale input: hold its last value and keep '
                  'publishing, or stop publishing until it is fresh', choices=('hold', 'stop')),
    ParameterSpec('alpha_attached_max', math.radians(15.0), '|alpha| above this warns: the '
                  'model has no dynamic stall [rad] (with stall_table: alpha beyond the table '
                  'warns instead)', 1e-3, math.pi / 2),
    ParameterSpec('publish_separate', True, 'also publish cn, cm, cc, cd as four Float64 '
                  'topics (the combined airloads message is always published)'),
    ParameterSpec('qos_depth', 1000, 'history depth of the input and output topics (1000: '
                  'a sender catching up 1 s at 1 kHz loses no sample)', 1, 1000,
                  read_only=True),
    ParameterSpec('tick_source', 'thread', 'thread: a dedicated thread sleeping to absolute '
                  'deadlines; timer: a ROS timer (always used with use_sim_time)',
                  choices=('thread', 'timer'), read_only=True),
    ParameterSpec('executor', 'events', 'executor spinning subscriptions and services: '
                  'events (rclpy.experimental.EventsExecutor) or single (SingleThreaded)',
                  choices=('events', 'single'), read_only=True),
    ParameterSpec('wake_early_us', 100, 'tick thread wakes this early and spins to the '
                  'deadline [us]', 0, 5000),
    ParameterSpec('max_catch_up', MAX_CATCH_UP, 'a tick later than this (a stall, a /clock '
                  'jump forward) is not caught up period by period: the model steps one period '
                  'from its state, the skipped instants are counted and reported (ERROR); a '
                  '/clock going back restarts the tick grid there, likewise [s]', 1e-3, 3600.0),
    ParameterSpec('realtime_priority', 0, 'SCHED_FIFO priority of the tick thread, 0 = off '
                  '(falls back with a warning where the OS refuses)', 0, 99, read_only=True),
    ParameterSpec('diagnostics_period', 1.0, 'period of /diagnostics [s]', 0.05, 60.0,
                  read_only=True),
    ParameterSpec('mcap_path', '', 'log to this MCAP file (a folder: a new file in it per '
                  "run); '' = off", read_only=True),
    ParameterSpec('log_queue', 20000, 'messages the MCAP writer may queue before it drops '
                  '(counted in diagnostics)', 100, 10_000_000, read_only=True),
    ParameterSpec('log_flush_period', 1.0, 'finish an MCAP chunk at least this often: the '
                  'most data a crash can lose [s]', 0.05, 60.0, read_only=True),
    # --- ROS integration and input plausibility ---
    ParameterSpec('cn_alpha_table', [], 'measured lift-curve slopes [mach, slope, mach, slope, '
                  '...] [-, 1/rad], interpolated in Mach; each slope in (0, 100] as cn_alpha; '
                  'empty = use cn_alpha', table=True),
    ParameterSpec('x_ac_table', [], 'measured aerodynamic centres [mach, x_ac, ...] [-], each '
                  'in [0, 1] as x_ac; empty = use x_ac', table=True),
    ParameterSpec('input_reliability', 'best_effort', 'QoS of the input subscriptions: '
                  'best_effort accepts reliable and best-effort publishers',
                  choices=('best_effort', 'reliable'), read_only=True),
    ParameterSpec('output_reliability', 'reliable', 'QoS of the published loads',
                  choices=('reliable', 'best_effort'), read_only=True),
    ParameterSpec('alpha_limit', math.pi, '|alpha| above this is rejected like NaN [rad]',
                  1e-3, math.pi),
    ParameterSpec('q_limit', 1.0, '|q| above this is rejected like NaN [-]; q = alpha_dot c / V '
                  '(harmonic pitch: q = 2 k amplitude, so 1 covers k = 1 at 0.5 rad)',
                  1e-6, 1000.0),
    ParameterSpec('density', 0.0, 'air density for the wrench topic [kg/m^3]; 0 = no wrench',
                  0.0, 100.0),
    ParameterSpec('span', 0.0, 'span the wrench acts on [m]; 0 = no wrench', 0.0, 1000.0),
    ParameterSpec('hardware_id', '', "diagnostics hardware_id; '' = the node's fully "
                  'qualified name', read_only=True),
    ParameterSpec('rate_margin', 0.05, 'diagnostics warn when the achieved rate is below the '
                  'target by more than this fraction [-]', 0.0, 1.0),
    ParameterSpec('stall_table', '', 'airfoil table (YAML, CSV or AeroDyn file) for the '
                  "Beddoes-Leishman stall model, e.g. config/airfoils/naca0012.yaml; '' = "
                  'attached flow only', read_only=True),
) + WING_PARAMETERS


@dataclass(frozen=True)
class NodeConfig:
    """A validated set of node parameter values."""

    airfoil: AirfoilParams
    rate_hz: float
    initial: str
    q_source: str
    input_timeout: float
    stale_policy: str
    alpha_attached_max: float
    publish_separate: bool
    wake_early_us: int
    alpha_limit: float
    q_limit: float
    density: float
    span: float
    rate_margin: float
    max_catch_up: float = MAX_CATCH_UP
    inputs: InputConfig = None
    stall: Optional[StallParams] = None
    wing: Optional[WingConfig] = None

    @property
    def period_ns(self):
        """Tick period [ns]."""
        return round(1e9 / self.rate_hz)

    @property
    def run(self):
        """Return the RunConfig of ``stepping.Stepper``: what a tick (and a replay) needs."""
        return RunConfig(airfoil=self.airfoil, rate_hz=self.rate_hz, initial=self.initial,
                         inputs=self.inputs, stall=self.stall, wing=self.wing)

    @property
    def wrench(self):
        """Whether the dimensional loads are published (density and a span set)."""
        spans = (self.span,) if self.wing is None else self.wing.spans
        return self.density > 0.0 and max(spans) > 0.0


def _table(name, value, low, high, low_open=False):
    """Convert a flat ``[mach, value, ...]`` double array into pairs (None if empty).

    Each value must lie in [low, high] (``low_open``: in (low, high]).
    """
    values = list(value)
    if not values:
        return None
    if len(values) < 4 or len(values) % 2:
        raise ParameterError(
            f'{name} = {values}: expected an empty list or a flat list '
            f'[mach, value, mach, value, ...] of at least two pairs, got {len(values)} numbers')
    pairs = list(zip(values[0::2], values[1::2]))
    for mach, entry in pairs:
        if not ((low < entry) if low_open else (low <= entry)) or not entry <= high:
            interval = f"{'(' if low_open else '['}{low:g}, {high:g}]"
            raise ParameterError(f'{name}: the value {entry!r} at mach {mach:g} is outside '
                                 f'{interval}')
    return pairs


def node_config(values):
    """Validate a mapping of every parameter name to its value.

    Tables may arrive as lists, tuples or ``array.array`` (as rclpy hands them).

    Raises
    ------
    ParameterError
        Naming the first bad value and its limit.
    """
    check_values(values)
    cn_alpha = _table('cn_alpha_table', values['cn_alpha_table'], 0.0, CN_ALPHA_MAX,
                      low_open=True)
    if cn_alpha is None and values['cn_alpha'] != 0:
        cn_alpha = float(values['cn_alpha'])
    x_ac = _table('x_ac_table', values['x_ac_table'], 0.0, 1.0)
    wing = wing_config(values)
    airfoil = AirfoilParams(
        chord=values['chord'], speed_of_sound=values['speed_of_sound'], cn_alpha=cn_alpha,
        x_ac=float(values['x_ac']) if x_ac is None else x_ac,
        kr=values['kr'], mach_min=values['mach_min'], mach_max=values['mach_max'])
    return NodeConfig(
        airfoil=airfoil, rate_hz=float(values['rate_hz']), initial=values['initial'],
        q_source=values['q_source'], input_timeout=float(values['input_timeout']),
        stale_policy=values['stale_policy'],
        alpha_attached_max=float(values['alpha_attached_max']),
        publish_separate=bool(values['publish_separate']),
        wake_early_us=int(values['wake_early_us']), inputs=input_config(values, airfoil),
        stall=load_stall_params(values['stall_table']) if values['stall_table'] else None,
        wing=wing,
        **{name: float(values[name]) for name in (
            'alpha_limit', 'q_limit', 'density', 'span', 'rate_margin', 'max_catch_up')})


def wing_config(values):
    """Build the validated ``WingConfig`` of ``sections`` (None: one section).

    Raises
    ------
    WingError
        A bad array entry (named), or sections with an input mode or model they
        do not take (``topics``: one value a topic).
    """
    wing = WingConfig.from_parameters(values)
    if wing is not None and values['input_mode'] == 'topics':
        raise WingError(f'sections ({wing.count}) need input_mode stamped (names '
                        '<section>/alpha, <section>/q, <section>/mach) or joint_states, '
                        'not topics')
    return wing


def input_config(values, airfoil=None):
    """Build the input path's validated ``InputConfig`` from parameter values.

    The ranges are checked by ``node_config``; with ``airfoil`` a fixed ``mach``
    is checked against its range. ``replay`` rebuilds an older log's config here.
    """
    mach = float(values['mach'])
    if mach and airfoil is not None and airfoil.mach_error(mach):
        raise ParameterError(f'mach = {mach}: expected 0 (the mach topic) or '
                             + airfoil.mach_error(mach))
    if values['input_mode'] == 'joint_states' and not values['pitch_joint']:
        raise ParameterError("pitch_joint = '': joint_states needs a pitch joint name")
    return InputConfig(
        mode=values['input_mode'], delay_ns=round(values['input_delay'] * 1e9),
        clock_tolerance_ns=round(values['clock_tolerance'] * 1e9),
        underrun_policy=values['underrun_policy'],
        wait_limit_ns=round(values['input_timeout'] * 1e9),
        interpolation=values['interpolation'],
        extrapolation_limit_ns=round(values['extrapolation_limit'] * 1e9),
        extrapolation=values['extrapolation'],
        derivative_q=values['q_source'] == 'derivative', pitch_joint=values['pitch_joint'],
        plunge_joint=values['plunge_joint'], pitch_axis=float(values['pitch_axis']),
        alpha_offset=float(values['alpha_offset']), fixed_mach=mach,
        alpha_limit=float(values['alpha_limit']), q_limit=float(values['q_limit']))


def input_error(config, name, value):
    """Why an input sample is rejected (counted and held like NaN), or None.

    ``alpha`` [rad] and ``q`` [-] must be finite and within ``alpha_limit`` and
    ``q_limit``; ``mach`` finite and inside the model's Mach range.
    """
    if not math.isfinite(value):
        return f'{name} = {value}: not finite'
    if name == 'mach':
        return config.airfoil.mach_error(value)
    limit = {'alpha': config.alpha_limit, 'q': config.q_limit}.get(name)
    if limit is not None and not abs(value) <= limit:
        return f'{name} = {value:g}: |{name}| > {name}_limit = {limit:g}'
    return None


def defaults():
    """Every parameter's default value."""
    return parameter_spec.defaults(PARAMETERS)


def markdown_table(specs=PARAMETERS):
    """Write the documentation's parameter list from ``specs`` (default ``PARAMETERS``)."""
    return parameter_spec.markdown_table(specs)


def check_values(values, specs=PARAMETERS):
    """Check every value of ``specs`` (default ``PARAMETERS``) against its choices and range.

    Raises
    ------
    ParameterError
        Naming the first bad value and its limit.
    """
    parameter_spec.check_values(values, specs)
