# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Extrapolations of the stamped inputs compared on a node's log (what-if replays).

``python -m airfoil_ros.tools.bench.extrapolation LOG.mcap [...]`` replays each
``underrun_policy extrapolate`` log of a stamped mode once per
``inputs.EXTRAPOLATIONS`` entry, with the samples' logged receive times (the
node's underruns, corrections and missed ticks), and once with every sample on
time (the loads of the samples). It prints each variant's error against the
on-time replay, as % of the load's amplitude, over the instants stepped on
inputs extrapolated within ``extrapolation_limit`` (the others: held or covered).
"""

import dataclasses
import sys

from airfoil_ros.bag.replay import read_recording, replay_run
from airfoil_ros.inputs import EXTRAPOLATIONS
import numpy as np


BINS_NS = (0, 2_000_000, 5_000_000, 10_000_000)     # C_M max past the newest sample by


def extrapolation_errors(path):
    """Return (instants, extrapolated, {variant: {load: (rms, max)}}) of one log [%]."""
    recording = read_recording(path)
    _, exact = replay_run(recording, on_time=True)
    inputs = recording.inputs.get('joint_states', recording.inputs.get('inputs'))
    if inputs is None:
        raise ValueError(f'{path}: no stamped inputs logged (topics mode?)')
    # How far past the newest sample received before its tick each instant lies
    instants = (recording.loads_stamps_ns if recording.loads_stamps_ns is not None
                else recording.stamps_ns)       # older logs: the tick times
    known = np.searchsorted(inputs.log_ns, recording.stamps_ns, side='left') - 1
    beyond = instants - inputs.stamp_ns[known.clip(0)]
    limit = replay_inputs(recording).extrapolation_limit_ns
    compared = instants >= instants[0] + 1_000_000_000          # past the start-up
    extrapolated = compared & (beyond > 0) & (beyond <= limit)
    amplitude = 0.5 * np.ptp(exact[compared], axis=0)
    figures = {}
    for variant in EXTRAPOLATIONS:
        _, loads = replay_run(recording, inputs=lambda config, name=variant: (
            dataclasses.replace(config, extrapolation=name)))
        error = 100.0 * np.abs(loads[extrapolated] - exact[extrapolated]) / amplitude
        figures[variant] = {name: (float(np.sqrt(np.mean(error[:, column] ** 2))),
                                   float(np.max(error[:, column])))
                            for column, name in enumerate(('cn', 'cm'))}
        # C_M max by how far past the newest sample
        past = beyond[extrapolated]
        figures[variant]['cm by ms'] = [
            float(np.max(error[(past > low) & (past <= high), 1], initial=0.0))
            for low, high in zip(BINS_NS[:-1], BINS_NS[1:])]
    return int(np.count_nonzero(compared)), int(np.count_nonzero(extrapolated)), figures


def replay_inputs(recording):
    """Return the InputConfig a log's run started with."""
    from airfoil_ros.bag.replay import run_config
    first = min(recording.configs, key=lambda item: item[0])[1]
    return run_config(first, first).inputs


def main(paths, print_line=print):
    """Print ``extrapolation_errors`` of each log."""
    for path in paths:
        compared, extrapolated, figures = extrapolation_errors(path)
        print_line(f'{path}: {compared} instants, {extrapolated} extrapolated within the '
                   'limit; error there against the on-time replay, % of amplitude')
        for variant, errors in figures.items():
            by_distance = errors.pop('cm by ms')
            print_line(f'  {variant:10s} ' + ', '.join(
                f'C_{name[1:].upper()} rms {rms:6.3f} max {largest:7.3f}'
                for name, (rms, largest) in errors.items()) + '; C_M max ' + ', '.join(
                f'{largest:.3f} ({low * 1e-6:g}-{high * 1e-6:g} ms past)' for largest, low, high
                in zip(by_distance, BINS_NS[:-1], BINS_NS[1:])))
    return 0


if __name__ == '__main__':
    sys.exit(main(sys.argv[1:]))
