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
takes them, by the tick source of the airloads node (``common.FixedRateTicking``:
a thread sleeping to absolute deadlines, or under sim time a ROS timer on /clock):
a tick that comes late publishes the samples of the periods it missed first, each
stamped with its instant, so a stall of this process delays samples but leaves no
gap in them (up to ``MAX_CATCH_UP_S``; beyond it the missed samples are skipped
and counted). The reliable QoS keeps ``CATCH_UP_DEPTH`` messages, so that
such a burst reaches a subscriber that keeps as many.

The motion's parameters can change at run time (the motion is rebuilt and
continues from the same clock); ``output``, ``qos`` and the joint names cannot.
"""

from dataclasses import dataclass
import math
import sys
import threading
import time

from airfoil_ros.motion import build_motion, joint_motion, MOTIONS
from airfoil_ros.nodes.common import (
    build_qos, FixedRateTicking, run_node, spin_until_stopped,
)
from airfoil_ros.timing import ClockGrid, set_fifo_priority, set_timer_slack
from rcl_interfaces.msg import FloatingPointRange, ParameterDescriptor, SetParametersResult
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from rclpy.time import Time
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64

OUTPUTS = ('topics', 'stamped', 'joint_states', 'all')
# The longest stall [s] whose missed samples are published late; beyond it they are skipped.
MAX_CATCH_UP_S = 1.0
# History depth of the reliable QoS: a 1 s burst at 1 kHz.
CATCH_UP_DEPTH = 1000
# The tick thread wakes this early and spins to the deadline (as airloads_node's default).
WAKE_EARLY_US = 100
QOS_KINDS = ('reliable', 'sensor_data')
# Parameters fixed at start-up: they choose publishers.
READ_ONLY = ('output', 'qos', 'pitch_joint', 'plunge_joint', 'time_origin_ns',
             'realtime_priority')
# String parameters with their accepted values ("one of" checks).
CHOICES = {'motion': MOTIONS, 'output': OUTPUTS, 'qos': QOS_KINDS}

# name: (default, description, (low, high) or None)
MOTION_PARAMETERS = {
    'motion': ('pitch', 'one of ' + ', '.join(MOTIONS), None),
    'frame': ('', "NASA McAlister 1982 frame (e.g. '10022'): its pitch oscillation, chord "
              "0.61 m, a = 340 m/s, overriding the motion parameters; '' = none", None),
    'rate_hz': (1000.0, 'publication rate [Hz]', (0.1, 10000.0)),
    'duration': (0.0, 'stop after this long [s]; 0 = run until stopped', (0.0, 1e6)),
    'mach': (0.4, 'Mach number (mean for rotor) [-]', (0.0, 1.0)),
    'mach_amplitude': (0.0, 'rotor: once-per-revolution Mach amplitude [-]', (0.0, 1.0)),
    'alpha_mean': (0.0, 'mean angle; ramp/step start angle [rad]', (-math.pi, math.pi)),
    'alpha_amplitude': (math.radians(5.0), 'oscillation amplitude [rad]', (0.0, math.pi)),
    'alpha_end': (math.radians(10.0), 'ramp/step final angle [rad]', (-math.pi, math.pi)),
    'alpha_phase': (0.0, 'rotor: phase of alpha against azimuth [rad]', (-10.0, 10.0)),
    'k': (0.075, 'reduced frequency omega c / 2V [-]', (0.0, 10.0)),
    'frequency_hz': (0.0, 'oscillation frequency [Hz]; 0 = use k', (0.0, 10000.0)),
    'harmonics': ([0.0, 0.0, 0.0], 'pitch: extra harmonics [n, amplitude rad, phase rad, ...]',
                  None),
    'ramp_rate': (math.radians(100.0), 'ramp pitch rate [rad/s]', (-1e4, 1e4)),
    'start_time': (0.5, 'ramp/step start time [s]', (0.0, 1e6)),
    'revolutions_per_s': (5.0, 'rotor: revolutions per second [Hz]', (0.0, 1000.0)),
    'csv_path': ('', 'csv: file of time, alpha, q, mach', None),
    'loop': (True, 'csv: repeat the file', None),
    'chord': (0.3, 'chord, for q = alpha_dot c / V [m]', (1e-3, 100.0)),
    'speed_of_sound': (340.3, 'speed of sound, for V = M a [m/s]', (1.0, 2000.0)),
    'output': ('topics', 'one of ' + ', '.join(OUTPUTS) + ': what a rig would publish', None),
    'pitch_joint': ('pitch', 'joint_states: name of the pitch joint', None),
    'plunge_joint': ('plunge', 'joint_states: name of the plunge joint', None),
    'qos': ('reliable', f'reliable (depth {CATCH_UP_DEPTH}) or sensor_data', None),
    'time_origin_ns': (0, 'ROS time [ns] at which the motion time is 0; 0 = the first '
                       'publication (a known origin lets a tool compute the motion offline)',
                       None),
    'realtime_priority': (0, 'SCHED_FIFO priority 1 .. 99 of the sample thread, 0 = off (falls '
                          'back with a warning where the OS refuses)', None),
}


def motion_defaults():
    """Every motion_node parameter's default value, by name."""
    return {name: default for name, (default, _, _) in MOTION_PARAMETERS.items()}


