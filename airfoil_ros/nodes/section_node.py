# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""A virtual 2-DOF typical section for rigs: airloads in, joint states out.

Thin glue around ``airfoil_ros.model.aeroelastic.structure_step``. Each tick
advances the structure exactly over one period with the newest C_N and C_M
held, then publishes ``joint_states`` (``sensor_msgs/JointState``, joints
``pitch`` [rad, nose up] and ``plunge`` [m, UP: the joint carries -h, the book's
plunge being down], positions and velocities, stamped with the tick time) and
``mach`` (``std_msgs/Float64``, V / speed_of_sound). In: ``airloads``, the
combined message of airloads_node; C_N and C_M are looked up by name. With
airloads_node in ``joint_states`` mode (``pitch_axis`` = (1 + a)/2, chord = 2b)
the two nodes are an aeroelastic loop over DDS. ``~/perturb``
(``std_srvs/Trigger``, up to ``SERVICE_QUEUE`` calls queued) adds the ``perturb_*``
parameters to the state. Parameters: ``section_parameters.SECTION_PARAMETERS``;
ticks: ``ticker.Ticker`` (``max_catch_up`` bounds a late tick). Diagnostics
(``section_assessment``): WARN before any loads arrived (the section moves free),
for rejected loads and missed ticks; ERROR at ``pitch_limit``, after a clock jump,
and when loads stop arriving (the section steps on the last loads held; also in
the ROS log, at most once a second).
"""

import math
import sys
import time

from airfoil_ros.interface import (
    AIRLOADS_TOPIC, DIAGNOSTICS_TOPIC, JOINT_STATES_TOPIC, MACH_TOPIC, PERTURB_SERVICE,
    SECTION_JOINTS, SECTION_LOAD_FIELDS, SERVICE_QUEUE, set_stamp, stamp_ns,
)
from airfoil_ros.model.aeroelastic import structure_step
from airfoil_ros.nodes.common import (
    build_qos, run_node, say_at_shutdown, spin_until_stopped, summary_line,
)
from airfoil_ros.nodes.parameter_spec import ParameterTable
from airfoil_ros.nodes.rate_limited_log import RateLimitedLog
from airfoil_ros.nodes.section_parameters import section_config, SECTION_PARAMETERS
from airfoil_ros.nodes.ticker import Ticker
from airfoil_ros.timing import Histogram
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64
from std_srvs.srv import Trigger

JOINTS = SECTION_JOINTS
LOAD_NAMES = SECTION_LOAD_FIELDS


class SectionNode(Node):
    """Fixed-rate exact integration of a typical section under the received airloads."""

    def __init__(self, **kwargs):
        super().__init__('section_node', **kwargs)
        self.parameters = ParameterTable(self, SECTION_PARAMETERS, section_config)
        self.config = self.parameters.config
        self.parameters.on_change(self._apply_parameters)
        self._pending_config = None
        self._discretize()
        self.state = [0.0, 0.0, 0.0, 0.0]          # h, theta, h_dot, theta_dot (H&P)
        self.loads = (0.0, 0.0)                     # C_N, C_M held over the next step
        self._load_stamp_ns = None
        self._load_receive_ns = None                # monotonic receipt of the last loads
        self._names = None
        self._indices = None
        self._perturb_requested = False
        self.stopped = False
        self.counts = {'ticks': 0, 'missed': 0, 'loads_received': 0, 'loads_rejected': 0,
                       'perturbations': 0}
        self._lateness = Histogram()
        self._loop_latency = Histogram()
        self.limited_log = RateLimitedLog(self.get_logger())
        self._ticker = Ticker(
            self, self._tick, self.config.period_ns,
            use_thread=self.parameters.value('tick_source') == 'thread',
            name='section_ticks', wake_early_ns=lambda: self.config.wake_early_us * 1000,
            max_catch_up_s=self.config.max_catch_up)

    def _discretize(self):
        phi, gamma = structure_step(self.config.section, self.config.speed, self.config.rate_hz)
        self._phi, self._gamma = phi.tolist(), gamma.tolist()

    def start(self, qos):
        """Create topics, the service and the tick source with ``qos``; start ticking."""
        self.create_subscription(JointState, AIRLOADS_TOPIC, self._on_airloads, qos)
        self._joint_pub = self.create_publisher(JointState, JOINT_STATES_TOPIC, qos)
        self._mach_pub = self.create_publisher(Float64, MACH_TOPIC, qos)
        # A burst of calls is answered, not dropped past rclpy's default depth of 10.
        self.create_service(Trigger, PERTURB_SERVICE, self._on_perturb, qos_profile=QoSProfile(
            depth=SERVICE_QUEUE, reliability=ReliabilityPolicy.RELIABLE))
        self._diagnostics_pub = self.create_publisher(DiagnosticArray, DIAGNOSTICS_TOPIC, 10)
        self._reported = dict(self.counts)
        self.create_timer(self.parameters.value('diagnostics_period'),
                          self._publish_diagnostics)
        self._message = JointState(name=list(JOINTS))
        self._mach = Float64()
        self._ticker.start()
        self.get_logger().info(
            f'section at V = {self.config.speed:g} m/s (M = {self.config.mach:.4f}), '
            f'{self.config.rate_hz:g} Hz')

    # --- inputs, parameters, service ------------------------------------------------

    def _on_airloads(self, message):
        if message.name is not self._names:
            self._names = message.name
            try:
                self._indices = tuple(list(message.name).index(n) for n in LOAD_NAMES)
            except ValueError:
                self._indices = None
        error = None
        if self._indices is None:
            error = f'airloads names {list(message.name)} lack one of {LOAD_NAMES}'
        elif len(message.position) != len(message.name):
            error = (f'airloads has {len(message.position)} positions for '
                     f'{len(message.name)} names')
        else:
            loads = tuple(message.position[i] for i in self._indices)
            if not all(math.isfinite(value) for value in loads):
                error = f'airloads cn, cm = {loads}: not finite'
        if error:
            self.counts['loads_rejected'] += 1
            self.limited_log.warn('loads_rejected',
                                  f'rejected {error}; holding the last valid loads')
            return
        self.loads = loads
        self.counts['loads_received'] += 1
        self._load_receive_ns = time.monotonic_ns()
        stamp = stamp_ns(message.header.stamp)
        self._load_stamp_ns = stamp
        self._loop_latency.add(self.get_clock().now().nanoseconds - stamp)

    def _apply_parameters(self, config):
        self._pending_config = config

    def _on_perturb(self, request, response):
        self._perturb_requested = True
        response.success = True
        response.message = ('adding [h, theta, h_dot, theta_dot] = '
                            f'{list(self.config.perturbation)} at the next tick'
                            + (' (restarting from rest)' if self.stopped else ''))
        return response

    # --- ticking ----------------------------------------------------------------------

    def _take_pending(self):
        config, self._pending_config = self._pending_config, None
        changed_rate = config.rate_hz != self.config.rate_hz
        self.config = config
        self._ticker.max_catch_up_ns = round(config.max_catch_up * 1e9)
        self._discretize()
        return config.period_ns if changed_rate else None

    def _tick(self, periods, lateness_ns, tick_ns):
        """Advance ``periods`` exact steps with the held loads; publish; return a new period."""
        new_period = self._take_pending() if self._pending_config is not None else None
        self.counts['ticks'] += 1
        self.counts['missed'] += periods - 1
        self._lateness.add(lateness_ns)
        if not self.stopped:
            x, (cn, cm), phi, gamma = self.state, self.loads, self._phi, self._gamma
            for _ in range(periods):
                x = [row[0] * x[0] + row[1] * x[1] + row[2] * x[2] + row[3] * x[3]
                     + g[0] * cn + g[1] * cm for row, g in zip(phi, gamma)]
            self.state = x
        if self._perturb_requested:
            self._perturb_requested = False
            self.counts['perturbations'] += 1
            if self.stopped:
                self.state, self.stopped = [0.0, 0.0, 0.0, 0.0], False
            self.state = [x + dx for x, dx in zip(self.state, self.config.perturbation)]
        if not self.stopped and abs(self.state[1]) > self.config.pitch_limit:
            self.stopped = True
            self.limited_log.error('pitch_limit', lambda: (
                f'|pitch| = {abs(self.state[1]):.4f} rad exceeds pitch_limit = '
                f'{self.config.pitch_limit} rad: section stopped; ~/perturb restarts it'))
        h, theta, h_dot, theta_dot = self.state
        message = self._message
        set_stamp(message.header.stamp, tick_ns)
        message.position = [theta, -h]
        message.velocity = [theta_dot, -h_dot]
        self._joint_pub.publish(message)
        self._mach.data = self.config.mach
        self._mach_pub.publish(self._mach)
        return new_period

    # --- summary and shutdown ---------------------------------------------------------

    def timing_summary(self):
        """Whole-run figures: ticks, missed ticks, lateness and loop latency [us].

        Loop latency: a joint state's stamp to the receipt of the loads stamped
        with it (airloads_node stamps its loads with the input instant).
        """
        return {
            'ticks': self.counts['ticks'], 'missed_ticks': self.counts['missed'],
            'loads_received': self.counts['loads_received'],
            'loads_rejected': self.counts['loads_rejected'],
            'lateness_p50_us': self._lateness.percentile_us(50),
            'lateness_p99_us': self._lateness.percentile_us(99),
            'loop_latency_p50_us': self._loop_latency.percentile_us(50),
            'loop_latency_p99_us': self._loop_latency.percentile_us(99),
        }

    def _publish_diagnostics(self):
        """Publish the whole-run timing and what changed since the last report."""
        window = {key: value - self._reported[key] for key, value in self.counts.items()}
        self._reported = dict(self.counts)
        level, problems = section_assessment(
            window, self.stopped, self._loads_age_s(), self.loads,
            [jump.text() for jump in self._ticker.take_jumps()])
        if level == DiagnosticStatus.ERROR and self._load_receive_ns is not None and (
                not window['loads_received']):
            self.limited_log.error('no_airloads', problems[-1])
        status = DiagnosticStatus(name=f'{self.get_fully_qualified_name()}: section',
                                  hardware_id='airfoil_ros', level=level,
                                  message='; '.join(problems) or 'ok')
        values = dict(self.timing_summary(), speed=self.config.speed, mach=self.config.mach,
                      pitch=self.state[1], plunge_joint=-self.state[0],
                      clock_jumps_total=self._ticker.jump_count,
                      instants_skipped_total=self._ticker.skipped_total)
        status.values = [KeyValue(key=key, value=str(value)) for key, value in values.items()]
        array = DiagnosticArray(status=[status])
        array.header.stamp = self.get_clock().now().to_msg()
        self._diagnostics_pub.publish(array)

    def _loads_age_s(self):
        """Seconds since the last valid loads arrived (None: never)."""
        if self._load_receive_ns is None:
            return None
        return (time.monotonic_ns() - self._load_receive_ns) * 1e-9

    def destroy_node(self):
        """Stop ticking, report the whole-run timing, then destroy the node."""
        self._ticker.stop()
        say_at_shutdown(self, summary_line(self.timing_summary()), self.limited_log)
        return super().destroy_node()


def section_assessment(window, stopped, loads_age_s, loads, clock_jumps=()):
    """Level and reasons of a section_node report.

    WARN while no loads ever arrived (the section moves free: C_N = C_M = 0),
    loads were rejected or ticks missed; ERROR when the section is stopped at
    ``pitch_limit``, the clock jumped beyond ``max_catch_up``, or loads arrived
    before and none in this window (the sender stopped: the section steps on
    the last loads held).

    Parameters
    ----------
    window : dict
        Counts since the previous report (``loads_received``, ``loads_rejected``,
        ``missed``).
    stopped : bool
    loads_age_s : float or None
        Seconds since the last valid loads (None: never).
    loads : (float, float)
        The C_N, C_M held.
    clock_jumps : sequence of str

    Returns
    -------
    (int, list of str)
    """
    level, problems = DiagnosticStatus.OK, []

    def note(at, text):
        nonlocal level
        level = max(level, at)
        problems.append(text)

    if window['loads_rejected']:
        note(DiagnosticStatus.WARN, f"{window['loads_rejected']} airloads rejected")
    if window['missed']:
        note(DiagnosticStatus.WARN, f"{window['missed']} ticks missed")
    if stopped:
        note(DiagnosticStatus.ERROR, 'stopped at pitch_limit: ~/perturb restarts from rest')
    for text in clock_jumps:
        note(DiagnosticStatus.ERROR, text)
    if loads_age_s is None:
        note(DiagnosticStatus.WARN, 'no airloads received yet: the section moves free '
                                    '(C_N = C_M = 0)')
    elif not window['loads_received']:
        note(DiagnosticStatus.ERROR, f'no airloads for {loads_age_s:.1f} s: the section steps '
                                     f'on the last loads held (C_N = {loads[0]:.4g}, C_M = '
                                     f'{loads[1]:.4g}); is airloads_node running?')
    return level, problems


def _spin(node, stop):
    qos = build_qos(node.get_parameter('qos').value, node.get_parameter('qos_depth').value)
    executor = SingleThreadedExecutor()
    node.start(qos)
    executor.add_node(node)
    spin_until_stopped(executor, stop=stop)


def main(args=None):
    """Entry point of ``section_node``."""
    return run_node('section_node', SectionNode, _spin, args)


if __name__ == '__main__':
    sys.exit(main())
