# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The airfoil-ros command line, run in process on real files."""

import csv
from pathlib import Path
import re

from airfoil_ros.bag.replay import read_recording
from airfoil_ros.model import AirfoilParams, frequency_response
from airfoil_ros.tools.cli import main
from airfoil_ros.tools.validate import cases
import numpy as np
import pytest

BAGS = Path(__file__).resolve().parent.parent / 'bags'


def test_freq_table_csv_and_plot(tmp_path, capsys):
    table, plot = tmp_path / 'freq.csv', tmp_path / 'freq.png'
    assert main(['freq', '--mach', '0.5', '--k', '0.05', '0.1', '--csv', str(table),
                 '--plot', str(plot)]) == 0
    rows = list(csv.DictReader(table.open()))
    cn, cm = frequency_response(AirfoilParams(), 0.5, np.array([0.05, 0.1]))
    np.testing.assert_allclose([float(r['cn_amplitude']) for r in rows], np.abs(cn),
                               rtol=1e-12)
    np.testing.assert_allclose([float(r['cm_phase_deg']) for r in rows],
                               np.degrees(np.angle(cm)), rtol=1e-12)
    assert plot.stat().st_size > 10_000 and plot.read_bytes()[:4] == b'\x89PNG'
    assert '0.0500' in capsys.readouterr().out


def test_freq_rejects_a_bad_mach(capsys):
    assert main(['freq', '--mach', '1.2']) == 2
    assert 'mach = 1.2 is outside the valid range' in capsys.readouterr().err


def test_replay_passes_on_a_sample_bag_and_fails_on_a_tampered_one(tmp_path, capsys):
    assert main(['replay', str(BAGS / 'fig8_pitch.mcap'), '--plot',
                 str(tmp_path / 'replay.png')]) == 0
    assert 'PASS' in capsys.readouterr().out
    case = cases.fig7_plunge()
    case.loads = case.loads._replace(cm=case.loads.cm + 1e-6)   # a wrong C_M
    tampered = cases.write_case_bag(tmp_path / 'tampered.mcap', case)
    assert main(['replay', str(tampered)]) == 1
    captured = capsys.readouterr()
    assert 'FAIL: max error 1.000e-06' in captured.err
    assert main(['replay', str(tmp_path / 'missing.mcap')]) == 2


def test_info_lists_topics_and_parameters(capsys):
    assert main(['info', str(BAGS / 'fig9_ramp_0.01.mcap')]) == 0
    out = capsys.readouterr().out
    assert '/airloads' in out and 'sensor_msgs/msg/JointState' in out
    assert 'chord = 0.3' in out and 'rosbag2 metadata record: present' in out


def test_validate_writes_bags_and_plots_and_passes(tmp_path, capsys):
    assert main(['validate', '--out', str(tmp_path)]) == 0
    assert 'all validation cases passed' in capsys.readouterr().out
    names = [case.name for case in cases.all_cases()]
    assert sorted(p.stem for p in tmp_path.glob('*.mcap')) == sorted(names)
    assert len(names) >= 10 and all((tmp_path / f'{name}.png').exists() for name in names)
    assert main(['validate', '--out', str(tmp_path)]) == 0     # again: its own bags replaced
    assert sorted(p.stem for p in tmp_path.glob('*.mcap')) == sorted(names)


@pytest.mark.parametrize('name', ('fig7_plunge', 'fig8_pitch', 'fig9_ramp_0.01'))
def test_sample_bags_are_the_current_validation_cases(name, tmp_path):
    # The shipped bags are regression data: the cases still produce the same inputs.
    case = {c.name: c for c in cases.all_cases()}[name]
    recorded = read_recording(BAGS / f'{name}.mcap')
    np.testing.assert_allclose(recorded.values[:, 0], case.alpha, rtol=0, atol=1e-15)
    np.testing.assert_allclose(recorded.values[:, 3], case.loads.cn, rtol=0, atol=1e-9)


# --- issue 18 item 7: the CLI defects seen as a new user ------------------------------------

