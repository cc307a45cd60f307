# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The airloads node's /diagnostics: one status per instance, its level and its reasons.

``assess`` is the rule (pure: a ``Window`` of what happened since the last
report in, a level and the reasons out); ``NodeDiagnostics`` collects the window
from the node, publishes it on ``/diagnostics`` (and into the MCAP log) and
watches the clock with a steady timer, because under sim time the node's own
timers stop with ``/clock``.
"""

from dataclasses import dataclass, field
import time
from typing import Dict, Optional, Tuple

from airfoil_ros.interface import (
    DIAGNOSTICS_TOPIC, HARDWARE_ID_KEY, JOINT_STATES_TOPIC, RATE_ACHIEVED_KEY,
    STAMPED_INPUTS_TOPIC,
)
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.clock import Clock, ClockType

OK, WARN, ERROR = DiagnosticStatus.OK, DiagnosticStatus.WARN, DiagnosticStatus.ERROR
# Inputs whose silence means the sender stopped (a rig's stream, not a value held on purpose).
SAMPLE_STREAMS = (STAMPED_INPUTS_TOPIC, JOINT_STATES_TOPIC)


@dataclass
class Window:
    """What happened since the previous report (counts are differences)."""

    missing: Tuple[str, ...] = ()
    rejected: Dict[str, int] = field(default_factory=dict)
    underruns: int = 0
    stale: Tuple[str, ...] = ()
    stale_policy: str = 'hold'
    log_dropped: int = 0
    log_error: Optional[str] = None
    rate_target: float = 0.0
    rate_achieved: Optional[float] = None      # None: not judged (sim time)
    rate_margin: float = 0.05
    ticks: int = 0
    published: int = 0
    step_error: Optional[str] = None           # why the last step was refused (if it was)
    states_restored: int = 0
    clock_problem: Optional[str] = None
    duplicates: int = 0
    future_stamps: int = 0
    clock_jumps: Tuple[str, ...] = ()          # texts of the jumps beyond max_catch_up
    stopped_streams: Tuple[str, ...] = ()      # stale sample streams (stamped modes)
    input_timeout: float = 0.5
    underrun_policy: str = 'hold'
    pending: int = 0                           # wait: instants waiting for their samples
    beyond_limit: int = 0                      # extrapolate: instants held past the limit
    no_input_ms: float = 0.0                   # the furthest past the newest sample, since start
    tick_failures: int = 0                     # ticks that raised: nothing stepped at them
    latency_warning: Optional[str] = None      # more than 1 % of samples later than the delay
    clock_steps: int = 0                       # sender clock steps (the ring restarted)


def assess(window):
    """Level and reasons of one report.

    WARN while inputs are missing, rejected, underrun (``hold``, ``wait``; with
    ``extrapolate`` only instants held past ``extrapolation_limit``), later than
    ``input_delay`` for more than 1 % of the samples, after a sender clock step or
    stale, while the logger
    drops messages, while the achieved rate is below ``rate_target * (1 -
    rate_margin)`` and while another node has the same name. ERROR when the
    logger failed, a tick failed, a model state was restored, the clock jumped beyond
    ``max_catch_up``, the sample stream of a stamped mode stopped (its sender),
    or nothing is published although the node should publish (it ticked, every
    input had arrived, ``stale_policy`` is not stopping it), with the reason.

    Returns
    -------
    (int, list of str)
        DiagnosticStatus level and the reasons (empty: ok).
    """
    level, reasons = OK, []

    def note(at, reason):
        nonlocal level
        level = max(level, at)
        reasons.append(reason)

    for name, count in window.rejected.items():
        if count:
            note(WARN, f'{count} {name} rejected')
    if window.missing:
        note(WARN, f"waiting for inputs: {', '.join(window.missing)}")
    if window.underruns and window.underrun_policy != 'extrapolate':
        note(WARN, f'{window.underruns} input underruns')
    if window.beyond_limit:
        note(WARN, f'{window.beyond_limit} instants further than extrapolation_limit past the '
                   f'newest sample, inputs held (up to {window.no_input_ms:.0f} ms past it since '
                   'start)')
    if window.latency_warning:
        note(WARN, window.latency_warning)
    if window.clock_steps:
        note(WARN, f'{window.clock_steps} sender clock steps: stamps not later than the '
                   'previous sample but on the node clock; the sample ring restarted')
    if window.future_stamps:
        note(WARN, f'{window.future_stamps} samples stamped beyond clock_tolerance in the '
                   'future: clocks out of sync')
    if window.stale:
        note(WARN, f"stale: {', '.join(window.stale)} ({window.stale_policy})")
    if window.log_dropped:
        note(WARN, f'logger dropped {window.log_dropped} messages')
    if window.rate_achieved is not None and window.ticks and (
            window.rate_achieved < window.rate_target * (1.0 - window.rate_margin)):
        note(WARN, f'rate {window.rate_achieved:.1f} Hz below target '
                   f'{window.rate_target:g} Hz by more than {window.rate_margin:.0%}')
    if window.duplicates:
        note(WARN, f'{window.duplicates} other node(s) with this fully qualified name')
    if window.log_error:
        note(ERROR, f'logging failed: {window.log_error}')
    if window.tick_failures:
        note(ERROR, f'{window.tick_failures} ticks failed: nothing stepped at them (the ROS '
                    'log names the error)')
    if window.states_restored:
        note(ERROR, f'model state became non-finite {window.states_restored} times: '
                    'restored the last good state, nothing published for those ticks')
    if window.clock_problem:
        note(ERROR, window.clock_problem)
    if window.step_error:
        note(ERROR, f'no output: {window.step_error}')
    for text in window.clock_jumps:
        note(ERROR, text)
    if window.stopped_streams:
        note(ERROR, f"sender stopped: no {', '.join(window.stopped_streams)} sample for more "
                    f'than input_timeout = {window.input_timeout:g} s')
    stopped_by_policy = window.stale and window.stale_policy == 'stop'
    if (window.ticks and not window.published and not window.missing
            and not window.step_error and not stopped_by_policy):
        note(ERROR, f'no output for {window.ticks} ticks: {_silence_reason(window)}')
    return level, reasons


def _silence_reason(window):
    """Why a node that ticked published nothing (every cause that applies)."""
    causes = []
    if window.underrun_policy == 'wait' and (window.pending or window.underruns):
        causes.append(f'underrun_policy wait: {window.pending} instants wait for samples as '
                      'new as t - input_delay')
    if window.stopped_streams:
        causes.append('its inputs stopped')
    if window.tick_failures:
        causes.append('its ticks failed')
    if window.states_restored:
        causes.append('every step gave a non-finite state')
    return ', '.join(causes) or 'no step was taken'


class NodeDiagnostics:
    """Publish an AirloadsNode's status on /diagnostics every ``period`` seconds.

    The status name and the default ``hardware_id`` are the node's fully
    qualified name, so that instances in different namespaces can be told apart.
    """

    def __init__(self, node, period, hardware_id=''):
        self.node = node
        self.name = node.get_fully_qualified_name()
        self.hardware_id = hardware_id or self.name
        self.publisher = node.create_publisher(DiagnosticArray, DIAGNOSTICS_TOPIC, 10)
        self._period = period
        self._previous = self._counters()
        self._window_start = (time.monotonic_ns(), 0)
        self._last_report = time.monotonic()
        self._clock_seen = (None, time.monotonic())    # (ROS time, when it was read)
        self._duplicate_logged = False
        self._log_error_logged = False
        node.create_timer(period, self.publish)
        # Under sim time the timer above stops with /clock: a steady one reports that.
        node.create_timer(period, self._watch_clock,
                          clock=Clock(clock_type=ClockType.STEADY_TIME))

    def _counters(self):
        node = self.node
        counts = dict(node._counts)
        inputs = node._inputs
        for name, latch in inputs.latches.items():
            counts[f'{name}_rejected'] = latch.rejected
        aligned = inputs.aligned
        counts['underruns'] = aligned.underruns if aligned is not None else 0
        counts['clock_steps'] = aligned.samples.clock_steps if aligned is not None else 0
        counts['beyond_limit'] = node.stepper.counts['extrapolated_held']
        counts['future_stamps'] = inputs.clock_rejected
        counts['log_dropped'] = node._log.dropped if node._log is not None else 0
        return counts

    def _clock_problem(self):
        node = self.node
        if not node.get_parameter('use_sim_time').value:
            return None
        now_ros = node.get_clock().now().nanoseconds
        seen, since = self._clock_seen
        if now_ros == 0:
            return 'no /clock: use_sim_time is true and no /clock message has arrived'
        if now_ros != seen:
            self._clock_seen = (now_ros, time.monotonic())
            return None
        stalled = time.monotonic() - since
        if stalled > 2 * self._period:
            return f'no /clock for {stalled:.1f} s: sim time stands still'
        return None

    def _watch_clock(self):
        if time.monotonic() - self._last_report > 1.5 * self._period:
            self.publish()

    def window(self):
        """Collect the Window since the previous report (and start the next one)."""
        node, config = self.node, self.node.config
        counts = self._counters()
        delta = {key: counts[key] - self._previous.get(key, 0) for key in counts}
        self._previous = counts
        now = time.monotonic_ns()
        start_ns, start_ticks = self._window_start
        self._window_start = (now, counts['ticks'])
        achieved = (counts['ticks'] - start_ticks) / max(now - start_ns, 1) * 1e9
        inputs = node._inputs
        latches = inputs.latches
        needed = [name for name in latches if name != 'q' or config.q_source == 'topic']
        log = node._log
        aligned = inputs.aligned
        stale = tuple(sorted(inputs.stale))
        if inputs.latency is not None:
            inputs.latency.figures()            # closes the latency window
        return Window(
            missing=tuple(name for name in needed if latches[name].value is None),
            rejected={name: delta[f'{name}_rejected'] for name in latches},
            underruns=delta['underruns'], future_stamps=delta['future_stamps'],
            stale=stale,
            stale_policy=config.stale_policy, log_dropped=delta['log_dropped'],
            log_error=log.status() if log is not None and log.failed() else None,
            rate_target=config.rate_hz,
            rate_achieved=None if node.get_parameter('use_sim_time').value else achieved,
            rate_margin=config.rate_margin, ticks=delta['ticks'],
            published=delta['published'],
            step_error=node.last_step_error,
            states_restored=delta['states_restored'], clock_problem=self._clock_problem(),
            duplicates=self._duplicates(),
            clock_jumps=tuple(jump.text() for jump in node._ticker.take_jumps()),
            stopped_streams=tuple(name for name in stale if name in SAMPLE_STREAMS),
            input_timeout=config.input_timeout,
            underrun_policy=aligned.underrun_policy if aligned is not None else 'hold',
            pending=len(aligned.pending) if aligned is not None else 0,
            beyond_limit=delta['beyond_limit'],
            no_input_ms=node.stepper.extrapolation_max_ns * 1e-6,
            tick_failures=delta['tick_failures'],
            latency_warning=inputs.latency.warning if inputs.latency is not None else None,
            clock_steps=delta['clock_steps'])

    def _duplicates(self):
        node = self.node
        own = (node.get_name(), node.get_namespace())
        others = sum(1 for entry in node.get_node_names_and_namespaces()
                     if tuple(entry) == own) - 1
        if others > 0 and not self._duplicate_logged:
            self._duplicate_logged = True
            node.get_logger().error(
                f'{others} other node(s) named {self.name} are running: their parameters, '
                '~/reset and diagnostics are ambiguous; start this one under another name '
                'or namespace (__node:=..., __ns:=...)')
        return max(others, 0)

    def publish(self):
        """Publish one status (timer callback)."""
        self._last_report = time.monotonic()
        node = self.node
        window = self.window()
        level, reasons = assess(window)
        if window.log_error and not self._log_error_logged:
            self._log_error_logged = True      # the ROS log, not only /diagnostics
            node.get_logger().error(f'MCAP logging failed: {window.log_error}; '
                                    'streaming continues without a log')
        if window.log_dropped:
            node.limited_log.warn('log_dropped', f'MCAP logger dropped {window.log_dropped} '
                                  'messages (queue full: raise log_queue)')
        values = node.diagnostic_values()
        values[RATE_ACHIEVED_KEY] = ('n/a (sim time)' if window.rate_achieved is None
                                     else round(window.rate_achieved, 2))
        values[HARDWARE_ID_KEY] = self.hardware_id
        status = DiagnosticStatus(name=self.name, hardware_id=self.hardware_id, level=level,
                                  message='; '.join(reasons) if reasons else 'ok')
        status.values = [KeyValue(key=key, value=str(value)) for key, value in values.items()]
        array = DiagnosticArray(status=[status])
        stamp = node.get_clock().now()
        array.header.stamp = stamp.to_msg()
        self.publisher.publish(array)
        if node._log is not None:
            node._log.put(self.publisher.topic_name, stamp.nanoseconds, array)
