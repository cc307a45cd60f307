# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Live loads against the offline solution of the commanded motion (demo and bench).

The motion_node runs with a known time origin, so the motion it commanded is a
known function of ROS time. ``offline_loads`` is ``simulate`` on exact samples
of that motion at the instants the live loads are stamped with (the node's own
discretization), ``reference_loads`` the same refined 16 times between those
instants (the converged solution). Errors are given as % of each load's
amplitude (half its peak-to-peak range).
"""

import math

from airfoil_ros.model import simulate
from airfoil_ros.motion import build_motion
import numpy as np
import yaml

LOADS = ('cn', 'cm', 'cc', 'cd')
# Time [ns] the offline solutions run before the first compared stamp (the lags'
# initial condition decays below 1e-12 of the loads within 0.5 s at M 0.4, c 0.3 m).
WARMUP_NS = 1_000_000_000


def motion_values(path, **changes):
    """Read the motion_node parameter values of a YAML file, over the node's defaults."""
    from airfoil_ros.nodes.motion_node import motion_defaults
    values = motion_defaults()
    with open(path) as stream:
        document = yaml.safe_load(stream)
    for section in document.values():
        values.update(section.get('ros__parameters', {}))
    values.update(changes)
    return values


def commanded(values, stamps_ns, offsets_ns=0.0):
    """(alpha, q, mach) of the motion of ``values`` at ROS times ``stamps_ns`` + ``offsets_ns``.

    The integer stamps are taken relative to the motion's origin before any
    float arithmetic: a ROS time in float64 is only resolved to 256 ns.
    """
    motion = build_motion(values['motion'], values)
    since_origin = np.asarray(stamps_ns, dtype=np.int64) - values['time_origin_ns']
    return motion((since_origin + np.asarray(offsets_ns)) * 1e-9)


def offline_loads(params, values, stamps_ns, refine=1, warmup_ns=WARMUP_NS, hold='cubic'):
    """``simulate`` on exact motion samples at ``stamps_ns`` (``refine`` x finer); (N, 4).

    ``hold`` is the model's hold between samples: 'cubic' (the node's, with
    ``interpolation hermite``, its default) or 'linear'.

    The solution runs on the node's grid: every multiple of the shortest stamp
    interval (the node's period) from ``warmup_ns`` before the first stamp to the
    last, plus the stamps themselves, so that a load a listener missed does not
    make the offline step across its gap. The warm-up makes it forget its initial
    condition at ``stamps_ns`` as the live model, running since long before, has:
    without it the first milliseconds compare the live loads with the start-up
    transient of ``simulate`` (10 % of C_N, 30 % of C_M at 1 kHz).
    """
    stamps = np.asarray(stamps_ns, dtype=np.int64)
    steps = np.diff(stamps)
    period = int(steps[steps > 0].min()) if np.any(steps > 0) else 1_000_000
    lead = warmup_ns // period
    count = (stamps[-1] - stamps[0]) // period + 1
    grid = np.union1d(stamps[0] + period * np.arange(-lead, count, dtype=np.int64), stamps)
    n = grid.size
    fine = np.interp(np.arange((n - 1) * refine + 1) / refine, np.arange(n),
                     (grid - grid[0]).astype(float))
    alpha, q, mach = commanded(values, grid[0], fine)
    loads = np.column_stack(simulate(params, fine * 1e-9, alpha, q, mach,
                                     hold=hold))[::refine]
    return loads[np.searchsorted(grid, stamps)]


def reference_loads(params, values, stamps_ns):
    """Return the converged solution at ``stamps_ns``: ``offline_loads`` refined 16 times."""
    return offline_loads(params, values, stamps_ns, refine=16)


