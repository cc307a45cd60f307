# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""``airfoil-ros freq``: the model's frequency response against reduced frequency."""

import csv
import sys

from airfoil_ros.model import AirfoilParams, frequency_response
import numpy as np

DEFAULT_K = (0.0, 0.01, 0.02, 0.04, 0.06, 0.075, 0.1, 0.125, 0.15, 0.2)


def _amplitude_phase(values):
    return np.abs(values), np.degrees(np.angle(values))


def freq(args):
    """Print (and optionally save and plot) C_N, C_M amplitude and phase against k."""
    params = AirfoilParams(chord=args.chord, speed_of_sound=args.speed_of_sound,
                           x_ac=args.x_ac, kr=args.kr)
    k = np.array(args.k if args.k else DEFAULT_K, dtype=float)
    cn, cm = frequency_response(params, args.mach, k, motion=args.motion)
    cn_amp, cn_phase = _amplitude_phase(cn)
    cm_amp, cm_phase = _amplitude_phase(cm)
    unit = '[1/rad]' if args.motion != 'q' else '[per unit q]'
    print(f'# {args.motion} response at M = {args.mach}, kr = {params.kr}, '
          f'x_ac = {params.x_ac}: amplitude {unit}, phase [deg] (negative: lag)')
    header = ('k', 'cn_amplitude', 'cn_phase_deg', 'cm_amplitude', 'cm_phase_deg')
    print(f'{header[0]:>7s} {header[1]:>13s} {header[2]:>13s} {header[3]:>13s} {header[4]:>13s}')
    rows = list(zip(k, cn_amp, cn_phase, cm_amp, cm_phase))
    for row in rows:
        print(f'{row[0]:7.4f} {row[1]:13.5f} {row[2]:13.3f} {row[3]:13.5f} {row[4]:13.3f}')
    if args.csv:
        with open(args.csv, 'w', newline='') as stream:
            writer = csv.writer(stream)
            writer.writerow(header)
            writer.writerows(rows)
    if args.plot:
        _plot_frequency_response(args.plot, k, cn_amp, cn_phase, cm_amp, cm_phase, args)
    return 0


def _plot_frequency_response(path, k, cn_amp, cn_phase, cm_amp, cm_phase, args):
    try:
        import matplotlib
    except ImportError:
        print('matplotlib is not installed: no plot written', file=sys.stderr)
        return
    matplotlib.use('Agg')
    from matplotlib import pyplot
    figure, axes = pyplot.subplots(2, 2, figsize=(10, 7), sharex=True)
    for column, (name, amp, phase) in enumerate((('C_N', cn_amp, cn_phase),
                                                 ('C_M', cm_amp, cm_phase))):
        axes[0, column].plot(k, amp, 'o-')
        axes[0, column].set_ylabel(f'{name} amplitude [1/rad]')
        axes[1, column].plot(k, phase, 'o-')
        axes[1, column].set_ylabel(f'{name} phase [deg]')
        axes[1, column].set_xlabel('reduced frequency k')
        for row in (0, 1):
            axes[row, column].grid(True)
    figure.suptitle(f'Leishman-Nguyen {args.motion} response, M = {args.mach}')
    figure.tight_layout()
    figure.savefig(path, dpi=100)
    pyplot.close(figure)
