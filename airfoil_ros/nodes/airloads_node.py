# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""ROS 2 node streaming the unsteady airloads of a 2-D airfoil at a fixed rate.

Thin glue around ``airfoil_ros.stepping.Stepper`` (the tick ``replay`` runs too:
the model, or with ``stall_table`` the stall model, the stamped inputs' alignment,
extrapolation and corrections): each tick hands the Stepper its configuration
change, reset and latest inputs, publishes the steps it returns, and hands them
to the MCAP logger. Topics (``std_msgs/Float64``, SI units): in
``alpha`` [rad], ``q`` [-], ``mach`` [-]; out ``cn``, ``cm``, ``cc``, ``cd``, the
combined ``airloads`` (``sensor_msgs/JointState``, see ``record.AIRLOADS_FIELDS``)
and, with ``density`` and ``span`` set, ``wrench`` (``geometry_msgs/WrenchStamped``,
see ``model.loads``).
"""

import sys
import threading
import time

from airfoil_ros.bag.record import (
    airloads_serializer, float64_serializer, log_topics, run_metadata, wrench_message,
)
from airfoil_ros.bag.writer import BagWriter
from airfoil_ros.interface import (
    AIRLOADS_FIELDS, AIRLOADS_TOPIC, CLOCK_JUMPS_KEY, INSTANTS_SKIPPED_KEY, LOAD_TOPICS,
    RESET_SERVICE, SERVICE_QUEUE, set_stamp, STALL_FIELDS, TICK_SOURCE_KEY, WRENCH_TOPIC,
)
from airfoil_ros.model.loads import section_wrench
from airfoil_ros.nodes.common import build_executor, build_qos, run_node, spin_until_stopped
from airfoil_ros.nodes.diagnostics import NodeDiagnostics
from airfoil_ros.nodes.input_subscriptions import InputSubscriptions
from airfoil_ros.nodes.parameter_spec import ParameterTable
from airfoil_ros.nodes.parameters import node_config, PARAMETERS
from airfoil_ros.nodes.rate_limited_log import RateLimitedLog
from airfoil_ros.nodes.ticker import Ticker
from airfoil_ros.nodes.wing_outputs import WingOutputs
from airfoil_ros.stepping import Stepper
from airfoil_ros.timing import Histogram
from airfoil_ros.wing import check_layout
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import WrenchStamped
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64
from std_srvs.srv import Trigger

# ~/reset requests a burst may queue before the oldest are dropped.
RESET_QUEUE = SERVICE_QUEUE


class AirloadsNode(Node):
    """Fixed-rate Leishman-Nguyen airloads from alpha, q and Mach topics."""

    def __init__(self, **kwargs):
        super().__init__('airloads_node', **kwargs)
        self._started = None                # the start-up config, once declared
        self.parameters = ParameterTable(self, PARAMETERS, self._validate)
        self.config = self._started = self.parameters.config
        self.parameters.on_change(self._apply_parameters)
        # The tick itself (model, input alignment, corrections): the code replay runs.
        self.stepper = Stepper(self.config.run, lock=threading.Lock())
        stall = self.config.stall is not None   # stall_table is fixed at start-up
        self._fields = AIRLOADS_FIELDS + (STALL_FIELDS if stall else ())
        self._pending_config = None
        self._reset_requested = False
        self._jumped = False
        self._counts = {'ticks': 0, 'missed': 0, 'late_events': 0, 'published': 0,
                        'alpha_beyond_attached': 0, 'step_errors': 0, 'states_restored': 0,
                        'tick_failures': 0}
        self.last_step_error = None
        self._lateness_total = Histogram()
        self._lateness_window, self._lateness_spare = Histogram(), Histogram()
        self._latency_total = Histogram()
        self._work_total = Histogram()      # a tick's step, messages and log hand-over
        self._last_tick_ns = 0
        self._log = None
        self._wing = None
        self._inputs = None
        # Every warning or error of the tick and input paths goes through this limit.
        self.limited_log = RateLimitedLog(self.get_logger())
        self._ticker = Ticker(
            self, self._tick, self.config.period_ns,
            use_thread=self.parameters.value('tick_source') == 'thread',
            name='airloads_ticks', wake_early_ns=lambda: self.config.wake_early_us * 1000,
            max_catch_up_s=self.config.max_catch_up,
            realtime_priority=self.parameters.value('realtime_priority'),
            on_jump=self._on_clock_jump)
        # The ticks' clock, on which input receive times are taken.
        self.tick_clock_ns = self._ticker.clock_ns

    @property
    def _model(self):
        """Return the model the Stepper steps (Model or StallModel)."""
        return self.stepper.model

    # --- set-up -----------------------------------------------------------------------

    def parameter_values(self):
        """Every parameter's current value, by name."""
        return self.parameters.values()

    def start(self, qos, output_qos=None):
        """Create topics, services and the tick source; start ticking.

        ``qos`` is that of the inputs, ``output_qos`` that of the loads (default: ``qos``).
        """
        output_qos = qos if output_qos is None else output_qos
        self._inputs = InputSubscriptions(self, qos, polled=self._ticker.use_thread)
        self._airloads_pub = self.create_publisher(JointState, AIRLOADS_TOPIC, output_qos)
        self._load_pubs = [self.create_publisher(Float64, name, output_qos)
                           for name in LOAD_TOPICS]
        self._wrench_pub = self.create_publisher(WrenchStamped, WRENCH_TOPIC, output_qos)
        self._wrench = wrench_message()
        self.diagnostics = NodeDiagnostics(self, self.parameters.value('diagnostics_period'),
                                           self.parameters.value('hardware_id'))
        self._diagnostics_pub = self.diagnostics.publisher
        self.create_service(Trigger, RESET_SERVICE, self._on_reset, qos_profile=QoSProfile(
            depth=RESET_QUEUE, reliability=ReliabilityPolicy.RELIABLE))
        # The loads go out as CDR bytes, patched into templates (as the log holds them).
        self._airloads_cdr = airloads_serializer(self._fields)
        self._scalar_cdr = float64_serializer()
        self.airloads_topic = self._airloads_pub.topic_name
        if self.config.wing is not None:
            self._wing = WingOutputs(self, self._fields, output_qos, self._wrench_pub)
        self._open_log(output_qos)
        self._ticker.start()
        sim_time = self.get_parameter('use_sim_time').value
        wing = self.config.wing
        self.get_logger().info(
            (f'{wing.count} sections ({self._wing.message_bytes} bytes an airloads '
             'message), ' if wing is not None else '') +
            f'stepping at {self.config.rate_hz:g} Hz '
            f"({'ROS timer' if self._ticker.source == 'timer' else 'tick thread'}"
            f"{', sim time' if sim_time else ''}); waiting for inputs")

    def _open_log(self, qos):
        path = self.get_parameter('mcap_path').value
        if not path:
            return
        topics = log_topics(self._inputs.types, self._airloads_pub.topic_name, qos,
                            self._wrench_pub.topic_name, self._fields)
        topics[self._diagnostics_pub.topic_name] = (DiagnosticArray, QoSProfile(depth=10),
                                                    None)
        if self._wing is not None:
            self._wing.add_log_topics(topics, self._airloads_pub.topic_name, qos)
        self._log = BagWriter(path, topics, self.get_parameter('log_queue').value,
                              self.get_parameter('log_flush_period').value)
        self._log_airloads_topic = self._airloads_pub.topic_name
        error = self._log.open()
        if error:
            self.get_logger().error(f'MCAP logging off: {error}; streaming continues')
            return
        self._inputs.log_to(self._log)
        if self._wing is not None:
            self._wing.log_to(self._log)
        self._log_configuration(None)
        if self._log.notice:                  # the asked-for name was taken: say so loudly
            self.get_logger().warn(self._log.notice)
        self.get_logger().info(f'logging to {self._log.file_path}')

    def _log_configuration(self, tick_ns):
        """Record what a replay needs: model parameters, rate, initial condition."""
        self._log.put_metadata('airfoil_ros', run_metadata(
            self.config.airfoil, self.config.rate_hz, self.config.initial,
            self.config.q_source, self.parameters.values(), tick_ns or 0, self.config.stall,
            self.config.inputs, self.config.wing))

    # --- parameters -------------------------------------------------------------------

    def _validate(self, values):
        """``parameters.node_config``; after start-up the wing's names stay as they were."""
        config = node_config(values)
        if self._started is not None:
            check_layout(self._started.wing, config.wing)
        return config

    def _apply_parameters(self, config):
        # Runs in the executor; the tick source picks the new configuration up at
        # its next tick.
        self._pending_config = config

    def _on_reset(self, request, response):
        self._reset_requested = True
        response.success = True
        response.message = f'model returns to its {self.config.initial} initial condition'
        return response

    def _take_pending(self, tick_ns):
        # The new configuration applies at this tick (the Stepper rebuilds the model),
        # but this tick's step still spans the periods of the old rate that elapsed;
        # the new period from the next tick on (the log's from_tick_ns is this tick).
        config, self._pending_config = self._pending_config, None
        self.config = config
        self._ticker.max_catch_up_ns = round(config.max_catch_up * 1e9)
        if self._log is not None:
            self._log_configuration(tick_ns)
        return config

    # --- ticking ----------------------------------------------------------------------

    def prioritize_executor_thread(self):
        """With ``realtime_priority`` P, run the calling (executor) thread at FIFO P - 1."""
        self._ticker.prioritize_caller()

    def _on_clock_jump(self, jump):
        """Hold the state over a jump beyond ``max_catch_up``: the next step is one period.

        The inputs forget their last instant and derivative, so that the step
        after the jump spans one period from the held state; the log records the
        jump (``airfoil_ros.clock_jump``) for replay.
        """
        self._inputs.reset()
        self._jumped = True             # taken by the Stepper at the next tick
        aligned = self.stepper.aligned
        if aligned is not None and jump.to_ns < jump.from_ns:
            with self.stepper.lock:     # back in time: the samples and waits are of the future
                aligned.samples.restart_next = True
                aligned.pending.clear()
        if self._log is not None:
            self._log.put_metadata('airfoil_ros.clock_jump', {
                'from_ns': str(jump.from_ns), 'tick_ns': str(jump.to_ns),
                'skipped': str(jump.skipped)})

    def _tick(self, periods, lateness_ns, tick_ns):
        """Advance the model ``periods`` periods and publish; return a new period or None."""
        started = time.monotonic_ns()
        rate_hz = self.config.rate_hz
        config = self._take_pending(tick_ns) if self._pending_config is not None else None
        self._step_and_publish(periods, lateness_ns, tick_ns, config)
        self._work_total.add(time.monotonic_ns() - started)
        if config is not None and config.rate_hz != rate_hz:
            return config.period_ns
        return None

    def _step_and_publish(self, periods, lateness_ns, tick_ns, config):
        counts = self._counts
        counts['ticks'] += 1
        if periods > 1:
            counts['missed'] += periods - 1
            counts['late_events'] += 1
        self._lateness_total.add(lateness_ns)
        self._lateness_window.add(lateness_ns)
        reset, self._reset_requested = self._reset_requested, False
        if reset:
            self._inputs.reset()
            if self._log is not None:
                self._log.put_metadata('airfoil_ros.reset', {'tick_ns': str(tick_ns)})
        jumped, self._jumped = self._jumped, False
        stepper = self.stepper
        self._inputs.take(tick_ns)
        refused = stepper.counts['step_errors'], stepper.counts['states_restored']
        try:
            steps = stepper.tick(tick_ns, periods, run=None if config is None else config.run,
                                 reset=reset, topic_inputs=self._inputs.tick_inputs(periods),
                                 jumped=jumped)
        except Exception as error:  # noqa: B902 (a failed tick must not end the ticks)
            self._counts['tick_failures'] += 1
            text = f'{type(error).__name__}: {error}'
            self.limited_log.error('tick_failed', lambda: (
                f'tick at {tick_ns} ns failed ({text}): nothing stepped, ticking on'))
            return
        self._note_refused_steps(*refused)
        for step in steps:
            self._publish_step(step, tick_ns)
        if not steps:
            return
        if self._log is not None:
            self._log.kick()
        done = time.monotonic_ns()
        input_receive = self._inputs.newest_receive_ns()
        if input_receive > self._last_tick_ns:
            self._latency_total.add(done - input_receive)
        self._last_tick_ns = done

    def _note_refused_steps(self, step_errors, states_restored):
        """Count and report (rate limited) the steps the Stepper refused this tick."""
        stepper, counts = self.stepper, self._counts
        self.last_step_error = stepper.last_step_error
        counts['step_errors'] = stepper.counts['step_errors']
        counts['states_restored'] = stepper.counts['states_restored']
        if counts['step_errors'] > step_errors:
            self.limited_log.error('step_rejected', stepper.last_step_error)
        if counts['states_restored'] > states_restored:
            self.limited_log.error('state_restored', 'non-finite model state: restored the '
                                   'last good state, nothing published for that step')

    def _publish_step(self, step, tick_ns):
        """Log one step of the Stepper and publish its loads."""
        if self._wing is not None:
            self._publish_wing_step(step, tick_ns)
            return
        counts = self._counts
        stamp_ns, values = step.instant_ns, step.values
        alpha, mach = values[0], values[2]
        cn, cm, cc, cd = values[3:7]
        stall = self.config.stall
        if stall is None and abs(alpha) > self.config.alpha_attached_max:
            counts['alpha_beyond_attached'] += 1
            self.limited_log.warn('alpha_beyond_attached', lambda: (
                f'|alpha| = {abs(alpha):.4f} rad exceeds alpha_attached_max = '
                f'{self.config.alpha_attached_max:.4f} rad: attached-flow model, no stall'))
        if stall is not None:
            if not stall.table.covers(alpha):
                counts['alpha_beyond_attached'] += 1
                low, high = stall.table.alpha_range
                self.limited_log.warn('alpha_beyond_table', lambda: (
                    f'alpha = {alpha:.4f} rad is beyond the table [{low:.4f}, {high:.4f}] rad: '
                    'its end values are held'))
        data = self._airloads_cdr(values, stamp_ns)
        if self._log is not None:             # every step is logged, published or not
            self._log.put(self._log_airloads_topic, tick_ns, data)
        if self._inputs.stale and self.config.stale_policy == 'stop':
            return
        self._airloads_pub.publish(data)
        if self.config.publish_separate:
            scalar = self._scalar_cdr
            for publisher, value in zip(self._load_pubs, (cn, cm, cc, cd)):
                publisher.publish(scalar((value,)))
        if self.config.wrench:
            self._publish_wrench(stamp_ns, section_wrench(
                cn, cc, cm, mach, self.config.airfoil.speed_of_sound, self.config.density,
                self.config.airfoil.chord, self.config.span))
        counts['published'] += 1

    def _publish_wing_step(self, step, tick_ns):
        """Log one step of every section and publish it (``nodes.wing_outputs``)."""
        wing, config = self._wing, self.config
        warning = wing.alpha_warning(step.values[0])
        if warning is not None:
            self._counts['alpha_beyond_attached'] += 1
            self.limited_log.warn(*warning)
        data = wing.airloads(step)
        if self._log is not None:             # every step is logged, published or not
            self._log.put(self._log_airloads_topic, tick_ns, data)
        if self._inputs.stale and config.stale_policy == 'stop':
            return
        self._airloads_pub.publish(data)
        if config.wrench:
            wing.publish_wrench(step)
        self._counts['published'] += 1

    def _publish_wrench(self, stamp_ns, wrench):
        message = self._wrench
        set_stamp(message.header.stamp, stamp_ns)
        force, torque = message.wrench.force, message.wrench.torque
        force.x, force.y, force.z, torque.x, torque.y, torque.z = wrench
        self._wrench_pub.publish(message)
        if self._log is not None:
            self._log.put(self._wrench_pub.topic_name, stamp_ns, (stamp_ns, wrench))

    # --- diagnostics and shutdown -----------------------------------------------------

    def timing_summary(self):
        """Whole-run figures: ticks, missed, lateness and input-to-output latency [us]."""
        total, latency = self._lateness_total, self._latency_total
        return {
            'ticks': self._counts['ticks'], 'missed_ticks': self._counts['missed'],
            'miss_events': self._counts['late_events'],
            'published': self._counts['published'],
            CLOCK_JUMPS_KEY: self._ticker.jump_count,
            INSTANTS_SKIPPED_KEY: self._ticker.skipped_total,
            'lateness_p50_us': total.percentile_us(50),
            'lateness_p99_us': total.percentile_us(99),
            'lateness_max_us': total.max_ns / 1000,
            'latency_p50_us': latency.percentile_us(50),
            'latency_p99_us': latency.percentile_us(99),
            'tick_work_p50_us': self._work_total.percentile_us(50),
            'tick_work_p99_us': self._work_total.percentile_us(99),
        }

    def diagnostic_values(self):
        """Collect the key/values of the diagnostics status (counters, timing, inputs, logger)."""
        window, self._lateness_window = self._lateness_window, self._lateness_spare
        values = {
            'rate_hz_target': self.config.rate_hz,
            'tick_lateness_p50_us': window.percentile_us(50),
            'tick_lateness_p99_us': window.percentile_us(99),
            'tick_lateness_max_us': window.max_ns / 1000,
            TICK_SOURCE_KEY: self._ticker.source,
            'realtime': '; '.join(self._ticker.notes) or 'n/a',
            'mach_range': '{:g} .. {:g}'.format(*self.config.airfoil.mach_range),
            'alpha_beyond_attached_ticks': self._counts['alpha_beyond_attached'],
            'step_errors': self._counts['step_errors'],
            'states_restored': self._counts['states_restored'],
            'tick_failures': self._counts['tick_failures'],
            'logger': self._log.status() if self._log else 'off',
        }
        if self._wing is not None:
            values['sections'] = self.config.wing.count
            values['airloads_bytes'] = self._wing.message_bytes
        if self.config.stall is not None:      # the count is of alpha beyond the table
            values['alpha_beyond_table_ticks'] = values.pop('alpha_beyond_attached_ticks')
            values['stall_onsets'] = self._model.onsets
        values.update({f'{key}_total': value for key, value in self.timing_summary().items()})
        values.update(self._inputs.diagnostics(time.monotonic_ns())[0])
        window.clear()
        self._lateness_spare = window
        return values

    def destroy_node(self):
        """Stop ticking, report the whole-run timing, then destroy the node."""
        self._ticker.stop()
        if self._inputs is not None:
            self._inputs.destroy()
        if self._log is not None:
            self._log.close()
        text = 'run summary: ' + ', '.join(
            f'{key} {value:.0f}' if isinstance(value, float) else f'{key} {value}'
            for key, value in self.timing_summary().items())
        if self.context.ok():
            self.limited_log.flush()
            self.get_logger().info(text)
        else:                              # after SIGINT/SIGTERM /rosout is gone
            self.limited_log.flush(lambda level, line: print(
                f'[{level.upper()}] [{self.get_name()}]: {line}', file=sys.stderr))
            print(f'[INFO] [{self.get_name()}]: {text}', file=sys.stderr)
        return super().destroy_node()


def _spin(node, stop):
    input_qos = build_qos(node.get_parameter('input_reliability').value,
                          node.get_parameter('qos_depth').value)
    output_qos = build_qos(node.get_parameter('output_reliability').value,
                           node.get_parameter('qos_depth').value)
    executor = build_executor(node.get_parameter('executor').value)
    node.start(input_qos, output_qos)
    executor.add_node(node)
    node.prioritize_executor_thread()
    spin_until_stopped(executor, stop=stop)


def main(args=None):
    """Entry point of ``airloads_node`` (exit code 2 and one line on a start-up error)."""
    return run_node('airloads_node', AirloadsNode, _spin, args)


if __name__ == '__main__':
    sys.exit(main())
