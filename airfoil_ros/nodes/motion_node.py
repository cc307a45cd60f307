# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""ROS 2 node publishing a standard forcing as a rig would.

For demos and dry runs of ``airloads_node``: the motion is evaluated at the
node's clock (sim time aware) since start, at ``rate_hz``. ``output`` chooses what
is published, each message stamped with the instant it describes:

- ``topics``: ``std_msgs/Float64`` on ``alpha`` [rad], ``q`` [-], ``mach`` [-];
- ``stamped``: one ``sensor_msgs/JointState`` on ``inputs`` (names alpha, mach, q);
- ``joint_states``: ``joint_states`` as ros2_control publishes it, the pitch joint
  (theta [rad], nose up) and the plunge joint (h [m], up) with velocities, pitch
  about c/4 (``motion.joint_motion``), and the Mach number on ``mach``;
- ``all``: all of these.

Samples are taken on a fixed grid of ``rate_hz``, as a hardware-timed encoder
takes them, by the tick source every node owns (``ticker.Ticker``: a thread
sleeping to absolute deadlines, or under sim time a ROS timer on /clock): a tick
that comes late publishes the samples of the periods it missed first, each
stamped with its instant, so a stall of this process delays samples but leaves no
gap in them (up to ``max_catch_up``; beyond it the missed samples are skipped and
counted). The reliable QoS keeps ``CATCH_UP_DEPTH`` messages, so that such a
burst reaches a subscriber that keeps as many.

The motion's parameters can change at run time (the motion is rebuilt and
continues from the same clock); ``output``, ``qos`` and the joint names cannot.
"""

from dataclasses import dataclass, replace
import math
import sys
import threading

from airfoil_ros.interface import (
    JOINT_STATES_TOPIC, MACH_TOPIC, set_stamp, STAMPED_INPUT_NAMES, STAMPED_INPUTS_TOPIC,
    TOPIC_INPUTS,
)
from airfoil_ros.motion import build_motion, joint_motion, MOTIONS
from airfoil_ros.nodes import parameter_spec
from airfoil_ros.nodes.common import build_qos, run_node, say_at_shutdown, spin_until_stopped
from airfoil_ros.nodes.parameter_spec import ParameterSpec, ParameterTable
from airfoil_ros.nodes.parameters import MAX_CATCH_UP
from airfoil_ros.nodes.ticker import Ticker
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64

OUTPUTS = ('topics', 'stamped', 'joint_states', 'all')
# History depth of the reliable QoS: a 1 s burst at 1 kHz.
CATCH_UP_DEPTH = 1000
# The tick thread wakes this early and spins to the deadline (as airloads_node's default).
WAKE_EARLY_US = 100
QOS_KINDS = ('reliable', 'sensor_data')

MOTION_PARAMETERS = (
    ParameterSpec('motion', 'pitch', 'the forcing', choices=MOTIONS),
    ParameterSpec('frame', '', "NASA McAlister 1982 frame (e.g. '10022'): its pitch "
                  'oscillation, chord 0.61 m, a = 340 m/s, overriding the motion parameters; '
                  "'' = none"),
    ParameterSpec('rate_hz', 1000.0, 'publication rate [Hz]', 0.1, 10000.0),
    ParameterSpec('duration', 0.0, 'stop after this long [s]; 0 = run until stopped',
                  0.0, 1e6),
    ParameterSpec('mach', 0.4, 'Mach number (mean for rotor) [-]', 0.0, 1.0),
    ParameterSpec('mach_amplitude', 0.0, 'rotor: once-per-revolution Mach amplitude [-]',
                  0.0, 1.0),
    ParameterSpec('alpha_mean', 0.0, 'mean angle; ramp/step start angle [rad]',
                  -math.pi, math.pi),
    ParameterSpec('alpha_amplitude', math.radians(5.0), 'oscillation amplitude [rad]',
                  0.0, math.pi),
    ParameterSpec('alpha_end', math.radians(10.0), 'ramp/step final angle [rad]',
                  -math.pi, math.pi),
    ParameterSpec('alpha_phase', 0.0, 'rotor: phase of alpha against azimuth [rad]',
                  -10.0, 10.0),
    ParameterSpec('k', 0.075, 'reduced frequency omega c / 2V [-]', 0.0, 10.0),
    ParameterSpec('frequency_hz', 0.0, 'oscillation frequency [Hz]; 0 = use k', 0.0, 10000.0),
    ParameterSpec('harmonics', [0.0, 0.0, 0.0], 'pitch: extra harmonics [n, amplitude rad, '
                  'phase rad, ...]', array=True),
    ParameterSpec('ramp_rate', math.radians(100.0), 'ramp pitch rate [rad/s]', -1e4, 1e4),
    ParameterSpec('start_time', 0.5, 'ramp/step start time [s]', 0.0, 1e6),
    ParameterSpec('revolutions_per_s', 5.0, 'rotor: revolutions per second [Hz]', 0.0, 1000.0),
    ParameterSpec('csv_path', '', 'csv: file of time, alpha, q, mach'),
    ParameterSpec('loop', True, 'csv: repeat the file'),
    ParameterSpec('chord', 0.3, 'chord, for q = alpha_dot c / V [m]', 1e-3, 100.0),
    ParameterSpec('speed_of_sound', 340.3, 'speed of sound, for V = M a [m/s]', 1.0, 2000.0),
    ParameterSpec('output', 'topics', 'what a rig would publish', choices=OUTPUTS,
                  read_only=True),
    ParameterSpec('pitch_joint', 'pitch', 'joint_states: name of the pitch joint',
                  read_only=True),
    ParameterSpec('plunge_joint', 'plunge', 'joint_states: name of the plunge joint',
                  read_only=True),
    ParameterSpec('qos', 'reliable', f'reliable (depth {CATCH_UP_DEPTH}) or sensor_data',
                  choices=QOS_KINDS, read_only=True),
    ParameterSpec('time_origin_ns', 0, 'ROS time [ns] at which the motion time is 0; 0 = the '
                  'first publication (a known origin lets a tool compute the motion offline)',
                  read_only=True),
    ParameterSpec('max_catch_up', MAX_CATCH_UP, 'a tick later than this (a stall, a /clock '
                  'jump forward) publishes no samples for the missed instants: they are '
                  'skipped and counted; a /clock going back restarts the sample grid there [s]',
                  1e-3, 3600.0),
    ParameterSpec('realtime_priority', 0, 'SCHED_FIFO priority of the sample thread, 0 = off '
                  '(falls back with a warning where the OS refuses)', 0, 99, read_only=True),
)


@dataclass(frozen=True)
class MotionConfig:
    """A validated set of motion_node parameter values."""

    motion: object
    rate_hz: float
    duration: float
    max_catch_up: float
    values: dict

    @property
    def period_ns(self):
        """Sample period [ns]."""
        return round(1e9 / self.rate_hz)


def motion_defaults():
    """Every motion_node parameter's default value, by name."""
    return parameter_spec.defaults(MOTION_PARAMETERS)


