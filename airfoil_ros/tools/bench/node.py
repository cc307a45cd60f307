# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Benchmark of ``airloads_node`` in real time (``airfoil-ros bench --node``).

Starts ``motion_node`` (inputs from another process, 1 kHz) and ``airloads_node``
as subprocesses, listens to ``/diagnostics``, and reports the node's own
whole-run figures (ticks, missed ticks, tick lateness = actual minus scheduled
tick time, input-to-output latency = alpha received to loads published), its
CPU use from /proc and its resident size at the start and end. The tick rate
and the missed ticks are counted over the measured window (between two
diagnostics messages), so that they agree with each other.

``--fidelity`` (``bench.fidelity``) runs the node this way too.
"""

import math
import os
import subprocess
import tempfile
import time

from airfoil_ros.tools import processes
from airfoil_ros.tools.bench.machine import (
    alive_cpu_seconds, bare_loop, child_pids, process_cpu_seconds, process_rss_bytes,
)
from airfoil_ros.tools.processes import executable, stop_processes
from diagnostic_msgs.msg import DiagnosticArray
import rclpy
from rclpy.node import Node

VARIANTS = {
    'thread+events': ['-p', 'tick_source:=thread', '-p', 'executor:=events'],
    'thread+single': ['-p', 'tick_source:=thread', '-p', 'executor:=single'],
    'timer+events': ['-p', 'tick_source:=timer', '-p', 'executor:=events'],
    'timer+single': ['-p', 'tick_source:=timer', '-p', 'executor:=single'],
}


class _DiagnosticsListener(Node):
    def __init__(self, **kwargs):
        super().__init__('airfoil_bench_listener', **kwargs)
        self.values = None
        self.stamp_ns = None
        self.create_subscription(DiagnosticArray, '/diagnostics', self._on_diagnostics, 10)

    def _on_diagnostics(self, message):
        for status in message.status:
            if status.name == '/airloads_node':
                self.values = {kv.key: kv.value for kv in status.values}
                self.stamp_ns = (message.header.stamp.sec * 1_000_000_000
                                 + message.header.stamp.nanosec)

    def snapshot(self):
        """(stamp [ns], ticks, missed, miss events) of the newest diagnostics, or None."""
        if self.values is None:
            return None
        return (self.stamp_ns, int(self.values['ticks_total']),
                int(self.values['missed_ticks_total']), int(self.values['miss_events_total']))


def run_node(rate_hz, duration_s, extra_args=(), domain_id=None, warmup_s=2.0,
             input_rate_hz=1000.0, motion_args=()):
    """Run the node at ``rate_hz`` for ``duration_s``; return its figures (a dict).

    ``input_rate_hz`` = 0 runs the node without inputs (ticks only).
    ``motion_args`` are more motion_node arguments.
    """
    domain_id = domain_id if domain_id is not None else processes.domain_id(50, 50)
    environment = dict(os.environ, ROS_DOMAIN_ID=str(domain_id))
    motion = subprocess.Popen(
        # The rate after motion_args: a parameter file there must not override it.
        [executable('motion_node'), '--ros-args', *motion_args,
         '-p', f'rate_hz:={input_rate_hz or 1.0}',
         '-p', f'duration:={0.0 if input_rate_hz else 1e-3}', '--log-level', 'warn'],
        env=environment, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    node = subprocess.Popen(
        [executable('airloads_node'), '--ros-args', '-p', f'rate_hz:={float(rate_hz)}',
         *extra_args, '--log-level', 'warn'],
        env=environment, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=domain_id)
    listener = _DiagnosticsListener(context=context)
    executor = rclpy.executors.SingleThreadedExecutor(context=context)
    executor.add_node(listener)
    try:
        _spin_for(executor, warmup_s)
        give_up = time.monotonic() + 30.0      # start-up can outlast the warm-up
        while listener.snapshot() is None and time.monotonic() < give_up:
            executor.spin_once(timeout_sec=0.05)
        first = listener.snapshot()
        rss_start = process_rss_bytes(node.pid)
        children_start = alive_cpu_seconds(child_pids(node.pid))
        cpu_start, wall_start = process_cpu_seconds(node.pid), time.monotonic()
        _spin_for(executor, duration_s)
        wall = time.monotonic() - wall_start
        if node.poll() is not None:
            raise RuntimeError(f'airloads_node exited with {node.returncode} during the run: '
                               f'{node.stderr.read()[-2000:]}')
        cpu = (process_cpu_seconds(node.pid) - cpu_start) / wall
        children_end = alive_cpu_seconds(children_start)
        # A child (the MCAP writer) that ended during the run leaves no figure.
        children_cpu = ((sum(children_end.values()) - sum(children_start.values())) / wall
                        if children_end.keys() == children_start.keys() else math.nan)
        rss_end = process_rss_bytes(node.pid)
        _spin_for(executor, 1.2)                      # one more diagnostics message
        values = dict(listener.values or {})
        last = listener.snapshot()
    finally:
        stopped_ns = time.time_ns()           # the inputs stop soon after: not compared
        stop_processes((node, motion))
        listener.destroy_node()
        executor.shutdown()
        context.try_shutdown()
    if not values:
        raise RuntimeError(f'no diagnostics from airloads_node: {node.stderr.read()[-2000:]}')
    values.update(stopped_ns=stopped_ns, cpu_percent=100.0 * cpu,
                  writer_cpu_percent=100.0 * children_cpu,
                  rss_start=rss_start, rss_end=rss_end)
    if first is not None and last is not None and last[0] > first[0]:
        # The measured window's own rate and misses: ticks + missed = periods elapsed.
        values['window_s'] = (last[0] - first[0]) * 1e-9
        values['window_ticks'], values['window_missed'], values['window_events'] = (
            last[1] - first[1], last[2] - first[2], last[3] - first[3])
        values['window_rate_hz'] = values['window_ticks'] / values['window_s']
    return values


def _spin_for(executor, seconds):
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        executor.spin_once(timeout_sec=0.05)


def _row(label, values):
    ticks, missed = values['window_ticks'], values['window_missed']
    share = 100.0 * missed / max(ticks + missed, 1)
    return (f"  {label:22s} {values['window_rate_hz']:9.1f} {missed:7d} "
            f"{values['window_events']:6d} {share:7.3f}% "
            f"{float(values['lateness_p50_us_total']):7.0f} "
            f"{float(values['lateness_p99_us_total']):7.0f} "
            f"{float(values['lateness_max_us_total']):8.0f} "
            f"{float(values['latency_p50_us_total']):7.0f} "
            f"{float(values['latency_p99_us_total']):7.0f} {values['cpu_percent']:6.1f}% "
            f"{values['rss_start'] / 2**20:6.1f} {values['rss_end'] / 2**20:6.1f} "
            f"{values['writer_cpu_percent']:6.1f}%")


HEADER = (f"  {'case':22s} {'rate Hz':>9s} {'missed':>7s} {'events':>6s} {'missed':>8s} "
          f"{'late50':>7s} "
          f"{'late99':>7s} {'lateMax':>8s} {'lat50':>7s} {'lat99':>7s} {'CPU':>7s} "
          f"{'RSS0':>6s} {'RSS1':>6s} {'writer':>7s}\n  (rate and missed ticks over the measured "
          'window; lateness and latency in us over the whole run, RSS in MiB; '
          'CPU: the node process, writer: its MCAP writer process)')


def run_node_benchmarks(rates, duration_s, variants, extra_args=(), print_line=print,
                        log_compare=False):
    """Print the node's real-time figures for each rate and executor variant.

    With ``log_compare`` every case runs twice in a row, MCAP logging off then on.
    """
    print_line(f'airloads_node real-time benchmark: {duration_s:g} s a case, inputs from '
               'motion_node at 1 kHz in another process')
    print_line(HEADER)
    for rate in rates:
        floor = bare_loop(rate, duration_s)
        share = 100.0 * floor['missed'] / max(floor['ticks'] + floor['missed'], 1)
        print_line(f"  {'bare loop ' + format(rate, 'g') + ' Hz':22s} {'':9s} "
                   f"{floor['missed']:7d} {floor['events']:6d} {share:7.3f}% "
                   f"{floor['p50']:7.0f} {floor['p99']:7.0f} {floor['max']:8.0f}"
                   "   (no ROS: the machine's floor)")
        for variant in variants:
            for logging in ((False, True) if log_compare else (False,)):
                with tempfile.TemporaryDirectory() as folder:
                    log_args = ['-p', f'mcap_path:={folder}/run.mcap'] if logging else []
                    values = run_node(rate, duration_s,
                                      [*VARIANTS[variant], *extra_args, *log_args])
                label = f"{variant} {rate:g} Hz{' log' if logging else ''}"
                print_line(_row(label, values))
