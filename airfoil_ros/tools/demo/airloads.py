# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""``airfoil-ros demo``: motion_node driving airloads_node, with a live summary.

A launcher in Python (``ros2 launch`` is not available everywhere this runs):
starts both console scripts with the shipped parameter files, prints the loads
twice a second and the node's timing at the end. The inputs travel as a rig
publishes them (``joint_states``, stamped) and the node runs at its defaults: it
evaluates them 2 ms in the past (``input_delay``), interpolating cubically with the
joint velocities (``interpolation hermite``), and steps an instant whose sample is
late on time on inputs predicted up to ``extrapolation_limit`` (10 ms) past the
newest sample (``extrapolation prediction``), re-stepped when the sample arrives
(``underrun_policy extrapolate``). Its loads are the model's while the input
stream's stalls stay within that limit (doc/inputs_and_timing.md). ``--inputs
topics`` uses the three Float64 topics. The demo ends with the live loads against
the offline solution of the commanded motion at the same instants (over every load
and without the instants held beyond the limit), a plot of the last cycles beside
the log, and a verdict: whether the machine kept up. Exit code 1 when something
failed (a node died or a tick failed, the log is unreadable, a foreign publisher).
"""

import math
import os
from pathlib import Path
import subprocess
import sys
import time

from airfoil_ros.bag.columns import read_columns
from airfoil_ros.bag.reader import read_summary
from airfoil_ros.bag.record import AIRLOADS_FIELDS
from airfoil_ros.bag.rosbag2 import BagError
from airfoil_ros.bag.writer import new_log
from airfoil_ros.model import AirfoilParams
from airfoil_ros.nodes.parameters import defaults
from airfoil_ros.tools import fidelity
from airfoil_ros.tools.processes import (
    config_file, demo_domain_id, executable, stop_processes,
)
from diagnostic_msgs.msg import DiagnosticArray
import numpy as np
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from sensor_msgs.msg import JointState


class _Summary(Node):
    def __init__(self, **kwargs):
        super().__init__('airfoil_demo_summary', **kwargs)
        self.latest = None
        self.count = 0
        self.stamps, self.loads = [], []
        self.diagnostics = {}
        # Deep enough for the bursts of loads a late tick publishes.
        self.create_subscription(JointState, 'airloads', self._on_airloads, 1000)
        self.create_subscription(DiagnosticArray, '/diagnostics', self._on_diagnostics, 10)

    def _on_airloads(self, message):
        self.latest = dict(zip(AIRLOADS_FIELDS, message.position))
        self.count += 1
        self.stamps.append(message.header.stamp.sec * 1_000_000_000
                           + message.header.stamp.nanosec)
        self.loads.append(message.position[3:7])

    def _on_diagnostics(self, message):
        for status in message.status:
            if status.name == '/airloads_node':
                self.diagnostics = {kv.key: kv.value for kv in status.values}


# The run is called spoiled by the machine (not a measure of the node's accuracy) when
# more of its due ticks than this were missed, or more of its instants than this lay
# past extrapolation_limit (held): a stalled or overloaded machine, not the model.
SPOILED_MISSED_SHARE = 0.05
SPOILED_HELD_SHARE = 0.001

INPUTS = {                  # the node's defaults otherwise (config/airloads_node.yaml)
    'joint_states': (['-p', 'input_mode:=joint_states'], 'joint_states'),
    'stamped': (['-p', 'input_mode:=stamped'], 'stamped'),
    'topics': (['-p', 'input_mode:=topics'], 'topics'),
}
# The topic the node reads in each mode: one publisher (motion_node) in a demo's domain.
INPUT_TOPICS = {'joint_states': 'joint_states', 'stamped': 'inputs', 'topics': 'alpha'}


def run_demo(duration_s, mcap_path, print_line=print, inputs='joint_states'):
    """Run the demo for ``duration_s`` seconds; return 0 when loads streamed."""
    start_ns = time.time_ns()
    domain_id = demo_domain_id()
    environment = dict(os.environ, ROS_DOMAIN_ID=str(domain_id))
    node_inputs, output = INPUTS[inputs]
    node_args = ['--ros-args', '--params-file', str(config_file('airloads_node.yaml')),
                 *node_inputs]
    if mcap_path:
        node_args += ['-p', f'mcap_path:={mcap_path}']
    node = subprocess.Popen([executable('airloads_node'), *node_args], env=environment)
    # A known time origin (2 s ahead, past start-up) makes the motion a known function
    # of ROS time, for the comparison with the offline solution at the end.
    origin_ns = time.time_ns() + 2_000_000_000
    motion_file = config_file('demo_motion.yaml')
    motion = subprocess.Popen([executable('motion_node'), '--ros-args', '--params-file',
                               str(motion_file), '-p', f'output:={output}',
                               '-p', f'time_origin_ns:={origin_ns}'], env=environment)
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=domain_id)
    summary = _Summary(context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(summary)
    print_line('demo: harmonic pitch 5 deg +- 5 deg (+0.5 deg 3rd harmonic), M = 0.4, '
               f'k = 0.075, model at 1 kHz, inputs {inputs}'
               + (_stamped_settings(defaults()) if inputs != 'topics' else ''))
    print_line(f"{'t [s]':>6s} {'alpha [deg]':>11s} {'C_N':>8s} {'C_M':>8s} {'C_C':>8s} "
               f"{'C_D':>8s} {'msgs':>6s}")
    start = None
    publishers = {}
    give_up = time.monotonic() + 30.0                # discovery and start-up
    next_line = 0.0
    try:
        while start is None or time.monotonic() - start < duration_s:
            executor.spin_once(timeout_sec=0.05)
            now = time.monotonic()
            if start is None:
                if summary.latest is None:
                    if now > give_up:
                        break
                    continue
                start = now
            if now >= next_line:
                next_line = now + 0.5
                loads = summary.latest
                print_line(f'{now - start:6.1f} '
                           f"{math.degrees(loads['alpha']):11.3f} {loads['cn']:8.4f} "
                           f"{loads['cm']:8.4f} {loads['cc']:8.4f} {loads['cd']:8.4f} "
                           f'{summary.count:6d}')
        # Who published on the demo's topics, while its nodes still run: one each.
        publishers = {topic: summary.count_publishers(topic)
                      for topic in ('airloads', INPUT_TOPICS[inputs])}
    except KeyboardInterrupt:
        pass
    finally:
        stopped_ns = time.time_ns()             # inputs end after this: not compared
        stop_processes((node, motion))
        executor.shutdown()
        summary.destroy_node()
        context.try_shutdown()
    values = summary.diagnostics
    if values:
        print_line(_node_line(values))
        if 'input_underruns' in values:
            print_line(_input_line(values))
    if summary.count == 0:
        print('demo: no airloads were received', file=sys.stderr)
        return 1
    foreign = {topic: count for topic, count in publishers.items() if count != 1}
    if foreign:
        print("airfoil-ros demo: the figures are not this run's: "
              + ', '.join(f'{count} publishers on {topic}' for topic, count in foreign.items())
              + f' in ROS domain {domain_id} (expected 1 each: another graph shares the domain; '
              'unset ROS_DOMAIN_ID or choose another)', file=sys.stderr)
        return 1
    log_file, status = None, 0
    if mcap_path:
        try:
            log_file = new_log(mcap_path, start_ns)
        except BagError as error:
            print(f'airfoil-ros demo: the log failed: {error}', file=sys.stderr)
            status = 1
        else:
            written = sum(topic['count'] for topic in read_summary(log_file).values())
            print_line(f'log: {log_file} ({written} messages in the file)')
    _compare_with_offline(summary, fidelity.motion_values(motion_file, output=output,
                                                          time_origin_ns=origin_ns),
                          log_file, print_line, stopped_ns,
                          None if output == 'topics' else '/' + INPUT_TOPICS[inputs])
    if values:
        print_line(_verdict_line(values))
        if _count(values, 'tick_failures'):
            print_line(f"ERROR: {_count(values, 'tick_failures')} ticks of airloads_node "
                       'failed (its ROS log above names the error)')
            status = 1
    return status


def _stamped_settings(values):
    """Return the stamped input path's settings the demo runs with (the node's defaults)."""
    return (f", input_delay {values['input_delay'] * 1e3:g} ms, underrun_policy "
            f"{values['underrun_policy']} (extrapolation {values['extrapolation']}), "
            f"interpolation {values['interpolation']}")


def _count(values, key):
    """Return the integer diagnostic ``key`` (0 when absent or not a number)."""
    try:
        return int(values.get(key, 0) or 0)
    except ValueError:
        return 0


def _node_line(values):
    """Return the node's tick figures: rate, ticks run and missed (share of due), lateness."""
    run, missed = _count(values, 'ticks_total'), _count(values, 'missed_ticks_total')
    due = run + missed
    share = 100.0 * missed / due if due else float('nan')
    return (f"node: {values.get('rate_hz_achieved')} Hz achieved, {run} ticks run, "
            f'{missed} missed ({share:.1f} % of {due} due), tick lateness p99 '
            f"{values.get('lateness_p99_us_total')} us, logger: {values.get('logger')}")