def errors_percent(loads, reference, skip=0):
    """{load: (rms, max)} of ``loads - reference`` as % of the reference amplitude."""
    out = {}
    for column, name in enumerate(LOADS):
        truth = reference[skip:, column]
        amplitude = 0.5 * np.ptp(truth)
        difference = loads[skip:, column] - truth
        out[name] = (100.0 * math.sqrt(np.mean(difference ** 2)) / amplitude,
                     100.0 * np.max(np.abs(difference)) / amplitude)
    return out


def beyond_limit(loads, inputs, limit_ns):
    """Return which loads' instants lay further than ``limit_ns`` past the newest sample.

    The newest sample received before each load's tick: ``loads`` and ``inputs``
    are columns of the node's log (``bag.columns``), the loads' stamps (their
    instants) and log times (their ticks), the samples' stamps and receive
    times. The node holds such instants: no extrapolation reaches them.
    """
    known = np.searchsorted(inputs.log_ns, loads.log_ns, side='left') - 1
    return loads.stamp_ns - inputs.stamp_ns[known.clip(0)] > limit_ns


def plot_live_offline(path, stamps_ns, live, offline, seconds):
    """Plot the last ``seconds`` of C_N and C_M, live and offline, and their difference."""
    import matplotlib
    matplotlib.use('Agg')
    from matplotlib import pyplot
    t = (np.asarray(stamps_ns) - stamps_ns[0]) * 1e-9
    shown = t >= t[-1] - seconds
    figure, axes = pyplot.subplots(4, 1, figsize=(9, 9), sharex=True)
    for row, (column, label) in enumerate(((0, 'C_N'), (1, 'C_M'))):
        axis = axes[2 * row]
        axis.plot(t[shown], live[shown, column], label='live')
        axis.plot(t[shown], offline[shown, column], '--', label='offline')
        axis.set_ylabel(label)
        axis.legend(loc='upper right')
        amplitude = 0.5 * np.ptp(offline[:, column])
        difference = axes[2 * row + 1]
        difference.plot(t[shown], 100.0 * (live[shown, column] - offline[shown, column])
                        / amplitude, color='tab:red')
        difference.set_ylabel(f'{label} live - offline\n[% of amplitude]')
    axes[-1].set_xlabel('time [s]')
    for axis in axes:
        axis.grid(True)
    figure.tight_layout()
    figure.savefig(path, dpi=90)
    pyplot.close(figure)


def discretization_figures(params, mach, k, rate_hz, cycles=20):
    """C_N and C_M of ``simulate`` at ``rate_hz`` against the closed form, harmonic pitch.

    Pitch about c/4 at reduced frequency ``k``, sampled at ``rate_hz`` from
    equilibrium; the first harmonic of the last two cycles against
    ``frequency_response``. Returns samples a cycle and {load: (phase error
    [deg], amplitude error [%])}.
    """
    from airfoil_ros.model import frequency_response
    speed = mach * params.speed_of_sound
    omega = 2.0 * k * speed / params.chord
    t = np.arange(0.0, cycles * 2 * math.pi / omega, 1.0 / rate_hz)
    alpha = 0.01 * np.sin(omega * t)
    q = 0.01 * omega * np.cos(omega * t) * params.chord / speed
    loads = simulate(params, t, alpha, q, mach)
    last = t > t[-1] - 2 * 2 * math.pi / omega
    basis = np.column_stack([np.cos(omega * t[last]), np.sin(omega * t[last]),
                             np.ones(np.count_nonzero(last))])
    exact = frequency_response(params, mach, np.array(k), 'pitch')
    figures = {}
    for name, series, closed in (('cn', loads.cn, exact[0]), ('cm', loads.cm, exact[1])):
        (c, s, _), *_ = np.linalg.lstsq(basis, series[last], rcond=None)
        got = (c - 1j * s) / (-1j * 0.01)      # per radian of alpha = Im(e^{i w t})
        figures[name] = (math.degrees(np.angle(got / closed)),
                         100.0 * (abs(got) / abs(closed) - 1.0))
    return 2 * math.pi / omega * rate_hz, figures
