# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The bag commands of ``airfoil-ros``: replay, info, play, reindex.

``replay`` and ``info`` take several bags (``replay bags/airloads_*/``): each is
handled in turn, an error in one is stated in one line and the others still run;
the exit code is the worst of them.
"""

import json
import math
import sys
import time

from airfoil_ros.wing import wing_summary
import numpy as np


def _each_bag(args, run):
    """Run ``run(bag)`` for every bag of ``args.bag``; return the worst exit code."""
    status = 0
    for index, bag in enumerate(args.bag):
        if index:
            print()
        try:
            status = max(status, run(bag))
        except BrokenPipeError:
            raise
        except (ValueError, OSError) as error:
            if len(args.bag) == 1:
                raise                        # main states it, as for every command
            sys.stdout.flush()
            print(f'airfoil-ros {args.command}: {error}', file=sys.stderr)
            status = 2
    return status


def replay(args):
    """Re-run the model on each bag's recorded inputs and compare with its loads."""
    if not (math.isfinite(args.tolerance) and args.tolerance >= 0):
        raise ValueError(f'--tolerance = {args.tolerance}: expected a finite number >= 0')
    if args.plot and len(args.bag) > 1:
        raise ValueError(f'--plot {args.plot}: one plot file for {len(args.bag)} bags: '
                         'replay them one at a time to plot')
    return _each_bag(args, lambda bag: _replay_one(bag, args))


def _replay_one(bag, args):
    from airfoil_ros.bag.replay import compare, node_parameters, nonfinite_values
    start = time.perf_counter()
    recording, replayed, errors = compare(bag, args.namespace)
    elapsed = time.perf_counter() - start
    values = node_parameters(recording.configs[0][1])
    mode = values['input_mode'] + (f", input_delay {values['input_delay']:g} s"
                                   if values['input_mode'] != 'topics' else '')
    print(f'{bag}: {recording.topic}, {len(recording.stamps_ns)} ticks at '
          f"{values['rate_hz']:g} Hz, inputs {mode}, "
          f'{len(recording.resets)} resets, {len(recording.configs) - 1} parameter changes; '
          f'read and replayed in {elapsed:.2f} s')
    print(f"{'load':>5s} {'max error':>11s} {'rms error':>11s}")
    for name, (largest, rms) in errors.items():
        print(f'{name:>5s} {largest:11.3e} {rms:11.3e}')
    if args.plot:
        plot_replay(args.plot, recording, replayed)
        print(f'plot: {args.plot}')
    nonfinite = nonfinite_values(recording)
    if nonfinite:
        print(f'FAIL: {nonfinite} non-finite values in the recording', file=sys.stderr)
        return 1
    worst = max(largest for largest, _ in errors.values())
    if not worst <= args.tolerance:
        print(f'FAIL: max error {worst:.3e} > tolerance {args.tolerance:g}', file=sys.stderr)
        return 1
    print(f'PASS: max error {worst:.3e} <= tolerance {args.tolerance:g}')
    return 0


def plot_replay(path, recording, replayed, seconds=0.3):
    """Plot the last ``seconds`` of alpha, C_N and C_M, recorded and replayed, and the errors.

    Against the loads' stamps (the instants they are for), not the time they were
    logged: an instant published late (``underrun_policy:=wait``) is where it
    belongs, not a kink. A readable window (a few cycles) instead of the whole
    run, and the error traces (replayed - recorded) of all four loads over the
    whole run. Returns the times plotted [s from the first stamp].
    """
    import matplotlib
    matplotlib.use('Agg')
    from matplotlib import pyplot
    from airfoil_ros.bag.replay import LOAD_NAMES
    stamps = (recording.stamps_ns if recording.loads_stamps_ns is None
              else recording.loads_stamps_ns)
    t = (np.asarray(stamps) - stamps[0]) * 1e-9
    shown = t >= t[-1] - seconds
    figure, axes = pyplot.subplots(4, 1, figsize=(9, 10))
    axes[0].plot(t[shown], np.degrees(recording.values[shown, 0]), label='alpha [deg]')
    axes[0].legend(loc='upper right')
    for row, (column, label) in enumerate(((0, 'C_N'), (1, 'C_M')), start=1):
        axes[row].plot(t[shown], recording.values[shown, 3 + column], label='recorded')
        axes[row].plot(t[shown], replayed[shown, column], '--', label='replayed')
        axes[row].set_ylabel(label)
        axes[row].legend(loc='upper right')
    for column, name in enumerate(LOAD_NAMES):
        axes[3].plot(t, replayed[:, column] - recording.values[:, 3 + column],
                     label=f'C_{name[1:].upper()}')
    axes[3].set_ylabel('replayed - recorded')
    axes[3].set_xlabel('stamp time [s] (whole run)')
    axes[3].legend(loc='upper right')
    for axis in axes[:3]:
        axis.set_xlabel(f'stamp time [s] (last {seconds:g} s)')
    for axis in axes:
        axis.grid(True)
    figure.tight_layout()
    figure.savefig(path, dpi=90)
    pyplot.close(figure)
    return t