def _verdict_line(values):
    """Return whether the machine kept up, so that the figures above measure the node."""
    run, missed = _count(values, 'ticks_total'), _count(values, 'missed_ticks_total')
    published = _count(values, 'published_total')
    held = _count(values, 'input_extrapolated_beyond_limit')
    problems = []
    if run + missed and missed > SPOILED_MISSED_SHARE * (run + missed):
        problems.append(f'{missed} of {run + missed} ticks missed '
                        f'(more than {100 * SPOILED_MISSED_SHARE:g} %)')
    if published and held > SPOILED_HELD_SHARE * published:
        problems.append(f'{held} of {published} instants held past extrapolation_limit '
                        f'(more than {100 * SPOILED_HELD_SHARE:g} %: the inputs stalled)')
    if not problems:
        return "verdict: ok, the machine kept up (the figures above are the node's)"
    return ('verdict: WARNING, the machine could not keep up: ' + '; '.join(problems)
            + ". The figures above are not the node's accuracy: run again on a quieter "
            'machine.')


def _input_line(values):
    """Return the stamped input path's figures: on-time share, extrapolation, latency budget."""
    published = int(values.get('published_total', 0) or 0)
    late = int(values.get('input_waited', 0) or 0)
    on_time = 100.0 * (published - late) / published if published else float('nan')
    return (f'inputs: {on_time:.1f} % of {published} loads on time, '
            f"{values.get('input_underruns')} underruns, "
            f"{values.get('input_extrapolated', 'n/a')} instants past the newest sample "
            f"({values.get('input_extrapolated_beyond_limit', 'n/a')} of them held beyond "
            'extrapolation_limit, the others extrapolated; furthest '
            f"{values.get('extrapolation_max_ms', 'n/a')} ms), "
            f"{values.get('corrections', 'n/a')} corrections; sample latency p50 "
            f"{values.get('input_latency_p50_ms_total')} ms, p99 "
            f"{values.get('input_latency_p99_ms_total')} ms, p99.9 "
            f"{values.get('input_latency_p999_ms_total')} ms, "
            f"{values.get('input_later_than_delay_percent_total')} % later than input_delay")


