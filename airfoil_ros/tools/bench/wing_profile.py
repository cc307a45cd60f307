# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Where a wing node's ticks spend their time, tick by tick: CPU, waits, catch-up, GC.

``python -m airfoil_ros.tools.bench.wing_profile [--sections 200] [--rate 1000]
[--duration 20]`` runs ``bench.wing``'s wing (a rigid, tapered, twisted wing on
``joint_states`` from ``motion_node`` at 1 kHz, wrench and MCAP logging on) in an
``airloads_node`` whose tick and its parts are timed from outside the package
(this module wraps them in the node's process; the node's code is unchanged):
for each tick its wall time, the tick thread's CPU time (``time.thread_time_ns``),
its involuntary and voluntary context switches (``getrusage(RUSAGE_THREAD)``), the
time the garbage collector ran in it and the periods it stepped. It prints, over
the last three quarters of the run: the tick thread's CPU a period by part
(inputs taken, ``Stepper.tick``, the wing's publishing with its log hand-over and
the two DDS publishes), wall and CPU a tick p50/p99, periods a tick p50/p99, and
how many ticks took longer than 1 ms with an involuntary switch or a collection
in them: what makes the tick work's p99 milliseconds. ``--warmup`` seconds run
before ``--duration``; the figures are of the last three quarters of all ticks.
"""

import argparse
import gc
import json
import os
import resource
import subprocess
import sys
import tempfile
import time

from airfoil_ros.tools import processes
from airfoil_ros.tools.bench.wing import MOTION_ARGS, wing_parameters
from airfoil_ros.tools.processes import executable, stop_processes
import numpy as np

__all__ = ['main']

# The columns of a tick's record; those in PARTS are CPU ns of the tick thread in a part.
COLUMNS = ('wall', 'cpu', 'involuntary', 'voluntary', 'gc', 'periods', 'take', 'stepper',
           'publish', 'log_put', 'dds_airloads', 'dds_wrench')
PARTS = COLUMNS[6:]
_PREFIX = 'WING_PROFILE '


def _instrument(node_module):
    """Wrap the node's tick and its parts; return the list the ticks' records go to."""
    records, parts, collected = [], {}, {'ns': 0, 'start': 0}

    def on_gc(phase, _):
        if phase == 'start':
            collected['start'] = time.perf_counter_ns()
        else:
            collected['ns'] += time.perf_counter_ns() - collected['start']
    gc.callbacks.append(on_gc)

    def timed(name, function):
        def wrapper(*args, **kwargs):
            start = time.thread_time_ns()
            try:
                return function(*args, **kwargs)
            finally:
                parts[name] = parts.get(name, 0) + time.thread_time_ns() - start
        return wrapper

    node_class = node_module.AirloadsNode
    tick, publish = node_class._tick, node_class._publish_wing_step
    node_class._publish_wing_step = timed('publish', publish)

    def profiled_tick(node, periods, lateness_ns, tick_ns):
        if not records:                 # the objects exist once the node has started
            node.stepper.tick = timed('stepper', node.stepper.tick)
            node._inputs.take = timed('take', node._inputs.take)
            node._airloads_pub.publish = timed('dds_airloads', node._airloads_pub.publish)
            node._wrench_pub.publish = timed('dds_wrench', node._wrench_pub.publish)
            if node._log is not None:
                node._log.put = timed('log_put', node._log.put)
        parts.clear()
        gc_before = collected['ns']
        usage = resource.getrusage(resource.RUSAGE_THREAD)
        cpu, wall = time.thread_time_ns(), time.perf_counter_ns()
        try:
            return tick(node, periods, lateness_ns, tick_ns)
        finally:
            wall, cpu = time.perf_counter_ns() - wall, time.thread_time_ns() - cpu
            after = resource.getrusage(resource.RUSAGE_THREAD)
            records.append((wall, cpu, after.ru_nivcsw - usage.ru_nivcsw,
                            after.ru_nvcsw - usage.ru_nvcsw, collected['ns'] - gc_before,
                            periods, *(parts.get(name, 0) for name in PARTS)))
    node_class._tick = profiled_tick
    return records


def summary(records):
    """Return the figures of the ticks' records (a dict; see the module docstring)."""
    a = np.array(records[len(records) // 4:], dtype=float)
    column = {name: a[:, index] for index, name in enumerate(COLUMNS)}
    periods = column['periods'].sum()
    slow = column['wall'] > 1e6
    return {
        'ticks': len(a), 'periods': int(periods), 'missed': int(periods - len(a)),
        'cpu_us_a_period': {name: float(column[name].sum() / periods / 1e3)
                            for name in ('cpu', 'gc') + PARTS},
        'wall_us_a_period': float(column['wall'].sum() / periods / 1e3),
        'wall_us': [float(np.percentile(column['wall'], p) / 1e3) for p in (50, 99)],
        'cpu_us': [float(np.percentile(column['cpu'], p) / 1e3) for p in (50, 99)],
        'periods_a_tick': [float(np.percentile(column['periods'], p)) for p in (50, 99)],
        'over_1ms': int(slow.sum()),
        'over_1ms_switched': int((slow & (column['involuntary'] > 0)).sum()),
        'over_1ms_collected': int((slow & (column['gc'] > 0)).sum()),
    }


def _node_main(argv):
    """Run airloads_node, instrumented, with ROS arguments ``argv``; print the summary."""
    from airfoil_ros.nodes import airloads_node
    records = _instrument(airloads_node)
    try:
        return airloads_node.main(['airloads_node', *argv])
    finally:
        if records:
            print(_PREFIX + json.dumps(summary(records)), file=sys.stderr, flush=True)


def run_profile(count, rate_hz, duration_s, warmup_s=5.0):
    """Run the instrumented node with ``count`` sections; return ``summary``'s dict."""
    domain_id = processes.domain_id(50, 50)
    environment = dict(os.environ, ROS_DOMAIN_ID=str(domain_id))
    with tempfile.TemporaryDirectory() as folder:
        parameters = f'{folder}/wing.yaml'
        with open(parameters, 'w') as stream:
            stream.write(wing_parameters(count))
        motion = subprocess.Popen(
            [executable('motion_node'), '--ros-args', *MOTION_ARGS, '-p', 'rate_hz:=1000.0',
             '--log-level', 'warn'], env=environment,
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        node = subprocess.Popen(
            [sys.executable, '-m', 'airfoil_ros.tools.bench.wing_profile', '--node',
             '--ros-args', '-p', f'rate_hz:={float(rate_hz)}', '--params-file', parameters,
             '-p', f'mcap_path:={folder}/run.mcap', '--log-level', 'warn'],
            env=environment, stdout=subprocess.DEVNULL,
            stderr=subprocess.PIPE, text=True)
        try:
            time.sleep(warmup_s + duration_s)
        finally:
            stop_processes((node, motion))
        errors = node.stderr.read()
    lines = [line for line in errors.splitlines() if line.startswith(_PREFIX)]
    if not lines:
        raise RuntimeError(f'no figures from the node: {errors[-2000:]}')
    return json.loads(lines[-1][len(_PREFIX):])


def main(argv=None):
    """Print ``run_profile``'s figures."""
    argv = sys.argv[1:] if argv is None else list(argv)
    if argv[:1] == ['--node']:
        return _node_main(argv[1:])
    parser = argparse.ArgumentParser(prog='python -m airfoil_ros.tools.bench.wing_profile',
                                     description=__doc__.splitlines()[0])
    parser.add_argument('--sections', type=int, default=200)
    parser.add_argument('--rate', type=float, default=1000.0)
    parser.add_argument('--duration', type=float, default=20.0)
    parser.add_argument('--warmup', type=float, default=5.0)
    args = parser.parse_args(argv)
    figures = run_profile(args.sections, args.rate, args.duration, args.warmup)
    plural = '' if args.sections == 1 else 's'
    print(f'airloads_node, {args.sections} section{plural} at {args.rate:g} Hz, '
          f'{args.duration:g} s (last 3/4), load {os.getloadavg()[0]:.1f}: '
          f'{figures["ticks"]} ticks for {figures["periods"]} periods '
          f'({figures["missed"]} missed)')
    print('  tick thread CPU a period [us]: ' + ', '.join(
        f'{name} {value:.0f}' for name, value in figures['cpu_us_a_period'].items()))
    print(f"  wall a period {figures['wall_us_a_period']:.0f} us; a tick: wall p50/p99 "
          f"{figures['wall_us'][0]:.0f}/{figures['wall_us'][1]:.0f} us, CPU p50/p99 "
          f"{figures['cpu_us'][0]:.0f}/{figures['cpu_us'][1]:.0f} us, periods p50/p99 "
          f"{figures['periods_a_tick'][0]:.0f}/{figures['periods_a_tick'][1]:.0f}")
    print(f"  ticks over 1 ms: {figures['over_1ms']}, of them with an involuntary switch "
          f"{figures['over_1ms_switched']}, with a garbage collection "
          f"{figures['over_1ms_collected']}")
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
