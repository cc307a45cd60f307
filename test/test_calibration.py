# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Calibration of the stall constants: synthetic recovery, folds, loaders, bad input."""

from dataclasses import replace
import math
from pathlib import Path
import re

from airfoil_ros.model import calibration as cal
from airfoil_ros.model.airfoil_table import AirfoilTable
from airfoil_ros.model.stall import StallParams
import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
FRAMES = ROOT / 'data' / 'mcalister1982'
NACA = AirfoilTable.load(ROOT / 'config' / 'airfoils' / 'naca0012.yaml')
START = StallParams(NACA)
FAST = cal.Sampling(cycles=3, per_cycle=300)
# Known constants the synthetic frames are made with (the start is StallParams' defaults).
TRUE = {'t_p': 2.6, 't_f': 5.0, 'reattach_delay_deg': 3.0}
CONDITIONS = ((12.0, 9.9, 0.1), (15.0, 5.0, 0.05), (9.0, 4.9, 0.1), (10.0, 10.0, 0.025),
              (11.0, 5.0, 0.15), (15.0, 10.0, 0.1))


def synthetic_frames(stall, noise=0.005, seed=1, conditions=CONDITIONS):
    """McAlister-like frames made by the model itself at 36 phases, plus Gaussian noise."""
    rng = np.random.default_rng(seed)
    phase = np.arange(0.0, 360.0, 10.0)
    frames = []
    for i, (mean, amplitude, k) in enumerate(conditions):
        empty = cal.Frame(f'synthetic_{i}', 0.3, 0.61, 340.0, 'cl',
                          {'lift': (phase, phase), 'cm': (phase, phase)},
                          motion=cal.Sinusoid(mean, amplitude, k))
        curves = cal.frame_curves(empty, stall, FAST)
        frames.append(replace(empty, series={
            key: (phase, curves[key] + noise * (1.0 if key == 'lift' else 0.3)
                  * rng.standard_normal(phase.size)) for key in ('lift', 'cm')}))
    return frames


def test_calibrate_recovers_known_constants_from_a_wrong_start():
    truth = replace(START, **TRUE)
    frames = synthetic_frames(truth)
    result = cal.calibrate(frames, START, free=tuple(TRUE), sampling=FAST)
    assert result.status > 0
    for name, value in TRUE.items():
        assert getattr(START, name) != pytest.approx(value, rel=0.1)     # a wrong start
        assert result.constants[name] == pytest.approx(value, rel=0.05), name
    # the fit is down to the noise: C_L rms 0.005 and C_M 0.0015 (+- sampling)
    for errors in result.after.values():
        assert errors['lift'] < 0.008 and errors['cm'] < 0.003
    assert max(e['lift'] for e in result.before.values()) > 0.03
    costs = [cost for _, cost, _ in result.history]
    assert min(costs) == pytest.approx(result.cost, rel=1e-12)
    assert result.cost < 0.1 * costs[0]


def test_rms_objective_recovers_the_constants_and_its_cost_is_the_sum_of_rms():
    # objective 'rms': the fit minimizes sum(w rms) / 2 over frames and coefficients (each
    # frame pulls alike whatever its error) and still finds the known constants.
    truth = replace(START, **TRUE)
    frames = synthetic_frames(truth)
    result = cal.calibrate(frames, START, free=tuple(TRUE), sampling=FAST, objective='rms')
    assert result.status > 0
    for name, value in TRUE.items():
        assert result.constants[name] == pytest.approx(value, rel=0.05), name
    weights = cal.DEFAULT_WEIGHTS
    total = sum(weights[key] * rms for errors in result.after.values()
                for key, rms in errors.items())
    assert result.cost == pytest.approx(0.5 * total, rel=1e-9)
    with pytest.raises(cal.CalibrationError, match=r"objective = 'median': expected one of "
                                                   r'squares, rms'):
        cal.calibrate(frames, START, free=('t_p',), sampling=FAST, objective='median')


def test_restarts_continue_the_fit_until_the_cost_stops_falling():
    # A fit stopped short (a loose tolerance) and restarted from its own result: each restart
    # starts at the previous cost, so the cost never rises, and it stops once a restart
    # gains less than the tolerance; every evaluation of every restart is in the history.
    truth = replace(START, **TRUE)
    frames = synthetic_frames(truth, conditions=CONDITIONS[:3])
    once = cal.calibrate(frames, START, free=tuple(TRUE), sampling=FAST, tolerance=1e-2)
    again = cal.calibrate(frames, START, free=tuple(TRUE), sampling=FAST, tolerance=1e-2,
                          restarts=3)
    assert again.cost <= once.cost and again.evaluations > once.evaluations
    assert len(again.history) == again.evaluations
    assert min(cost for _, cost, _ in again.history) == pytest.approx(again.cost, rel=1e-12)
    with pytest.raises(cal.CalibrationError, match=r'restarts = -1 must be an int >= 0'):
        cal.calibrate(frames, START, free=('t_p',), sampling=FAST, restarts=-1)