def _compare_with_offline(summary, motion, log_file, print_line, stopped_ns, input_topic):
    """Print live against offline per load and plot the last cycles beside the log.

    With stamped inputs (``input_topic``) and a log, also without the instants the
    node held beyond extrapolation_limit (``fidelity.beyond_limit``).
    """
    stamps = np.array(summary.stamps, dtype=np.int64)
    # The commanded motion from its origin until the processes are told to stop.
    # From 0.5 s past the motion's start or the first load, whichever is later (the
    # live model's start-up transient), until the processes are told to stop.
    begin = max(motion['time_origin_ns'], int(stamps[0]) if stamps.size else 0) + 500_000_000
    keep = (stamps >= begin) & (stamps < stopped_ns - 100_000_000)
    stamps, live = stamps[keep], np.array(summary.loads)[keep]
    if stamps.size < 500:
        print_line('live vs offline: too few loads after the motion started to compare')
        return
    offline = fidelity.offline_loads(AirfoilParams(), motion, stamps)
    errors = fidelity.errors_percent(live, offline)
    print_line(f'live vs offline solution of the commanded motion ({stamps.size} '
               'loads, at their stamps), as % of each amplitude:')
    for name, (rms, largest) in errors.items():
        print_line(f'  C_{name[1:].upper()}: rms {rms:7.3f} %, max {largest:7.3f} %')
    if log_file is not None and input_topic is not None:
        columns = read_columns(log_file, ['/airloads', input_topic])
        limit_ns = round(defaults()['extrapolation_limit'] * 1e9)
        held = columns['/airloads'].stamp_ns[fidelity.beyond_limit(
            columns['/airloads'], columns[input_topic], limit_ns)]
        within = ~np.isin(stamps, held)
        print_line(f'  without the {stamps.size - np.count_nonzero(within)} instants held '
                   f'beyond extrapolation_limit: ' + ', '.join(
                       f'C_{name[1:].upper()} rms {rms:.3f} %, max {largest:.3f} %'
                       for name, (rms, largest) in fidelity.errors_percent(
                           live[within], offline[within]).items() if name in ('cn', 'cm')))
    if log_file is not None:
        plot = Path(log_file).with_suffix('.png')
        fidelity.plot_live_offline(plot, stamps, live, offline, 0.3)
        print_line(f'plot: {plot}')
