# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""``airfoil-ros calibrate``: fit the stall constants to measured loops, cross-validated.

The arguments are in ``airfoil_ros.tools.calibrate`` (``add_parser``).

Reads frames (McAlister CSVs or time-series CSVs, or folders of them), fits the named
constants of ``StallParams`` (``airfoil_ros.model.calibration``), measures each frame's
held-out error by k-fold cross-validation by frame, prints a table of every frame
(attached model, before, after, held-out) and writes the static table with a
``stall_constants`` block: a file that loads as the airloads node's ``stall_table``
as it is, with the exact command in its header. Nothing is written unless everything
succeeded (the files are written beside their targets, then renamed over them).
"""

from datetime import datetime, timezone
import os
from pathlib import Path
import shlex
import sys
import tempfile

from airfoil_ros.model import calibration as cal
from airfoil_ros.model.stall import CONSTANT_NAMES, load_stall_params, StallParams
from airfoil_ros.tools.validate.stall_cases import data_path
import numpy as np

# Everything from this line on in a table file is what an earlier calibrate wrote.
MARKER = '# --- written by airfoil-ros calibrate (everything below) ---'
HEADER_PREFIX = '# calibrate: '


def _pairs(items, option, convert):
    out = {}
    for item in items:
        name, sep, value = item.partition('=')
        if not sep or not name:
            raise cal.CalibrationError(f'{option} {item!r}: expected NAME=VALUE')
        try:
            out[name] = convert(value)
        except ValueError as error:
            raise cal.CalibrationError(f'{option} {item!r}: {error}') from error
    return out


def _bounds(text):
    low, sep, high = text.partition(':')
    if not sep:
        raise ValueError('expected LOW:HIGH')
    return float(low), float(high)


def frame_paths(items):
    """Expand folders to their sorted *.csv files; keep files as given."""
    paths = []
    for item in items:
        path = Path(item)
        if path.is_dir():
            found = sorted(path.glob('*.csv'))
            if not found:
                raise cal.CalibrationError(f'{path}: a folder without .csv frame files')
            paths.extend(found)
        elif path.exists():
            paths.append(path)
        else:
            raise cal.CalibrationError(f'{path}: no such frame file or folder')
    return paths


def command_line(args):
    """Return the canonical command of ``args`` (every option explicit)."""
    words = ['airfoil-ros', 'calibrate', *args.frames, '--table', args.table, '--free',
             *args.free]
    for item in args.set:
        words += ['--set', item]
    for item in args.bounds:
        words += ['--bounds', item]
    if args.weights:
        words += ['--weights', *args.weights]
    if args.objective != 'squares':
        words += ['--objective', args.objective]
    words += ['--folds', str(args.folds), '--seed', str(args.seed)]
    if args.mach_window:
        words += ['--mach-window', *(f'{v:g}' for v in args.mach_window)]
    words += ['--cycles', str(args.cycles), '--samples-per-cycle', str(args.samples_per_cycle),
              '--max-evaluations', str(args.max_evaluations), '--tolerance',
              f'{args.tolerance:g}']
    if args.restarts:
        words += ['--restarts', str(args.restarts)]
    words += ['--out', args.out]
    if args.plot:
        words += ['--plot', args.plot]
    return shlex.join(words)


def _progress(label):
    def show(evaluation, cost, elapsed):
        print(f'  {label}: evaluation {evaluation:3d}, cost {cost:.6f}, {elapsed:6.1f} s',
              flush=True)
    return show


def _pair(errors):
    return f"{errors['lift']:.3f} / {errors['cm']:.4f}"


def summary_lines(frames, attached, after, held_out):
    """Median / worst C_L and C_M rms of the stall and attached frames, as lines."""
    lines = []
    for label, chosen in (('stall frames', [f for f in frames if cal.reaches_stall(f)]),
                          ('attached frames', [f for f in frames if not cal.reaches_stall(f)])):
        if not chosen:
            continue
        for name, errors in (('attached model', attached), ('training', after),
                             ('held-out', held_out)):
            if errors is None:
                continue
            cl = [errors[f.name]['lift'] for f in chosen]
            cm = [errors[f.name]['cm'] for f in chosen]
            lines.append(f'{label} ({len(chosen)}), {name}: C_L rms median {np.median(cl):.3f}'
                         f' worst {max(cl):.3f}; C_M rms median {np.median(cm):.4f} worst '
                         f'{max(cm):.4f}')
        if held_out is not None:
            worse = [f.name for f in chosen if held_out[f.name]['lift']
                     > attached[f.name]['lift'] + (0.0 if label == 'stall frames' else 0.01)]
            limit = 'attached model' if label == 'stall frames' else 'attached model + 0.01'
            lines.append(f'{label}: held-out C_L worse than the {limit}: '
                         f'{", ".join(worse) if worse else "none"}')
    return lines


def _table_text(path):
    text = Path(path).read_text()
    lines = text.splitlines()
    if MARKER in lines:
        lines = lines[:lines.index(MARKER)]
    return '\n'.join(line for line in lines if not line.startswith(HEADER_PREFIX)).rstrip()


def table_file_text(args, table_text, stall, free, frames, rows, summary, sampling, weights):
    """Return the YAML the command writes: header, the table as given, the constants."""
    import yaml
    date = datetime.now(timezone.utc).strftime('%Y-%m-%d %H:%M UTC')
    header = [f'{HEADER_PREFIX}stall constants fitted {date} by', f'{HEADER_PREFIX}  '
              + command_line(args)] + [f'{HEADER_PREFIX}{line}' for line in summary]
    record = {
        'command': command_line(args), 'date': date, 'free': list(free),
        'start': {name: getattr(stall['start'], name) for name in CONSTANT_NAMES},
        'bounds': {name: list(stall['bounds'][name]) for name in free},
        'weights': weights, 'cycles': sampling.cycles, 'per_cycle': sampling.per_cycle,
        'tolerance': args.tolerance, 'objective': args.objective, 'restarts': args.restarts,
        'folds': args.folds,
        'seed': args.seed,
        'cost': stall['cost'],
        'frames': {name: {key: [float(v) for v in values] for key, values in row.items()}
                   for name, row in rows.items()},
    }
    block = yaml.safe_dump({'stall_constants': stall['fitted'].constants(),
                            'calibration': record}, sort_keys=False, width=100,
                           default_flow_style=None)
    return '\n'.join(header) + '\n' + table_text + '\n' + MARKER + '\n' + block


def _write_atomically(files):
    """Write every {path: writer(temp path)} to a temporary file, then rename all."""
    temporary = {}
    try:
        for path, write in files.items():
            handle, name = tempfile.mkstemp(dir=Path(path).resolve().parent,
                                            prefix=f'.{Path(path).name}.',
                                            suffix=Path(path).suffix)
            os.close(handle)
            temporary[path] = name
            write(name)
        for path, name in temporary.items():
            os.replace(name, path)
    finally:
        for name in temporary.values():
            if os.path.exists(name):
                os.unlink(name)


def plot_loops(path, frames, before, after, sampling):
    """Write a PNG grid of C_L loops: data points, the model before and after the fit."""
    import matplotlib
    matplotlib.use('Agg')
    from matplotlib import pyplot
    columns = 8
    rows = -(-len(frames) // columns)
    figure, axes = pyplot.subplots(rows, columns, figsize=(2.6 * columns, 2.3 * rows),
                                   squeeze=False)
    for axis in axes.flat[len(frames):]:
        axis.set_visible(False)
    for axis, frame in zip(axes.flat, frames):
        phase = np.linspace(0.0, 360.0, 361)
        probe = cal.Frame(frame.name, frame.mach, frame.chord, frame.speed_of_sound,
                          frame.lift, {'lift': (phase, phase)}, motion=frame.motion,
                          t=frame.t, alpha=frame.alpha)
        x_data, y_data = frame.series['lift']
        if frame.motion is not None:
            m = frame.motion

            def angle(p, m=m):
                return m.mean_deg + m.amplitude_deg * np.sin(np.radians(p))
        else:
            t, alpha = frame.t, np.degrees(frame.alpha)
            phase = t

            def angle(x, t=t, alpha=alpha):
                return np.interp(x, t, alpha)
            probe = cal.Frame(frame.name, frame.mach, frame.chord, frame.speed_of_sound,
                              frame.lift, {'lift': (t, t)}, t=t, alpha=frame.alpha)
        axis.plot(angle(x_data), y_data, 'k.', markersize=2)
        for stall, style in ((before, 'b-'), (after, 'r-')):
            axis.plot(angle(phase), cal.frame_curves(probe, stall, sampling)['lift'], style,
                      linewidth=0.8)
        axis.set_title(f'{frame.name}: {frame.describe()}', fontsize=6)
        axis.tick_params(labelsize=6)
    figure.suptitle('C_L against alpha [deg]: data (points), before (blue), after (red)')
    figure.tight_layout()
    figure.savefig(path, dpi=80)
    pyplot.close(figure)


def _pool_runner(jobs):
    if jobs == 1:
        return None, None
    from multiprocessing import get_context
    pool = get_context('fork').Pool(jobs)
    return pool, pool.map


def calibrate(args):
    """Run the command (see the module docstring); return the exit code."""
    if args.table is None:
        args.table = str(data_path('airfoils', 'naca0012.yaml', kind='config'))
    if args.out is None or not args.out.endswith(('.yaml', '.yml')):
        raise cal.CalibrationError(f'--out {args.out}: the table file must be .yaml or .yml')
    if args.folds == 1 or args.folds < 0:
        raise cal.CalibrationError(f'--folds {args.folds}: expected 0 (none) or k >= 2')
    if args.cycles < 2 or args.samples_per_cycle < 50:
        raise cal.CalibrationError(f'--cycles {args.cycles} --samples-per-cycle '
                                   f'{args.samples_per_cycle}: expected >= 2 and >= 50')
    starts = _pairs(args.set, '--set', float)
    bounds = _pairs(args.bounds, '--bounds', _bounds)
    weights = _pairs(args.weights or [], '--weights', float) or dict(cal.DEFAULT_WEIGHTS)
    table_params = load_stall_params(args.table)
    unknown = sorted(set(starts) - set(CONSTANT_NAMES))
    if unknown:
        raise cal.CalibrationError(f'--set {unknown[0]}: unknown constant: expected one of '
                                   f'{", ".join(CONSTANT_NAMES)}')
    start = StallParams(table_params.table, **starts)
    frames, skipped = [], []
    for path in frame_paths(args.frames):
        frame = cal.load_frame(path)
        low, high = frame.mach_span
        if args.mach_window and not (args.mach_window[0] <= low and high
                                     <= args.mach_window[1]):
            skipped.append(frame.name)
            continue
        table_low, table_high = table_params.table.mach_range
        if not args.mach_window and not table_low <= low <= high <= table_high:
            raise cal.CalibrationError(
                f'{frame.name}: Mach {low:g}' + (f'-{high:g}' if high > low else '')
                + f" lies outside the table's Mach range "
                f'[{table_low:g}, {table_high:g}]: leave such frames out with --mach-window '
                f'{table_low:g} {table_high:g}, or give a --table that covers them')
        frames.append(frame)
    if skipped:
        print(f'{len(skipped)} frames outside Mach {args.mach_window[0]:g}-'
              f'{args.mach_window[1]:g} left out: {" ".join(skipped)}')
    if args.folds > len(frames):
        raise cal.CalibrationError(f'--folds {args.folds}: more folds than the {len(frames)} '
                                   'frames')
    sampling = cal.Sampling(args.cycles, args.samples_per_cycle)
    options = {'free': tuple(args.free), 'bounds': bounds or None, 'weights': weights,
               'sampling': sampling, 'max_evaluations': args.max_evaluations,
               'tolerance': args.tolerance, 'objective': args.objective,
               'restarts': args.restarts}
    cal.check_free(args.free, bounds, start)
    print(f'{len(frames)} frames; fitting {", ".join(args.free)} from '
          + ', '.join(f'{n} {getattr(start, n):g}' for n in args.free))
    fit = cal.calibrate(frames, start, progress=_progress('fit on all frames'), **options)
    print(f'fit: {fit.message} after {fit.evaluations} evaluations, {fit.jacobians} '
          'Jacobians: ' + ', '.join(f'{n} {v:.4g}' for n, v in fit.constants.items()))
    held_out = None
    if args.folds:
        pool, runner = _pool_runner(args.jobs)
        try:
            print(f'cross-validation: {args.folds} folds by frame (seed {args.seed})',
                  flush=True)
            folds = cal.cross_validate(frames, start, k=args.folds, seed=args.seed, run=runner,
                                       **options)
        finally:
            if pool is not None:
                pool.close()
        for i, (fold, fitted) in enumerate(zip(folds.folds, folds.calibrations), 1):
            print(f'  fold {i}: held out {" ".join(fold)}; '
                  + ', '.join(f'{n} {v:.4g}' for n, v in fitted.constants.items()))
        held_out = folds.held_out
    attached = {f.name: cal.frame_errors(f, None, sampling) for f in frames}
    print('| frame | conditions | attached | before | after | held-out |  (C_L / C_M rms)')
    print('|---|---|---|---|---|---|')
    rows = {}
    for frame in frames:
        name = frame.name
        row = {'attached': attached[name], 'before': fit.before[name], 'after': fit.after[name]}
        if held_out is not None:
            row['held_out'] = held_out[name]
        rows[name] = {key: (errors['lift'], errors['cm']) for key, errors in row.items()}
        print(f'| {name} | {frame.describe()} | ' + ' | '.join(_pair(e) for e in row.values())
              + (' |' if held_out is not None else ' | - |'))
    summary = summary_lines(frames, attached, fit.after, held_out)
    for line in summary:
        print(line)
    text = table_file_text(args, _table_text(args.table),
                           {'start': start, 'fitted': fit.stall, 'bounds': fit.bounds,
                            'cost': fit.cost}, fit.free, frames, rows, summary, sampling,
                           weights)
    files = {args.out: lambda name: Path(name).write_text(text)}
    if args.plot:
        files[args.plot] = lambda name: plot_loops(name, frames, start, fit.stall, sampling)
    _write_atomically(files)
    load_stall_params.cache_clear()
    check = load_stall_params(str(Path(args.out)))
    if check.constants() != fit.stall.constants():
        print(f'{args.out} does not load back to the fitted constants', file=sys.stderr)
        return 2
    print(f'wrote {args.out}' + (f' and {args.plot}' if args.plot else ''))
    return 0