def motion_config(values):
    """Check every value and build the motion; raise ValueError naming the bad value."""
    parameter_spec.check_values(values, MOTION_PARAMETERS)
    return MotionConfig(build_motion(values['motion'], values), float(values['rate_hz']),
                        float(values['duration']), float(values['max_catch_up']),
                        dict(values))


class MotionNode(Node):
    """Publish a standard forcing as topics, stamped samples and/or joint states."""

    def __init__(self, qos=None, **kwargs):
        super().__init__('motion_node', **kwargs)
        self.parameters = ParameterTable(self, MOTION_PARAMETERS, motion_config)
        self.parameters.on_change(self._apply_parameters)
        self.config = self.parameters.config
        values = self.config.values
        qos = qos if qos is not None else build_qos(values['qos'], CATCH_UP_DEPTH)
        output = values['output']
        self._input_pubs = []
        if output in ('topics', 'all'):
            self._input_pubs = [self.create_publisher(Float64, name, qos)
                                for name in TOPIC_INPUTS]
        self._stamped_pub = (self.create_publisher(JointState, STAMPED_INPUTS_TOPIC, qos)
                             if output in ('stamped', 'all') else None)
        self._joints_pub = self._mach_pub = None
        if output in ('joint_states', 'all'):
            self._joints_pub = self.create_publisher(JointState, JOINT_STATES_TOPIC, qos)
            self._mach_pub = (self._input_pubs[2] if self._input_pubs
                              else self.create_publisher(Float64, MACH_TOPIC, qos))
        self._stamped = JointState(name=list(STAMPED_INPUT_NAMES))
        self._joints = JointState(name=[values['pitch_joint'], values['plunge_joint']])
        self._start_ns = None           # ROS time of motion time 0 [ns]
        self.caught_up = 0              # samples published late, for missed periods
        self.skipped = 0                # samples skipped after a stall beyond max_catch_up
        self._message = Float64()
        self.finished = False
        self._new_rate = None           # rate_hz from the next tick on
        self._config_lock = threading.Lock()
        self._ticker = Ticker(self, self._tick, self.config.period_ns, use_thread=True,
                              name='motion_samples', wake_early_ns=lambda: WAKE_EARLY_US * 1000,
                              max_catch_up_s=self.config.max_catch_up,
                              realtime_priority=values['realtime_priority'],
                              on_jump=self._on_clock_jump)
        self.get_logger().info(f"publishing {values['motion']} motion at "
                               f'{self.config.rate_hz:g} Hz as {output}')

    @property
    def motion(self):
        """Return the motion published (``motion(t) -> (alpha, q, mach)``)."""
        return self.config.motion

    def start(self):
        """Start sampling: a tick thread, or under sim time a ROS timer."""
        self._ticker.start()

    def destroy_node(self):
        """Stop sampling, say how many samples came late or were skipped, destroy the node."""
        self._ticker.stop()
        text = (f'samples published late after a missed period: {self.caught_up}, skipped '
                f'after a stall beyond {self.config.max_catch_up:g} s: {self.skipped}')
        say_at_shutdown(self, text)
        return super().destroy_node()

    def _apply_parameters(self, config):
        # The motion applies at once; a new rate from the next tick on.
        with self._config_lock:
            rate = self._new_rate or self.config.rate_hz
            if config.rate_hz != rate:
                self._new_rate = config.rate_hz
            self.config = replace(config, rate_hz=self.config.rate_hz)
        self._ticker.max_catch_up_ns = round(config.max_catch_up * 1e9)

    def _on_clock_jump(self, jump):
        self.skipped += jump.skipped

    def _tick(self, periods, lateness_ns, tick_ns):
        """Publish the samples of the ``periods`` instants to ``tick_ns``; new period or None."""
        period = self.config.period_ns           # the missed periods are of it
        new_period = None
        if self._new_rate is not None:
            with self._config_lock:
                self.config = replace(self.config, rate_hz=self._new_rate)
                self._new_rate = None
            new_period = self.config.period_ns if self.config.period_ns != period else None
        if self._start_ns is None:
            self._start_ns = self.config.values['time_origin_ns'] or tick_ns
        self.caught_up += periods - 1
        for j in range(periods - 1, -1, -1):
            self._publish_sample(tick_ns - j * period)
        return new_period

    def _publish_sample(self, stamp_ns):
        t = (stamp_ns - self._start_ns) * 1e-9
        duration = self.config.duration
        if duration and t > duration:
            self.finished = True
            return
        alpha, q, mach = (float(v) for v in self.config.motion(t))
        message = self._message
        for publisher, value in zip(self._input_pubs, (alpha, q, mach)):
            message.data = value
            publisher.publish(message)
        if self._stamped_pub is not None:
            set_stamp(self._stamped.header.stamp, stamp_ns)
            self._stamped.position = [alpha, mach, q]
            self._stamped_pub.publish(self._stamped)
        if self._joints_pub is not None:
            values = self.config.values
            theta, theta_dot, h, h_dot = (float(v) for v in joint_motion(
                self.config.motion, t, values['chord'], values['speed_of_sound']))
            joints = self._joints
            set_stamp(joints.header.stamp, stamp_ns)
            joints.position, joints.velocity = [theta, h], [theta_dot, h_dot]
            self._joints_pub.publish(joints)
            if not self._input_pubs:
                message.data = mach
                self._mach_pub.publish(message)


def main(args=None):
    """Entry point of ``motion_node`` (exit code 2 and one line on a start-up error)."""
    def spin(node, stop):
        # EventsExecutor: a 1 kHz timer at a third of the CPU of SingleThreadedExecutor.
        executor = EventsExecutor()
        executor.add_node(node)
        node.start()
        spin_until_stopped(executor, lambda: node.finished, stop)
    return run_node('motion_node', MotionNode, spin, args)


if __name__ == '__main__':
    sys.exit(main())
