# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""``airfoil-ros bench --node --sections N ...``: one airloads_node stepping a wing.

For each number of sections N and each rate: the bare tick loop (no ROS, no
work: the machine's floor) for the same duration, then ``airloads_node`` with N
sections (a rigid, tapered, twisted wing: one pitch joint from ``motion_node``
at 1 kHz through ``joint_states``, the wrench on, MCAP logging on) as
``bench.node.run_node`` runs it, with a second bare loop in another process
beside it from the end of its warm-up for the same duration (the floor under the
load of the same seconds: on a shared machine the load changes within a minute).
A row: missed ticks of the node, of the bare loop before it and of the one beside
it, and the node's against each (issue 19's target: <= 1.5), the tick work (the
Stepper's step, the messages and the log hand-over) p50/p99 [us], the node's CPU
and its MCAP writer's, resident memory at the end, and the ``airloads`` message
size.
"""

import tempfile
import threading

from airfoil_ros.tools.bench.machine import bare_loop, finish_bare_loop, start_bare_loop
from airfoil_ros.tools.bench.node import run_node

SECTION_COUNTS = (1, 10, 50, 200, 1000)
# Seconds before the measured window: the node's MCAP writer process is started by then
# (with 2 s on the loaded 2-core machine its start-up processes were sometimes still
# among the node's children when their CPU was read, and the run failed).
WARMUP_S = 5.0
# The motion: motion_node's joint_states (pitch 'pitch' about c/4, Mach on 'mach').
MOTION_ARGS = ['-p', 'output:=joint_states']


def wing_parameters(count):
    """Return the node parameters of the benchmark wing of ``count`` sections (YAML text)."""
    fraction = [(index + 0.5) / count for index in range(count)]
    arrays = {
        'sections': [f's{index:04d}' for index in range(count)],
        'section_chords': [0.5 - 0.3 * f for f in fraction],
        'section_spans': [4.0 / count] * count,
        'section_twists': [0.035 - 0.07 * f for f in fraction],
        'section_positions': [4.0 * f for f in fraction],
    }
    lines = ['/**:', '  ros__parameters:', '    input_mode: joint_states',
             '    mach: 0.4', '    density: 1.225', '    publish_separate: false']
    for name, values in arrays.items():
        lines.append(f'    {name}: [' + ', '.join(
            repr(v) if isinstance(v, str) else repr(round(float(v), 6)) for v in values) + ']')
    return '\n'.join(lines) + '\n'


def run_wing_case(count, rate_hz, duration_s, extra_args=()):
    """Run one case; return (node figures, bare-loop figures before, bare-loop figures beside)."""
    floor = bare_loop(rate_hz, duration_s)
    beside = []
    timer = threading.Timer(WARMUP_S, lambda: beside.append(
        start_bare_loop(rate_hz, duration_s)))
    with tempfile.TemporaryDirectory() as folder:
        parameters = f'{folder}/wing.yaml'
        with open(parameters, 'w') as stream:
            stream.write(wing_parameters(count))
        timer.start()
        try:
            values = run_node(rate_hz, duration_s,
                              ['--params-file', parameters, '-p',
                               f'mcap_path:={folder}/run.mcap', *extra_args],
                              motion_args=MOTION_ARGS, warmup_s=WARMUP_S)
        finally:
            timer.cancel()
            timer.join()
    return values, floor, finish_bare_loop(beside[0]) if beside else None


HEADER = (f"  {'sections':>8s} {'rate Hz':>8s} {'msg B':>7s} {'missed':>7s} {'floor':>6s} "
          f"{'ratio':>6s} {'beside':>6s} {'ratio':>6s} {'work50':>7s} {'work99':>7s} "
          f"{'CPU':>7s} {'writer':>7s} {'RSS MiB':>8s}\n"
          '  (missed ticks of the node and of the bare loop over the same duration, before '
          'the node and beside it; tick work = step + publish + log, us, whole run; CPU of '
          'the node process and of its MCAP writer)')


def _ratio(missed, floor_missed):
    return missed / floor_missed if floor_missed else float('inf') if missed else 1.0


def format_row(count, rate_hz, values, floor, beside=None):
    """One line of the table (``beside``: the bare loop run beside the node, or None)."""
    missed = values.get('window_missed', int(values.get('missed_ticks_total', 0)))
    beside_missed, beside_ratio = (-1, float('nan')) if beside is None else (
        beside['missed'], _ratio(missed, beside['missed']))
    return (f"  {count:8d} {rate_hz:8g} {int(values.get('airloads_bytes', 0)):7d} "
            f"{missed:7d} {floor['missed']:6d} {_ratio(missed, floor['missed']):6.2f} "
            f'{beside_missed:6d} {beside_ratio:6.2f} '
            f"{float(values.get('tick_work_p50_us_total', 'nan')):7.0f} "
            f"{float(values.get('tick_work_p99_us_total', 'nan')):7.0f} "
            f"{values['cpu_percent']:6.1f}% {values['writer_cpu_percent']:6.1f}% "
            f"{values['rss_end'] / 2**20:8.1f}")


def run_section_benchmarks(counts, rates, duration_s, extra_args=(), print_line=print):
    """Print a row for each section count and rate.

    ``rates`` default: 1 kHz, and 500 Hz too from 1000 sections on (issue 19's targets).
    """
    print_line(f'airloads_node with sections: {duration_s:g} s a case, a rigid twisted wing '
               'on joint_states from motion_node at 1 kHz, wrench and MCAP logging on')
    print_line(HEADER)
    for count in counts:
        for rate in rates or ((1000.0, 500.0) if count >= 1000 else (1000.0,)):
            print_line(format_row(count, rate, *run_wing_case(count, rate, duration_s,
                                                              extra_args)))


def main(argv=None):
    """``python -m airfoil_ros.tools.bench.wing [--sections N ...] [--rates HZ ...]``."""
    import argparse
    parser = argparse.ArgumentParser(prog='python -m airfoil_ros.tools.bench.wing')
    parser.add_argument('--sections', type=int, nargs='+', default=list(SECTION_COUNTS))
    parser.add_argument('--rates', type=float, nargs='+')
    parser.add_argument('--duration', type=float, default=20.0)
    args = parser.parse_args(argv)
    run_section_benchmarks(args.sections, args.rates, args.duration)
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