def test_folds_split_by_frame_each_frame_once():
    names = [f'frame_{i}' for i in range(23)]
    folds = cal.split_folds(names, 5, seed=3)
    assert sorted(n for fold in folds for n in fold) == sorted(names)
    assert sorted(len(fold) for fold in folds) == [4, 4, 4, 5, 5] or \
        sorted(len(fold) for fold in folds) == [4, 4, 5, 5, 5]
    assert folds == cal.split_folds(names, 5, seed=3)
    assert folds != cal.split_folds(names, 5, seed=4)


def test_cross_validation_measures_each_frame_with_constants_fitted_without_it():
    truth = replace(START, t_p=2.6)
    frames = synthetic_frames(truth, conditions=CONDITIONS[:4])
    result = cal.cross_validate(frames, START, k=2, seed=0, free=('t_p',), sampling=FAST)
    assert sorted(result.held_out) == sorted(f.name for f in frames)
    for fold, calibration in zip(result.folds, result.calibrations):
        assert not set(fold) & set(calibration.after)        # trained without its fold
        assert calibration.constants['t_p'] == pytest.approx(2.6, rel=0.05)
    for name, errors in result.held_out.items():
        assert errors['lift'] < 0.01, name


def test_mcalister_loader_reads_conditions_and_series():
    frame = cal.load_frame(FRAMES / 'frame_10022.csv')
    assert (frame.mach, frame.chord, frame.speed_of_sound) == (0.301, 0.61, 340.0)
    assert frame.motion == cal.Sinusoid(12.0, 9.9, 0.098)
    assert set(frame.series) == {'lift', 'cm', 'cd'}
    assert all(np.all(np.diff(x) >= 0) for x, _ in frame.series.values())
    assert cal.reaches_stall(frame)
    # the same figures as validate --frames (the same 5 cycles of 2000 samples)
    errors = cal.frame_errors(frame, START, cal.Sampling(5, 2000))
    assert errors['lift'] == pytest.approx(0.167, abs=0.0005)
    assert errors['cm'] == pytest.approx(0.043, abs=0.0005)


def test_mcalister_loader_sorts_a_digitizing_wobble():
    # frame 8019's cm_phase steps back by 0.0016 deg (within PHASE_TOLERANCE_DEG)
    frame = cal.load_mcalister(FRAMES / 'frame_8019.csv')
    assert np.all(np.diff(frame.series['cm'][0]) >= 0)


def write_timeseries(path, stall, columns='t,alpha_deg,cl,cm,cd'):
    t = np.linspace(0.0, 0.5, 2001)
    alpha = np.radians(12.0 + 8.0 * np.sin(2 * math.pi * 4.0 * t))
    series = {'lift': (t, t), 'cm': (t, t), 'cd': (t, t)}
    probe = cal.Frame('probe', 0.3, 0.61, 340.0, 'cl', series, t=t, alpha=alpha)
    curves = cal.frame_curves(probe, stall)
    rows = np.column_stack([t, np.degrees(alpha), curves['lift'], curves['cm'], curves['cd']])
    text = '# mach: 0.3\n# chord: 0.61\n# speed_of_sound: 340\n' + columns + '\n'
    text += '\n'.join(','.join(f'{v:.17g}' for v in row) for row in rows) + '\n'
    path.write_text(text)
    return curves


def test_timeseries_loader_round_trips_a_model_run(tmp_path):
    path = tmp_path / 'rig.csv'
    write_timeseries(path, START)
    frame = cal.load_frame(path)
    assert frame.motion is None and frame.mach == 0.3 and frame.lift == 'cl'
    assert set(frame.series) == {'lift', 'cm', 'cd'}
    errors = cal.frame_errors(frame, START)
    # the loader's q is a finite difference of alpha: second order in the 0.25 ms step
    assert errors['lift'] < 2e-4 and errors['cm'] < 1e-4
    assert cal.frame_errors(frame, None)['lift'] > 0.1       # and the attached model is off


MCALISTER_HEAD = ('# NACA 0012 test frame\n# chord 0.61 m, speed of sound 340 m/s, M = {mach}, '
                  'k = 0.1, alpha = 10 + 5 sin(phase) deg\nseries,x,y\n')