def check_motion_values(values):
    """Check the choices and build the motion; raise ValueError naming the bad value."""
    for name, accepted in CHOICES.items():
        if values[name] not in accepted:
            raise ValueError(f'{name} = {values[name]!r} is not one of: '
                             + ', '.join(accepted))
    rate = values['rate_hz']
    if not (isinstance(rate, float) and 0.1 <= rate <= 10000.0):
        raise ValueError(f'rate_hz = {rate!r}: expected a number of Hz in [0.1, 10000]')
    priority = values['realtime_priority']
    if not (isinstance(priority, int) and 0 <= priority <= 99):
        raise ValueError(f'realtime_priority = {priority!r}: expected an integer in [0, 99]')
    return build_motion(values['motion'], values)


@dataclass(frozen=True)
class SampleTiming:
    """The sample grid as ``FixedRateTicking`` reads it."""

    rate_hz: float
    wake_early_us: int = WAKE_EARLY_US

    @property
    def period_ns(self):
        """Sample period [ns]."""
        return round(1e9 / self.rate_hz)


class MotionNode(FixedRateTicking, Node):
    """Publish a standard forcing as topics, stamped samples and/or joint states."""

    def __init__(self, qos=None, **kwargs):
        super().__init__('motion_node', **kwargs)
        for name, (default, description, limits) in MOTION_PARAMETERS.items():
            descriptor = ParameterDescriptor(description=description,
                                             read_only=name in READ_ONLY)
            if limits is not None:
                descriptor.floating_point_range = [FloatingPointRange(
                    from_value=limits[0], to_value=limits[1])]
            if name in CHOICES:
                descriptor.additional_constraints = 'one of: ' + ', '.join(CHOICES[name])
            self.declare_parameter(name, default, descriptor)
        self.values = self._values()
        self.motion = check_motion_values(self.values)
        self.duration = self.values['duration']
        qos = qos if qos is not None else build_qos(self.values['qos'], CATCH_UP_DEPTH)
        output = self.values['output']
        self._input_pubs = []
        if output in ('topics', 'all'):
            self._input_pubs = [self.create_publisher(Float64, name, qos)
                                for name in ('alpha', 'q', 'mach')]
        self._stamped_pub = (self.create_publisher(JointState, 'inputs', qos)
                             if output in ('stamped', 'all') else None)
        self._joints_pub = self._mach_pub = None
        if output in ('joint_states', 'all'):
            self._joints_pub = self.create_publisher(JointState, 'joint_states', qos)
            self._mach_pub = (self._input_pubs[2] if self._input_pubs
                              else self.create_publisher(Float64, 'mach', qos))
        self._stamped = JointState(name=['alpha', 'mach', 'q'])
        self._joints = JointState(name=[self.values['pitch_joint'],
                                        self.values['plunge_joint']])
        self._start_ns = None           # ROS time of motion time 0 [ns]
        self.caught_up = 0              # samples published late, for missed periods
        self.skipped = 0                # samples skipped after a stall beyond MAX_CATCH_UP_S
        self._message = Float64()
        self.finished = False
        self.config = SampleTiming(self.values['rate_hz'])
        self._new_timing = None
        self._stop, self._thread, self._timer, self._grid = threading.Event(), None, None, (
            ClockGrid())
        self.add_on_set_parameters_callback(self._validate_parameters)
        self.add_post_set_parameters_callback(self._apply_parameters)
        self.get_logger().info(f"publishing {self.values['motion']} motion at "
                               f"{self.values['rate_hz']:g} Hz as {output}")

    def start(self):
        """Start sampling: a tick thread, or under sim time a ROS timer."""
        if self.get_parameter('use_sim_time').value:
            self._start_timer()
            return
        ros_start, mono_start = self.get_clock().now().nanoseconds, time.monotonic_ns()
        self._thread = threading.Thread(target=self._run_tick_thread,
                                        args=(ros_start, mono_start), daemon=True,
                                        name='motion_samples')
        self._thread.start()

    def _run_tick_thread(self, ros_start, mono_start):
        set_timer_slack(1)
        priority = self.values['realtime_priority']
        if priority:
            error = set_fifo_priority(priority)
            if error is not None:
                self.get_logger().warn(f'SCHED_FIFO {priority} refused ({error}): normal '
                                       'scheduling')
        sys.setswitchinterval(1e-4)         # a thread woken from sleep gets the GIL soon
        self._run_schedule(ros_start, mono_start)

    def destroy_node(self):
        """Stop sampling, say how many samples came late or were skipped, destroy the node."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2.0)
        text = (f'samples published late after a missed period: {self.caught_up}, skipped '
                f'after a stall beyond {MAX_CATCH_UP_S:g} s: {self.skipped}')
        if self.context.ok():
            self.get_logger().info(text)
        else:                              # after SIGINT/SIGTERM /rosout is gone
            print(f'[INFO] [{self.get_name()}]: {text}', file=sys.stderr)
        return super().destroy_node()

    def _values(self, overrides=()):
        values = {name: self.get_parameter(name).value for name in MOTION_PARAMETERS}
        values.update({p.name: p.value for p in overrides})
        return values

    def _validate_parameters(self, parameters):
        try:
            check_motion_values(self._values(parameters))
        except (ValueError, TypeError, OSError) as error:
            return SetParametersResult(successful=False, reason=str(error))
        return SetParametersResult(successful=True)

    def _apply_parameters(self, parameters):
        values = self._values()
        self.motion = check_motion_values(values)
        self.duration = values['duration']
        if values['rate_hz'] != self.values['rate_hz']:       # from the next tick on
            self._new_timing = SampleTiming(values['rate_hz'])
        self.values = values

    def _tick(self, periods, lateness_ns, tick_ns):
        """Publish the samples of the ``periods`` instants to ``tick_ns``; new period or None."""
        if self._start_ns is None:
            self._start_ns = self.values['time_origin_ns'] or tick_ns
        period = self.config.period_ns
        if (periods - 1) * period > MAX_CATCH_UP_S * 1e9:
            self.skipped += periods - 1
            periods = 1
        self.caught_up += periods - 1
        for j in range(periods - 1, -1, -1):
            self._publish_sample(tick_ns - j * period)
        timing, self._new_timing = self._new_timing, None
        if timing is None:
            return None
        self.config = timing
        return timing.period_ns

    def _publish_sample(self, stamp_ns):
        t = (stamp_ns - self._start_ns) * 1e-9
        if self.duration and t > self.duration:
            self.finished = True
            return
        alpha, q, mach = (float(v) for v in self.motion(t))
        message = self._message
        for publisher, value in zip(self._input_pubs, (alpha, q, mach)):
            message.data = value
            publisher.publish(message)
        stamp = Time(nanoseconds=stamp_ns).to_msg()
        if self._stamped_pub is not None:
            self._stamped.header.stamp = stamp
            self._stamped.position = [alpha, mach, q]
            self._stamped_pub.publish(self._stamped)
        if self._joints_pub is not None:
            theta, theta_dot, h, h_dot = (float(v) for v in joint_motion(
                self.motion, t, self.values['chord'], self.values['speed_of_sound']))
            joints = self._joints
            joints.header.stamp = stamp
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
