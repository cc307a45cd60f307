# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""airloads_node with ``stall_table``: the stall model live, logged and replayed."""

import json
import math
from pathlib import Path

from airfoil_ros.bag.record import AIRLOADS_FIELDS
from airfoil_ros.bag.replay import compare, read_recording
from airfoil_ros.model.stall import simulate_stall, STALL_FIELDS, StallParams
from airfoil_ros.motion import build_motion, frame_motion, MCALISTER_FRAMES
from airfoil_ros.nodes.motion_node import motion_defaults
import numpy as np
import pytest
from rig import Rig

TABLE = Path(__file__).resolve().parent.parent / 'config' / 'airfoils' / 'naca0012.yaml'
MACH = 0.3


def deep_stall_inputs(rig, ticks):
    """12 +- 10 deg at k = 0.1 (McAlister 10022's motion) at the node's rate and chord."""
    params = rig.node.config.airfoil
    speed = MACH * params.speed_of_sound
    omega = 2 * 0.1 * speed / params.chord
    t = np.arange(ticks) / rig.node.config.rate_hz
    alpha = math.radians(12) + math.radians(10) * np.sin(omega * t)
    q = math.radians(10) * omega * np.cos(omega * t) * params.chord / speed
    return t, alpha, q


def run(rig, alpha, q):
    for a, b in zip(alpha, q):
        rig.send(alpha=a, q=b, mach=MACH)
        rig.tick()
    return np.array([m.position for m in rig.airloads[-len(alpha):]])


def test_stalled_run_is_the_offline_solution_and_replays_exactly(tmp_path):
    path = tmp_path / 'stall.mcap'
    rig = Rig(stall_table=str(TABLE), mcap_path=str(path))
    try:
        t, alpha, q = deep_stall_inputs(rig, 150)
        values = run(rig, alpha, q)
        assert list(rig.airloads[-1].name) == list(AIRLOADS_FIELDS + STALL_FIELDS)
        loads, states = simulate_stall(rig.node.config.airfoil, rig.node.config.stall, t,
                                       alpha, q, MACH, states=True)
        for column, expected in zip(range(3, 7), loads):
            np.testing.assert_allclose(values[:, column], expected, rtol=0, atol=1e-9)
        np.testing.assert_allclose(values[:, 7], states['f_lagged'], rtol=0, atol=1e-9)
        np.testing.assert_allclose(values[:, 8], states['cn_vortex'], rtol=0, atol=1e-9)
        assert states['cn_vortex'].max() > 0.1          # the vortex is in the published run
        _, diagnostics = rig.latest_diagnostics()
        assert int(diagnostics['stall_onsets']) >= 1
        assert int(diagnostics['alpha_beyond_table_ticks']) == 0   # 2..22 deg: in the table
        assert 'alpha_beyond_attached_ticks' not in diagnostics    # no 15 deg warning
    finally:
        rig.close()
    _, replayed, errors = compare(path)
    assert len(replayed) >= 150
    for name, (largest, _) in errors.items():
        assert largest <= 1e-12, (name, largest)


def static_table_text():
    """Return the shipped table file without what airfoil-ros calibrate appended to it."""
    lines = TABLE.read_text().splitlines()
    end = next((i for i, line in enumerate(lines) if line.startswith('# --- written by')),
               len(lines))
    return '\n'.join(lines[:end]) + '\n'


def test_a_bag_replays_with_the_stall_constants_it_ran_with(tmp_path):
    # Issue 16 item 5: a table's stall_constants (what airfoil-ros calibrate writes) run
    # live, are logged whole, and the replay uses the logged ones after the file changed.
    constants = {'t_p': 2.2, 'reattach_delay_deg': 4.0, 'onset_delay_deg': 2.0,
                 'rate_saturation': 0.02}
    table = tmp_path / 'fitted.yaml'
    table.write_text(static_table_text() + 'stall_constants: ' + json.dumps(constants) + '\n')
    path = tmp_path / 'fitted.mcap'
    rig = Rig(stall_table=str(table), mcap_path=str(path))
    try:
        ran = rig.node.config.stall
        assert all(getattr(ran, name) == value for name, value in constants.items())
        _, alpha, q = deep_stall_inputs(rig, 150)
        run(rig, alpha, q)
    finally:
        rig.close()
    table.write_text(static_table_text())           # the file changes after the run
    logged = StallParams.from_dict(json.loads(read_recording(path).configs[0][1]
                                              ['stall_params']))
    assert logged.constants() == ran.constants()
    _, replayed, errors = compare(path)
    assert len(replayed) >= 150
    for name, (largest, _) in errors.items():
        assert largest <= 1e-12, (name, largest)


def test_alpha_beyond_the_table_is_counted():
    rig = Rig(stall_table=str(TABLE))
    try:
        rig.send(alpha=math.radians(35.0), q=0.0, mach=MACH)
        rig.tick()
        _, diagnostics = rig.latest_diagnostics()
        assert int(diagnostics['alpha_beyond_table_ticks']) >= 1
    finally:
        rig.close()


@pytest.mark.parametrize('name', sorted(MCALISTER_FRAMES))
def test_motion_frame_preset_is_the_frame_motion(name):
    values = motion_defaults()
    values['frame'] = name
    motion = build_motion('pitch', values)
    mach, mean_deg, amplitude_deg, k = MCALISTER_FRAMES[name]
    assert motion == frame_motion(name)
    alpha, q, machs = motion(np.array([0.0, math.pi / (2 * motion.omega)]))
    assert math.degrees(alpha[0]) == pytest.approx(mean_deg, abs=1e-12)
    assert math.degrees(alpha[1]) == pytest.approx(mean_deg + amplitude_deg, abs=1e-12)
    assert motion.omega * motion.chord / (2 * mach * motion.speed_of_sound) == pytest.approx(k)
    assert machs[0] == mach
    # q = alpha_dot c / V at the mean angle: amplitude * 2 k
    assert q[0] == pytest.approx(math.radians(amplitude_deg) * 2 * k, rel=1e-12)


def test_unknown_frame_is_rejected():
    with pytest.raises(ValueError, match=r"frame = '999' is not one of"):
        frame_motion('999')
