# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The airfoil-ros command line, run in process on real files."""

import csv
from pathlib import Path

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
    assert 'all cases passed' in capsys.readouterr().out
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