def mcalister_text(mach=0.3, cl_rows=None, cm=True):
    rows = cl_rows or [f'cl_phase,{p},{0.5 + 0.1 * math.sin(math.radians(p))}'
                       for p in range(0, 360, 30)]
    if cm:
        rows += [f'cm_phase,{p},0.0' for p in range(0, 360, 30)]
    return MCALISTER_HEAD.format(mach=mach) + '\n'.join(rows) + '\n'


@pytest.mark.parametrize('text, message', [
    (mcalister_text(cm=False), r'bad\.csv: no cm_phase series \(has: cl_phase\)'),
    (mcalister_text(cl_rows=['cl_phase,0,0.1', 'cl_phase,10,nan', 'cl_phase,20,0.3']),
     r'bad\.csv: line 5: cl_phase y = nan is not finite'),
    (mcalister_text(cl_rows=['cl_phase,0,0.1', 'cl_phase,20,0.2', 'cl_phase,10,0.3']),
     r'bad\.csv: line 6: cl_phase goes back from 20 to 10: its points must be sorted'),
    (mcalister_text(mach=1.2), r'bad\.csv: mach = 1\.2 must lie in \(0, 1\)'),
    ('# nothing\nseries,x,y\n', r'bad\.csv: no header line with rows under it'),
], ids=('missing-series', 'nan-row', 'unsorted-phases', 'mach-beyond-1', 'not-a-frame'))
def test_bad_frame_files_are_rejected_naming_the_file(tmp_path, text, message):
    path = tmp_path / 'bad.csv'
    path.write_text(text)
    with pytest.raises(cal.CalibrationError, match=message):
        cal.load_frame(path)


@pytest.mark.parametrize('text, message', [
    ('# mach: 0.3\n# chord: 0.61\n# speed_of_sound: 340\nt,alpha_deg,cl,cm\n0,1,0.1,0\n'
     '0.1,2,0.2,0\n0.05,3,0.3,0\n', r'rig\.csv: line 7: t = 0\.05 s does not follow 0\.1 s'),
    ('# chord: 0.61\n# speed_of_sound: 340\nt,alpha_deg,cn,cm\n0,1,0.1,0\n0.1,2,0.2,0\n'
     '0.2,3,0.3,0\n', r'rig\.csv: no "# mach: <value>" comment line'),
    ('# mach: 0.3\n# chord: 0.61\n# speed_of_sound: 340\nt,alpha_deg,cl,cm\n0,1,0.1,0\n'
     '0.1,nan,0.2,0\n', r'rig\.csv: line 6: alpha_deg = nan is not finite'),
], ids=('unsorted-time', 'no-mach', 'nan-row'))
def test_bad_timeseries_files_are_rejected_naming_the_file(tmp_path, text, message):
    path = tmp_path / 'rig.csv'
    path.write_text(text)
    with pytest.raises(cal.CalibrationError, match=message):
        cal.load_frame(path)


def test_frame_outside_the_tables_mach_range_is_rejected_naming_it():
    frame = cal.load_frame(FRAMES / 'frame_8019.csv')
    message = r"frame frame_8019: mach = 0\.035 is outside the airfoil table's Mach range"
    with pytest.raises(cal.CalibrationError, match=message):
        cal.calibrate([frame], START, free=('t_p',))


@pytest.mark.parametrize('options, message', [
    ({'free': ('t_p',), 'bounds': {'t_p': (2.0, 6.0)}},
     r't_p = 1\.7 \(the start\) lies outside its bounds \[2, 6\]'),
    ({'free': ('t_q',)}, r"free: unknown constant 't_q'"),
    ({'free': ('t_p',), 'bounds': {'t_f': (1.0, 6.0)}}, r'bounds given for t_f, which are not '
                                                        'free'),
    ({'free': ('t_p',), 'bounds': {'t_p': (3.0, 1.0)}}, r'bounds of t_p = \[3\.0, 1\.0\]'),
    ({'free': ('t_p',), 'weights': {'lift': 0.0, 'cm': 0.0}}, r'weights: at least one'),
], ids=('bound-excludes-start', 'unknown-constant', 'bound-not-free', 'reversed-bound',
        'no-weight'))
def test_bad_calibration_options_are_rejected_naming_the_constant(options, message):
    frames = synthetic_frames(START, conditions=CONDITIONS[:1])
    with pytest.raises(cal.CalibrationError, match=message):
        cal.calibrate(frames, START, sampling=FAST, **options)