def info(args):
    """Print each bag's topics, counts, duration and recorded parameters."""
    return _each_bag(args, _info_one)


def _info_one(bag):
    from airfoil_ros.bag.reader import (
        file_summary, is_being_written, mcap_files, read_metadata, read_summary,
    )
    files = mcap_files(bag)
    topics = read_summary(bag)                      # BagError when a file is not MCAP
    print(f"files: {', '.join(str(path) for path in files)} "
          f'({sum(path.stat().st_size for path in files) / 2**20:.2f} MiB)')
    for path in files:
        if is_being_written(path):
            print(f'  {path.name}: being written (a writer process holds its lock)')
        elif file_summary(path) is None:
            print(f'  {path.name}: no summary (its writer did not finish it): '
                  '`airfoil-ros reindex` writes a complete copy')
    if topics:
        first = min(entry['first'] for entry in topics.values())
        last = max(entry['last'] for entry in topics.values())
        print(f'duration: {(last - first) * 1e-9:.3f} s, start {first * 1e-9:.9f} s, '
              f"messages: {sum(entry['count'] for entry in topics.values())}")
    else:
        print('no messages could be read')
    for topic, entry in sorted(topics.items()):
        print(f"  {topic:16s} {entry['type']:38s} {entry['count']:9d}")
    for name, data in read_metadata(bag):
        if name == 'airfoil_ros':
            _print_run_metadata(data)
        elif name == 'airfoil_ros.reset':
            print(f"reset at tick {data.get('tick_ns', '?')}")
        elif name == 'rosbag2':
            print('rosbag2 metadata record: present')
    return 0


def _print_run_metadata(data):
    print(f"airfoil_ros {data.get('package_version', '?')}, from tick "
          f"{data.get('from_tick_ns', '?')}: rate {data.get('rate_hz', '?')} Hz, initial "
          f"{data.get('initial', '?')}, {_inputs_text(data)}")
    sections = wing_summary(data)          # a wing run: its sections, in one line
    if sections:
        print(f'  {sections}')
    try:
        params = json.loads(data['airfoil_params'])
        for key, value in params.items():
            print(f'  {key} = {value}')
    except (KeyError, ValueError, AttributeError) as error:
        print(f'  airfoil_params could not be read ({type(error).__name__}: {error})',
              file=sys.stderr)


# Where q comes from, by input mode and q_source (derivative: alpha_dot c / V).
_Q_FROM = {('topics', False): "q from the 'q' topic",
           ('stamped', False): 'q from the stamped message',
           ('joint_states', False): 'q from the joint velocities',
           ('joint_states', True): 'q from the joint velocities'}


def _inputs_text(data):
    """Describe a run's input path: mode, where q comes from, the delay and its policies."""
    try:
        if 'input_config' in data:                 # the validated config the node logged
            config = json.loads(data['input_config'])
            mode, delay_s = config['mode'], config['delay_ns'] * 1e-9
            derivative, policy, interpolation = (
                config['derivative_q'], config['underrun_policy'], config['interpolation'])
            extrapolation = config.get('extrapolation', 'hermite')    # logs before it
        else:                                       # older logs: the node's parameters
            from airfoil_ros.bag.replay import node_parameters
            values = node_parameters(data)
            mode, delay_s = values['input_mode'], float(values['input_delay'])
            derivative = values['q_source'] == 'derivative'
            policy, interpolation = values['underrun_policy'], values['interpolation']
            extrapolation = values.get('extrapolation', 'hermite')
    except (KeyError, ValueError, TypeError, AttributeError) as error:
        return (f"q from {data.get('q_source', '?')} (input config unreadable: "
                f'{type(error).__name__}: {error})')
    q_from = _Q_FROM.get((mode, derivative), 'q from the derivative of alpha')
    text = f'inputs {mode} ({q_from})'
    if mode != 'topics':
        text += (f', input_delay {delay_s:g} s, underrun_policy {policy}'
                 + (f' (extrapolation {extrapolation})' if policy == 'extrapolate' else '')
                 + f', interpolation {interpolation}')
    return text


def play(args):
    """Publish a bag's inputs (and /clock) with their original timing."""
    from airfoil_ros.bag.play import play as play_bag
    play_bag(args.bag, rate=args.rate, clock=args.clock, namespace=args.namespace)
    return 0


def reindex(args):
    """Write a complete copy (summary, index, rosbag2 record, metadata.yaml) of a bag."""
    from airfoil_ros.bag.reindex import reindex as reindex_bag
    start = time.perf_counter()
    target, counts, skipped = reindex_bag(args.bag, args.out)
    if target.notice:
        print(target.notice, file=sys.stderr)
    print(f'{target.folder}: {sum(counts.values())} messages on {len(counts)} topics '
          f'copied from {args.bag} in {time.perf_counter() - start:.2f} s, with summary, '
          'index, statistics, rosbag2 record and metadata.yaml')
    for topic, count in sorted(counts.items()):
        print(f'  {topic:16s} {count:9d}')
    if skipped:
        print(f'{skipped} messages skipped: their channel record could not be read',
              file=sys.stderr)
    return 0