def test_defect18_7_replay_and_info_take_several_bags(tmp_path, capfd):
    bags = [str(BAGS / 'fig8_pitch.mcap'), str(BAGS / 'fig7_plunge.mcap')]
    assert main(['replay', *bags]) == 0
    out = capfd.readouterr().out
    assert out.count('PASS: max error') == 2 and all(f'{bag}: ' in out for bag in bags)
    assert main(['info', *bags]) == 0
    assert capfd.readouterr().out.count('files: ') == 2
    # One bad bag: stated in one line, the others still run, the exit code is the worst.
    missing = str(tmp_path / 'missing.mcap')
    assert main(['replay', missing, bags[0]]) == 2
    captured = capfd.readouterr()
    assert f'airfoil-ros replay: {missing} does not exist' in captured.err
    assert 'PASS: max error' in captured.out
    # One plot file cannot hold several replays: refused before any is run.
    assert main(['replay', *bags, '--plot', str(tmp_path / 'x.png')]) == 2
    assert 'one plot file for 2 bags' in capfd.readouterr().err


def test_defect18_7_info_into_a_closed_pipe_ends_quietly():
    # `airfoil-ros info bag | head -1`: the reader goes away before the output is written.
    import os
    import subprocess
    import sys
    tool = os.path.join(os.path.dirname(sys.executable), 'airfoil-ros')
    process = subprocess.Popen([tool, 'info', str(BAGS / 'fig8_pitch.mcap')],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    process.stdout.close()                   # before the tool has started: no reader left
    err = process.stderr.read().decode()
    assert process.wait(timeout=60) == 141   # 128 + SIGPIPE, as cat or ls
    assert err == ''


def _metadata_bag(path, node_parameters, inputs=None):
    """Write a bag of one tick whose run metadata has ``node_parameters`` (and ``inputs``)."""
    from dataclasses import asdict
    import json
    from airfoil_ros.bag.record import log_topics, run_metadata
    from airfoil_ros.bag.writer import BagWriter
    from rclpy.qos import QoSProfile
    writer = BagWriter(path, log_topics(['/joint_states'], '/airloads', QoSProfile(depth=10)))
    assert writer.open() is None
    record = run_metadata(AirfoilParams(), 1000.0, 'steady', 'topic', node_parameters)
    if inputs is not None:           # the validated InputConfig, as the node logs it
        record['input_config'] = json.dumps(asdict(inputs))
    writer.put_metadata('airfoil_ros', record)
    writer.put('/airloads', 1_000_000, (1_000_000, (0.1, 0.0, 0.4, 0.6, -0.01, 0.06, 0.01)))
    writer.close(timeout=60)
    return writer.file_path


@pytest.mark.parametrize('changes, expected', [
    ({'input_mode': 'joint_states', 'input_delay': 0.002, 'underrun_policy': 'wait',
      'interpolation': 'hermite'},
     'inputs joint_states (q from the joint velocities), input_delay 0.002 s, '
     'underrun_policy wait, interpolation hermite'),
    ({'input_mode': 'stamped', 'input_delay': 0.005, 'q_source': 'derivative'},
     'inputs stamped (q from the derivative of alpha), input_delay 0.005 s'),
    ({'input_mode': 'topics'}, "inputs topics (q from the 'q' topic)"),
    ({'input_mode': 'joint_states'},
     'inputs joint_states (q from the joint velocities), input_delay 0.002 s, '
     'underrun_policy extrapolate (extrapolation prediction), interpolation hermite'),
], ids=('joint_states', 'stamped-derivative', 'topics', 'defaults'))
@pytest.mark.parametrize('logged', (False, True), ids=('parameters', 'input-config'))
def test_defect18_7_info_names_the_input_path(tmp_path, capfd, changes, expected, logged):
    # `info` said "q from topic" for a joint_states bag and showed neither the input mode
    # nor the delay. Both the logged InputConfig and (older logs) the parameters give it.
    from airfoil_ros.nodes.parameters import defaults, input_config
    values = {**defaults(), **changes}
    bag = _metadata_bag(tmp_path / 'run.mcap', values,
                        input_config(values, AirfoilParams()) if logged else None)
    assert main(['info', str(bag)]) == 0
    out = capfd.readouterr().out
    assert expected in out, out
    assert 'q from topic,' not in out


def test_defect18_7_replay_plot_is_against_the_stamps(tmp_path):
    # Loads published late (underrun_policy wait) are logged later than their stamps:
    # the plot is against the stamps, where a log-time axis drew kinks.
    from dataclasses import replace
    from airfoil_ros.bag.replay import compare
    from airfoil_ros.tools.bags import plot_replay
    recording, replayed, _ = compare(BAGS / 'fig8_pitch.mcap')
    assert recording.loads_stamps_ns is not None
    late = np.zeros(len(recording.stamps_ns), dtype=np.int64)
    late[100:200] = np.arange(100, 0, -1) * 100_000          # a burst published late
    logged_late = replace(recording, stamps_ns=recording.stamps_ns + late)
    times = plot_replay(tmp_path / 'replay.png', logged_late, replayed)
    stamps = recording.loads_stamps_ns
    np.testing.assert_allclose(times, (stamps - stamps[0]) * 1e-9, rtol=0, atol=1e-12)
    assert (tmp_path / 'replay.png').read_bytes()[:4] == b'\x89PNG'


def test_defect18_7_validate_frames_ends_with_the_verdict_its_exit_code_gives(tmp_path,
                                                                              capsys):
    # `validate --frames` exited 1 after printing "all cases passed": the last line is
    # now the one verdict; the exit code is 1 only when a validation case failed (the
    # stall model's accuracy targets are reported on that line, met or not).
    status = main(['validate', '--frames', '--out', str(tmp_path)])
    output = capsys.readouterr().out.strip().splitlines()
    last, bad = output[-1], [line for line in output if line.lstrip().startswith('NOT MET')]
    if status == 0:
        assert last.startswith('all validation cases passed; '), last
    else:
        assert status == 1 and last.endswith(': exit 1') and 'cases failed' in last, last
    missed = re.search(r'; (\d+) accuracy targets of the stall model not met', last)
    if missed:
        assert int(missed.group(1)) == len(bad), output
    else:
        assert last.endswith('every accuracy target of the stall model met'), last


# --- issue 17 #14: flutter --section reads what section_node reads ---------------------------

def _section_file(tmp_path, **changes):
    import yaml
    from airfoil_ros.tools.processes import config_file
    document = yaml.safe_load(config_file('sections/hodges_pierce.yaml').read_text())
    text = yaml.safe_dump(document)
    for name, value in changes.items():          # written as text: the file a user writes
        text = '\n'.join(f'    {name}: {value}' if line.strip().startswith(f'{name}:')
                         else line for line in text.splitlines()) + '\n'
    path = tmp_path / 'section.yaml'
    path.write_text(text)
    return path


def test_defect17_14_flutter_section_bad_yaml_is_one_line(tmp_path, capsys):
    path = tmp_path / 'bad.yaml'
    path.write_text('/**:\n  ros__parameters:\n    mu: [20\n')
    assert main(['flutter', '--section', str(path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f'airfoil-ros flutter: {path}: not valid YAML: ')
    assert 'internal error' not in err and len(err.strip().splitlines()) == 1


@pytest.mark.parametrize('changes, status, expected', [
    ({'density': '1e-3'}, 0, 'rho = 0.001 kg/m^3'),        # YAML 1.2 float, as rcl reads it
    ({'mu': '20'}, 0, 'mu = 20,'),                          # an integer, widened
    ({'density': '-1.0'}, 2, 'density = -1.0'),            # section_node's own limit
], ids=('density-1e-3', 'integer-mu', 'negative-density'))
def test_defect17_14_flutter_accepts_what_section_node_accepts(tmp_path, capsys, changes,
                                                               status, expected):
    path = _section_file(tmp_path, **changes)
    assert main(['flutter', '--section', str(path)]) == status
    captured = capsys.readouterr()
    assert expected in (captured.out if status == 0 else captured.err)


def test_bench_reaches_the_wing_benchmarks(capsys):
    assert main(['bench', '--wing-tick', '--sections', '3', '--repeats', '1']) == 0
    rows = [line.split() for line in capsys.readouterr().out.splitlines()]
    row = next(row for row in rows if row and row[0] == '3')
    parts, total = [float(value) for value in row[1:-1]], float(row[-1])
    # The total is the sum of the parts it lists, each a CPU time > 0.
    assert all(part > 0 for part in parts)
    assert total == pytest.approx(sum(parts), rel=0.02, abs=0.3)


def test_bench_extrapolation_names_a_missing_log(tmp_path, capsys):
    assert main(['bench', '--extrapolation', str(tmp_path / 'none.mcap')]) == 2
    assert 'none.mcap does not exist' in capsys.readouterr().err


def test_calibrate_names_the_option_that_leaves_out_a_frame_beyond_the_table(tmp_path,
                                                                             capsys):
    frames = Path(__file__).resolve().parent.parent / 'data' / 'mcalister1982'
    out = tmp_path / 'fit.yaml'
    assert main(['calibrate', str(frames / 'frame_8019.csv'), '--out', str(out)]) == 2
    error = capsys.readouterr().err
    assert "frame_8019: Mach 0.035 lies outside the table's Mach range [0.25, 0.35]" in error
    assert '--mach-window 0.25 0.35' in error
    assert not out.exists()