def test_an_optimizer_that_does_not_converge_is_an_error():
    frames = synthetic_frames(replace(START, **TRUE), conditions=CONDITIONS[:2])
    with pytest.raises(cal.NotConvergedError, match=r'least_squares did not converge in 2 '
                                                    r'evaluations'):
        cal.calibrate(frames, START, free=tuple(TRUE), sampling=FAST, max_evaluations=2)


# --- airfoil-ros calibrate ------------------------------------------------------------------

def write_mcalister(path, frame):
    """Write a frame in the layout of data/mcalister1982 (the loader's inverse)."""
    m = frame.motion
    lines = [f'# synthetic frame {frame.name}',
             f'# chord {frame.chord} m, speed of sound {frame.speed_of_sound} m/s, M = '
             f'{frame.mach}, k = {m.k}, alpha = {m.mean_deg} + {m.amplitude_deg} sin(phase) deg',
             'series,x,y']
    for key, name in (('lift', 'cl_phase'), ('cm', 'cm_phase')):
        x, y = frame.series[key]
        lines += [f'{name},{float(a)!r},{float(b)!r}' for a, b in zip(x, y)]
    path.write_text('\n'.join(lines) + '\n')


def test_the_default_free_constants_of_the_command_are_the_modules():
    from airfoil_ros.tools.calibrate import DEFAULT_FREE
    assert DEFAULT_FREE == cal.DEFAULT_FREE


def test_calibrate_command_writes_a_stall_table_that_loads_as_it_is(tmp_path, capsys):
    from airfoil_ros.model.stall import load_stall_params
    from airfoil_ros.tools.cli import main
    truth = replace(START, t_p=2.6)
    folder = tmp_path / 'frames'
    folder.mkdir()
    for frame in synthetic_frames(truth, conditions=CONDITIONS[:4]):
        write_mcalister(folder / f'{frame.name}.csv', frame)
    out = tmp_path / 'fitted.yaml'
    table = ROOT / 'config' / 'airfoils' / 'naca0012.yaml'
    rc = main(['calibrate', str(folder), '--table', str(table), '--free', 't_p', '--folds', '2',
               '--cycles', '3', '--samples-per-cycle', '300', '--out', str(out)])
    printed = capsys.readouterr().out
    assert rc == 0, printed
    assert 'fit on all frames: evaluation   1, cost' in printed
    assert '| synthetic_0 | M 0.300, k 0.100, 12 +- 9.9 deg |' in printed
    assert 'stall frames (4), held-out: C_L rms median' in printed
    fitted = load_stall_params(str(out))                 # the node's stall_table loader
    assert fitted.t_p == pytest.approx(2.6, rel=0.05)
    assert fitted.table.to_dict()['polars'] == NACA.to_dict()['polars']
    text = out.read_text()
    assert text.startswith('# calibrate: stall constants fitted ')
    assert f'airfoil-ros calibrate {folder} --table {table} --free t_p --folds 2' in text
    # calibrating the written file again replaces the earlier block instead of adding one
    again = tmp_path / 'again.yaml'
    assert main(['calibrate', str(folder), '--table', str(out), '--free', 't_p', '--folds', '0',
                 '--cycles', '3', '--samples-per-cycle', '300', '--out', str(again)]) == 0
    assert again.read_text().count('stall_constants:') == 1
    assert load_stall_params(str(again)).t_p == pytest.approx(fitted.t_p, rel=1e-3)


@pytest.mark.parametrize('arguments, message', [
    (['{missing}'], r'no such frame file or folder'),
    (['{frame}', '--free', 't_q'], r"free: unknown constant 't_q'"),
    (['{frame}', '--bounds', 't_p=2:5', '--free', 't_p'],
     r't_p = 1\.7 \(the start\) lies outside its bounds \[2, 5\]'),
    (['{frame}', '--free', 't_p', '--max-evaluations', '1'], r'did not converge in 1 '),
    (['{frame}', '--folds', '3'], r'--folds 3: more folds than the 1 frames'),
    (['{bad}'], r'bad\.csv: no cm_phase series'),
], ids=('missing-file', 'unknown-constant', 'bound-excludes-start', 'no-convergence',
        'too-many-folds', 'missing-series'))
