# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The bag commands of ``airfoil-ros``: replay, info, play, reindex."""

import json
import math
import sys
import time


def replay(args):
    """Re-run the model on a bag's recorded inputs and compare with its loads."""
    from airfoil_ros.bag.replay import compare, node_parameters, nonfinite_values, plot_replay
    if not (math.isfinite(args.tolerance) and args.tolerance >= 0):
        raise ValueError(f'--tolerance = {args.tolerance}: expected a finite number >= 0')
    start = time.perf_counter()
    recording, replayed, errors = compare(args.bag, args.namespace)
    elapsed = time.perf_counter() - start
    values = node_parameters(recording.configs[0][1])
    mode = values['input_mode'] + (f", input_delay {values['input_delay']:g} s"
                                   if values['input_mode'] != 'topics' else '')
    print(f'{args.bag}: {recording.topic}, {len(recording.stamps_ns)} ticks at '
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


def info(args):
    """Print a bag's topics, counts, duration and recorded parameters."""
    from airfoil_ros.bag.reader import (
        file_summary, is_being_written, mcap_files, read_metadata, read_summary,
    )
    files = mcap_files(args.bag)
    topics = read_summary(args.bag)                 # BagError when a file is not MCAP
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
    for name, data in read_metadata(args.bag):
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
          f"{data.get('initial', '?')}, q from {data.get('q_source', '?')}")
    try:
        params = json.loads(data['airfoil_params'])
        for key, value in params.items():
            print(f'  {key} = {value}')
    except (KeyError, ValueError, AttributeError) as error:
        print(f'  airfoil_params could not be read ({type(error).__name__}: {error})',
              file=sys.stderr)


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