def test_calibrate_command_bad_input_is_one_line_rc_2_nothing_written(tmp_path, capsys,
                                                                      arguments, message):
    from airfoil_ros.tools.cli import main
    frame, bad = tmp_path / 'frame.csv', tmp_path / 'bad.csv'
    truth = replace(START, **TRUE)
    write_mcalister(frame, synthetic_frames(truth, conditions=CONDITIONS[:1])[0])
    bad.write_text(mcalister_text(cm=False))
    out, plot = tmp_path / 'out.yaml', tmp_path / 'loops.png'
    words = [a.format(missing=tmp_path / 'missing.csv', frame=frame, bad=bad)
             for a in arguments]
    folds = [] if '--folds' in words else ['--folds', '0']
    rc = main(['calibrate', *words, *folds, '--cycles', '2', '--samples-per-cycle', '100',
               '--out', str(out), '--plot', str(plot)])
    error = capsys.readouterr().err.strip().splitlines()
    assert rc == 2
    assert len(error) == 1 and error[0].startswith('airfoil-ros calibrate: '), error
    assert re.search(message, error[0]), error[0]
    assert sorted(p.name for p in tmp_path.iterdir()) == ['bad.csv', 'frame.csv']


# --- the shipped calibration (config/airfoils/naca0012.yaml) --------------------------------

SHIPPED = ROOT / 'config' / 'airfoils' / 'naca0012.yaml'


def shipped():
    """(StallParams as the node loads the shipped table, its calibration record, frames)."""
    import yaml
    from airfoil_ros.model.stall import load_stall_params
    record = yaml.safe_load(SHIPPED.read_text())['calibration']
    frames = [cal.load_frame(FRAMES / f'{name}.csv') for name in record['frames']]
    return load_stall_params(str(SHIPPED)), record, frames


def test_shipped_table_is_the_output_of_its_recorded_command():
    stall, record, frames = shipped()
    assert record['command'].startswith('airfoil-ros calibrate data/mcalister1982 ')
    assert '--out config/airfoils/naca0012.yaml' in record['command']
    assert SHIPPED.read_text().splitlines()[1] == '# calibrate:   ' + record['command']
    assert len(frames) == 57                       # the frames at M 0.25-0.31
    # every frame's training error, recomputed with the constants the node loads
    sampling = cal.Sampling(record['cycles'], record['per_cycle'])
    for frame in frames:
        errors = cal.frame_errors(frame, stall, sampling)
        after = record['frames'][frame.name]['after']
        assert errors['lift'] == pytest.approx(after[0], abs=1e-9), frame.name
        assert errors['cm'] == pytest.approx(after[1], abs=1e-9), frame.name


@pytest.mark.slow
def test_a_short_rerun_of_the_shipped_calibration_stays_at_the_shipped_constants():
    # The fast version of the shipped calibration (marked slow: about a minute): every
    # training frame, at most 30 evaluations, restarted at the shipped constants. The
    # Jacobian's steps are 1 % of each bound's span: the optimizer resolves no finer.
    stall, record, frames = shipped()
    result = cal.calibrate(frames, stall, free=record['free'], bounds=record['bounds'],
                           weights=record['weights'], sampling=cal.Sampling(
                               record['cycles'], record['per_cycle']),
                           max_evaluations=30, tolerance=record['tolerance'],
                           objective=record.get('objective', 'squares'))
    for name in record['free']:
        low, high = record['bounds'][name]
        assert result.constants[name] == pytest.approx(getattr(stall, name),
                                                       abs=0.01 * (high - low)), name
    assert record['cost'] * 0.99 <= result.cost <= record['cost'] * (1 + 1e-9)


def test_bag_loader_reads_a_balance_wrench_as_coefficients(tmp_path):
    # A bag of this project: the airloads node's own wrench topic stands in for the rig's
    # balance (WrenchStamped, density and span from the logged node parameters). The
    # frame's loads are then the model's: the model run on the frame's motion returns them.
    from rig import Rig
    path = tmp_path / 'rig.mcap'
    rig = Rig(stall_table=str(SHIPPED), mcap_path=str(path), density=1.2, span=0.5)
    try:
        rate = rig.node.config.rate_hz
        stall = rig.node.config.stall
        speed = 0.3 * rig.node.config.airfoil.speed_of_sound
        omega = 2 * 0.1 * speed / rig.node.config.airfoil.chord
        for n in range(200):
            phase = omega * n / rate
            rig.send(alpha=math.radians(12 + 10 * math.sin(phase)),
                     q=math.radians(10) * omega * math.cos(phase) * 0.61 / speed, mach=0.3)
            rig.tick()
    finally:
        rig.close()
    frame = cal.load_bag(path, '/wrench')
    assert frame.lift == 'cn' and frame.series['lift'][0].size >= 150
    assert np.ptp(frame.series['lift'][1]) > 0.5              # through stall and back
    errors = cal.frame_errors(frame, stall)
    assert errors['lift'] < 1e-9 and errors['cm'] < 1e-9
    with pytest.raises(cal.CalibrationError, match=r'rig\.mcap: no /balance messages'):
        cal.load_bag(path, '/balance')
