# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""MCAP logging in rosbag2's format: round trips, crash safety, replay and play."""

import math
import os
from pathlib import Path
import signal
import subprocess
import sys
import time

from airfoil_ros.bag.columns import scan
from airfoil_ros.bag.play import _events as play_events
from airfoil_ros.bag.reader import (
    BagReadWarning, file_summary, is_being_written, mcap_files, read_messages, read_metadata,
)
from airfoil_ros.bag.record import airloads_message, log_topics
from airfoil_ros.bag.reindex import reindex
from airfoil_ros.bag.replay import compare, read_recording
from airfoil_ros.bag.rosbag2 import canonical_cdr, message_definition, TemplateSerializer
from airfoil_ros.bag.writer import BagWriter
from airfoil_ros.nodes.parameters import defaults as parameters_defaults
from airfoil_ros.tools.cli import main as cli_main
from mcap.reader import make_reader
import numpy as np
import pytest
import rclpy
import rclpy.executors
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile
from rclpy.serialization import deserialize_message
from rig import full_disk_rig, Rig
from rosbags.highlevel import AnyReader
from rosbags.typesys import get_typestore, Stores
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64
import yaml

BAGS = Path(__file__).resolve().parent.parent / 'bags'
BIN = os.path.dirname(sys.executable)


def _record(tmp_path, name='run', ticks=80, **overrides):
    """Drive a node under sim time and log it; return the log's path and the outputs."""
    path = tmp_path / f'{name}.mcap'
    rig = Rig(mcap_path=str(path), **overrides)
    outputs = []
    try:
        for k in range(ticks):
            rig.send(alpha=0.04 * math.sin(0.2 * k), q=0.002 * math.cos(0.2 * k),
                     mach=0.45 + 0.05 * math.sin(0.05 * k))
            outputs.append(rig.tick())
        rig.latest_diagnostics()
    finally:
        rig.close()
    return path, outputs


def test_node_log_round_trips_through_two_readers(tmp_path):
    path, outputs = _record(tmp_path)
    ours = [(topic, stamp, message) for topic, stamp, message in read_messages(path)]
    airloads = [m for topic, _, m in ours if topic == '/airloads']
    # (the diagnostics jump at the end adds one multi-period tick)
    assert [list(m.position) for m in airloads[:len(outputs)]] == [
        list(o.values()) for o in outputs]
    with AnyReader([path]) as reader:
        theirs = [(c.topic, t, reader.deserialize(raw, c.msgtype))
                  for c, t, raw in reader.messages()]
        types = {c.topic: c.msgtype for c in reader.connections}
    assert types == {'/alpha': 'std_msgs/msg/Float64', '/q': 'std_msgs/msg/Float64',
                     '/mach': 'std_msgs/msg/Float64', '/airloads': 'sensor_msgs/msg/JointState',
                     '/diagnostics': 'diagnostic_msgs/msg/DiagnosticArray',
                     '/wrench': 'geometry_msgs/msg/WrenchStamped'}
    assert sorted((t, s) for t, s, _ in ours) == sorted((t, s) for t, s, _ in theirs)
    rosbags_airloads = [m for topic, _, m in sorted(theirs, key=lambda x: x[1])
                        if topic == '/airloads']
    for mine, other in zip(airloads, rosbags_airloads):
        np.testing.assert_array_equal(mine.position, other.position)
        assert (mine.header.stamp.sec, mine.header.stamp.nanosec) == (
            other.header.stamp.sec, other.header.stamp.nanosec)


def test_file_follows_rosbag2_mcap_conventions(tmp_path):
    path, _ = _record(tmp_path, ticks=10)
    with open(path, 'rb') as stream:
        reader = make_reader(stream)
        header = reader.get_header()
        summary = reader.get_summary()
        metadata = {record.name: record.metadata for record in reader.iter_metadata()}
    assert header.profile == 'ros2'
    assert summary.statistics.message_count == sum(summary.statistics.channel_message_counts
                                                   .values()) > 0
    assert summary.chunk_indexes and all(c.compression == 'zstd'
                                         for c in summary.chunk_indexes)
    for schema in summary.schemas.values():
        assert schema.encoding == 'ros2msg'
        assert schema.data.decode() == message_definition(schema.name)
    joint = next(s for s in summary.schemas.values() if s.name == 'sensor_msgs/msg/JointState')
    assert ('\n' + '=' * 80 + '\nMSG: std_msgs/Header\n') in joint.data.decode()
    assert '\nMSG: builtin_interfaces/Time\n' in joint.data.decode()
    for channel in summary.channels.values():
        assert channel.message_encoding == 'cdr'
        qos = yaml.safe_load(channel.metadata['offered_qos_profiles'])
        assert qos[0]['reliability'] in ('reliable', 'best_effort') and 'deadline' in qos[0]
        assert channel.metadata['topic_type_hash'].startswith('RIHS01_')
    bag = yaml.safe_load(metadata['rosbag2']['serialized_metadata'])
    assert bag['version'] == 9 and bag['storage_identifier'] == 'mcap'
    counts = {t['topic_metadata']['name']: t['message_count']
              for t in bag['topics_with_message_count']}
    by_channel = {summary.channels[i].topic: n
                  for i, n in summary.statistics.channel_message_counts.items()}
    # (MCAP statistics omit channels without messages; rosbag2's metadata lists them)
    assert {topic: n for topic, n in counts.items() if n} == by_channel
    assert set(counts) == {channel.topic for channel in summary.channels.values()}
    assert bag['message_count'] == summary.statistics.message_count
    assert 'airfoil_ros' in metadata and 'airfoil_params' in metadata['airfoil_ros']


def test_folder_mode_writes_metadata_yaml_like_ros2_bag_record(tmp_path):
    rig = Rig(mcap_path=str(tmp_path))
    try:
        rig.send(alpha=0.01, q=0.0, mach=0.4)
        for _ in range(5):
            rig.tick()
    finally:
        rig.close()
    folder, = [p for p in tmp_path.iterdir() if p.is_dir()]
    info = yaml.safe_load((folder / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert info['relative_file_paths'] == [f'{folder.name}_0.mcap']
    assert (folder / info['relative_file_paths'][0]).exists()
    assert mcap_files(folder) == [folder / f'{folder.name}_0.mcap']
    counts = {t['topic_metadata']['name']: t['message_count']
              for t in info['topics_with_message_count']}
    assert counts['/airloads'] == 5
    with AnyReader([folder]) as reader:                  # rosbags reads the bag folder
        assert sum(1 for c, _, _ in reader.messages() if c.topic == '/airloads') == 5


def test_replay_of_a_fresh_recording_is_exact(tmp_path):
    path, _ = _record(tmp_path)
    recording, _, errors = compare(path)
    assert len(recording.stamps_ns) == 81         # 80 ticks and the diagnostics jump
    for name, (largest, rms) in errors.items():
        assert largest <= 1e-12 and rms <= 1e-12, name


def test_replay_follows_resets_and_parameter_changes(tmp_path):
    path = tmp_path / 'changes.mcap'
    rig = Rig(mcap_path=str(path), initial='rest')
    try:
        for k in range(60):
            rig.send(alpha=0.03 + 0.01 * math.sin(0.3 * k), q=0.0, mach=0.5)
            rig.tick()
            if k == 20:
                assert rig.reset().success
            if k == 40:
                assert rig.node.set_parameters([Parameter('x_ac', value=0.2)])[0].successful
    finally:
        rig.close()
    recording, _, errors = compare(path)
    assert len(recording.resets) == 1 and len(recording.configs) == 2
    assert max(largest for largest, _ in errors.values()) <= 1e-12


@pytest.mark.parametrize('bag', sorted(BAGS.glob('*.mcap')), ids=lambda p: p.stem)
def test_sample_bags_replay_to_the_current_model(bag):
    recording, _, errors = compare(bag)
    assert len(recording.stamps_ns) > 50
    assert max(largest for largest, _ in errors.values()) <= 1e-9
    with AnyReader([bag]) as reader:             # an independent decoder takes every message
        assert {c.topic for c in reader.connections} >= {'/alpha', '/q', '/mach', '/airloads'}
        decoded = [(c.topic, reader.deserialize(raw, c.msgtype))
                   for c, _, raw in reader.messages()]
        assert len(decoded) == reader.message_count == 4 * len(recording.stamps_ns)
    positions = np.array([m.position for topic, m in decoded if topic == '/airloads'])
    np.testing.assert_array_equal(positions, recording.values)


def test_template_serializer_matches_rclpy():
    scalar = TemplateSerializer(Float64(), lambda m, v: setattr(m, 'data', v[0]), 1)
    for value in (0.0, -1.5, 1e-300, math.pi):
        assert scalar((value,)) == canonical_cdr(Float64(data=value))
        assert deserialize_message(scalar((value,)), Float64).data == value
    loads = TemplateSerializer(airloads_message(0, ()), lambda m, v: setattr(
        m, 'position', list(v)), 7, stamped=True)
    values = (0.1, -0.2, 0.3, 1.4, -0.05, 0.06, 0.007)
    stamp = 1_797_000_000_123_456_789
    message = airloads_message(stamp, values)
    assert deserialize_message(loads(values, stamp), JointState) == message
    assert len(loads(values, stamp)) == len(canonical_cdr(message))
    typestore = get_typestore(Stores.ROS2_JAZZY)           # an independent CDR decoder
    decoded = typestore.deserialize_cdr(loads(values, stamp), 'sensor_msgs/msg/JointState')
    assert tuple(decoded.position) == values and list(decoded.name) == list(message.name)


def _start(name, *ros_args):
    return subprocess.Popen([os.path.join(BIN, name), '--ros-args', *ros_args],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


@pytest.mark.parametrize('how', ('SIGKILL-node', 'SIGKILL-group', 'SIGTERM'))
def test_killed_node_leaves_a_readable_file(tmp_path, how):
    path = tmp_path / 'killed.mcap'
    node = subprocess.Popen([os.path.join(BIN, 'airloads_node'), '--ros-args', '-p',
                             f'mcap_path:={path}', '-p', 'log_flush_period:=0.2'],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            start_new_session=True)        # its own group, with the writer
    motion = _start('motion_node')
    try:
        deadline = time.monotonic() + 30
        while time.monotonic() < deadline:
            time.sleep(0.2)
            if path.exists() and path.stat().st_size > 50_000:
                break
        time.sleep(2.0)
        if how == 'SIGKILL-group':
            os.killpg(node.pid, signal.SIGKILL)            # node and writer process die
        else:
            node.send_signal(signal.SIGKILL if how == 'SIGKILL-node' else signal.SIGTERM)
        killed_at = time.time_ns()
        node.communicate(timeout=15)
    finally:
        motion.send_signal(signal.SIGINT)
        motion.communicate(timeout=15)
    if how != 'SIGKILL-group':                             # the writer finishes the file
        deadline = time.monotonic() + 15
        while file_summary(path) is None and time.monotonic() < deadline:
            time.sleep(0.1)
    messages = list(read_messages(path))
    airloads = [stamp for topic, stamp, _ in messages if topic == '/airloads']
    # (a count, not a rate: the loaded 2-core VM ran this node at ~100 Hz at times)
    assert len(airloads) > 100
    summary = file_summary(path)
    names = [name for name, _ in read_metadata(path)]
    assert 'airfoil_ros' in names
    lost = (killed_at - airloads[-1]) * 1e-9
    if how == 'SIGKILL-group':
        assert summary is None                             # readable up to the last chunk
        assert lost < 0.2 + 0.5, lost                      # a flush period and a bit
        target, counts, skipped = reindex(path, tmp_path / 'copy')   # what rosbags needs
        assert skipped == 0 and sum(counts.values()) == len(messages)
        with AnyReader([tmp_path / 'copy']) as reader:
            assert reader.message_count == len(messages)
            assert sum(1 for c, _, _ in reader.messages() if c.topic == '/airloads') == len(
                airloads)
    else:
        assert summary is not None and summary.statistics.message_count == len(messages)
        assert names[-1] == 'rosbag2'
        assert lost < 0.1, lost                            # only what was not yet sent
    if how == 'SIGTERM':
        assert node.returncode == 0


def test_unwritable_log_path_keeps_the_node_streaming(tmp_path):
    blocker = tmp_path / 'file'
    blocker.write_text('not a folder')
    rig = Rig(mcap_path=str(blocker / 'run.mcap'))
    try:
        rig.send(alpha=0.02, q=0.0, mach=0.4)
        assert rig.tick() is not None
        assert rig.tick() is not None
        status, values = rig.latest_diagnostics()
        assert status.level == status.ERROR
        assert 'logging failed' in status.message and 'cannot write' in values['logger']
    finally:
        rig.close()


def test_play_drives_a_node_whose_output_matches_the_recording(tmp_path):
    recorded, _ = _record(tmp_path, name='source', ticks=60)
    replay_path = tmp_path / 'played.mcap'
    # Reliable inputs: an exact replay needs every sample (best effort, the default,
    # may drop some on a loaded machine).
    node = _start('airloads_node', '-p', 'use_sim_time:=true', '-p',
                  f'mcap_path:={replay_path}', '-p', 'input_reliability:=reliable')
    try:
        time.sleep(2.0)
        play = subprocess.run([os.path.join(BIN, 'airfoil-ros'), 'play', str(recorded),
                               '--clock', '--rate', '0.05'], capture_output=True, text=True,
                              timeout=120)
        assert play.returncode == 0, play.stderr
        time.sleep(0.5)
    finally:
        node.send_signal(signal.SIGINT)
        node.communicate(timeout=15)
    source = read_recording(recorded)
    played = read_recording(replay_path)
    common, mine, theirs = np.intersect1d(source.stamps_ns, played.stamps_ns,
                                          return_indices=True)
    assert len(common) >= 55
    # (play says when a tick's loads did not come before the inputs after it went out)
    np.testing.assert_allclose(played.values[theirs], source.values[mine], rtol=0, atol=1e-9,
                               err_msg=play.stdout)


def test_write_error_is_reported_and_streaming_goes_on(tmp_path):
    rig = full_disk_rig(tmp_path / 'full.mcap')
    try:
        for k in range(600):                           # values that do not compress away
            rig.send(alpha=0.02 * math.sin(1.7 * k * k), q=0.0, mach=0.4)
            assert rig.tick() is not None
        rig.spin_for(0.3)                              # the writer flushes and fails
        assert rig.tick() is not None
        status, values = rig.latest_diagnostics()
        assert status.level == status.ERROR
        assert 'File too large' in values['logger'], values['logger']
    finally:
        rig.close()
    # The partial file reads up to where the writes failed (issue 11, defect 10).
    with pytest.warns(BagReadWarning, match='full.mcap: could not read the last'):
        airloads = [stamp for topic, stamp, _ in read_messages(tmp_path / 'full.mcap')
                    if topic == '/airloads']
    assert 0 < len(airloads) < 600


def test_a_node_logging_to_an_existing_file_keeps_it_and_says_where_it_logs(tmp_path, capfd):
    # Issue 11, defect 5: an existing mcap_path was overwritten without a word.
    earlier, _ = _record(tmp_path, name='run', ticks=30)
    kept = earlier.read_bytes()
    capfd.readouterr()
    rig = Rig(mcap_path=str(earlier))
    try:
        rig.send(alpha=0.02, q=0.0, mach=0.4)
        for _ in range(5):
            rig.tick()
        status, values = rig.latest_diagnostics()
    finally:
        rig.close()
    notice = f'{earlier} exists: not overwritten, logging to {tmp_path / "run_1.mcap"} instead'
    assert earlier.read_bytes() == kept
    assert notice in values['logger']                       # in diagnostics
    assert f'[airloads_node]: {notice}' in capfd.readouterr().err   # and in the ROS log
    assert len(read_recording(tmp_path / 'run_1.mcap').stamps_ns) >= 5


# --- replay of the stamped input modes ----------------------------------------------

START_NS = 1_000_000_000
INPUT_MODES = {
    'stamped': {'input_mode': 'stamped', 'input_delay': 1.5e-3},
    'stamped-derivative-q': {'input_mode': 'stamped', 'input_delay': 1.5e-3,
                             'q_source': 'derivative'},
    'joint_states': {'input_mode': 'joint_states', 'input_delay': 1.5e-3,
                     'plunge_joint': 'plunge', 'pitch_axis': 0.5},
    'joint_states-no-velocity': {'input_mode': 'joint_states', 'input_delay': 1e-3,
                                 'plunge_joint': 'plunge', 'mach': 0.45},
    'joint_states-wait': {'input_mode': 'joint_states', 'input_delay': 1e-3,
                          'plunge_joint': 'plunge', 'mach': 0.45, 'underrun_policy': 'wait'},
}


def _sample_message(mode, t, velocities=True):
    if mode == 'stamped':
        return ['alpha', 'q', 'mach'], [0.03 + 0.05 * math.sin(60 * t),
                                        0.004 * math.cos(60 * t), 0.45 + 0.02 * t], []
    joints = [0.05 * math.sin(60 * t), 0.002 * math.cos(60 * t)]
    rates = [3.0 * math.cos(60 * t), -0.12 * math.sin(60 * t)]
    return ['pitch', 'plunge', 'wheel'], joints + [7.0], (rates + [0.0]) if velocities else []


def _record_samples(path, overrides, ticks=100, namespace=None):
    """Log a sim-time run fed by a 500 Hz sender with a 6-tick outage, a reset and rate changes.

    Returns the node's underrun count and its Stepper's counts.
    """
    rig = Rig(mcap_path=str(path), namespace=namespace, **overrides)
    mode = overrides['input_mode']
    velocities = 'no-velocity' not in str(path)
    delay = round(overrides['input_delay'] * 1e9)
    waits = overrides.get('underrun_policy') == 'wait'
    stamps = START_NS + 300_000 + np.arange(200) * 2_000_000
    sent = 0
    try:
        rig.set_clock(START_NS)
        if mode == 'joint_states' and 'mach' not in overrides:
            rig.send(mach=0.45)
        for k in range(ticks):
            tick = rig.now_ns + rig.node.config.period_ns
            outage = 40 <= k < 46
            while not outage and stamps[sent] <= tick - 100_000:
                t = (stamps[sent] - START_NS) * 1e-9
                rig.send_sample(mode if mode == 'joint_states' else 'inputs', int(stamps[sent]),
                                *_sample_message(mode, t, velocities))
                sent += 1
            rig.tick(expect_output=tick - delay >= stamps[0] and not (
                waits and tick - delay > stamps[sent - 1]))
            if k == 30:
                assert rig.node.set_parameters([Parameter('rate_hz', value=2000.0)])[0].successful
            if k == 55:
                assert rig.reset().success
            if k == 70:
                assert rig.node.set_parameters([Parameter('rate_hz', value=500.0)])[0].successful
        return rig.node._inputs.aligned.underruns, dict(rig.node.stepper.counts)
    finally:
        rig.close()


@pytest.mark.parametrize('name', sorted(INPUT_MODES))
def test_replay_reruns_interpolation_kinematics_and_underruns_of_every_mode(tmp_path, name):
    overrides = INPUT_MODES[name]
    path = tmp_path / f'{name}.mcap'
    underruns, counts = _record_samples(path, overrides)
    recording, _, errors = compare(path)
    if overrides.get('underrun_policy', 'extrapolate') == 'extrapolate':   # the default
        assert counts['extrapolated'] >= 6 and counts['corrections'] >= 1, counts
    assert recording.mode == overrides['input_mode']
    assert underruns >= 6                       # the outage, at least
    assert len(recording.configs) == 3 and len(recording.resets) == 1
    delay = round(overrides['input_delay'] * 1e9)
    late = recording.loads_stamps_ns < recording.stamps_ns - delay
    if overrides.get('underrun_policy') == 'wait':     # the outage's instants, stepped late
        assert np.count_nonzero(late) >= 6
        assert np.all(np.diff(recording.loads_stamps_ns) > 0)
    else:
        assert not np.any(late)
    assert np.all(recording.loads_stamps_ns <= recording.stamps_ns - delay)
    assert set(np.diff(recording.loads_stamps_ns)) >= {500_000, 1_000_000, 2_000_000}
    assert set(errors) == {'alpha', 'q', 'mach', 'cn', 'cm', 'cc', 'cd'}
    for load, (largest, rms) in errors.items():
        assert largest <= 1e-12 and rms <= 1e-12, (load, largest)


def test_replay_finds_a_namespaced_node(tmp_path):
    path = tmp_path / 'wing1.mcap'
    _record_samples(path, INPUT_MODES['joint_states'], ticks=40, namespace='/wing1')
    recording, _, errors = compare(path)
    assert recording.topic == '/wing1/airloads'
    assert max(largest for largest, _ in errors.values()) <= 1e-12
    assert compare(path, '/wing1')[0].topic == '/wing1/airloads'
    with pytest.raises(ValueError, match='no airloads topic under /wing2'):
        compare(path, '/wing2')


def test_real_time_rate_changes_up_and_down_replay_exactly(tmp_path):
    path = tmp_path / 'rates.mcap'
    rig = Rig(sim_time=False, mcap_path=str(path))
    try:
        count = [0]

        def drive(seconds):
            end = time.monotonic() + seconds
            while time.monotonic() < end:          # inputs that change all the time
                count[0] += 1
                rig.inputs['alpha'].publish(Float64(data=0.05 * math.sin(count[0] * 0.01)))
                rig.inputs['q'].publish(Float64(data=0.001 * math.cos(count[0] * 0.01)))
                rig.inputs['mach'].publish(Float64(data=0.4))
                rig.executor.spin_once(timeout_sec=0.001)
        drive(0.3)
        for rate in (2000.0, 500.0, 1000.0):
            assert rig.node.set_parameters([Parameter('rate_hz', value=rate)])[0].successful
            drive(0.3)
    finally:
        rig.close()
    recording, _, errors = compare(path)
    assert len(recording.configs) == 4
    steps = set(np.diff(recording.stamps_ns).tolist())
    assert {500_000, 1_000_000, 2_000_000} <= steps
    for load, (largest, _) in errors.items():
        assert largest <= 1e-12, (load, largest)


def _cli(*argv):
    from airfoil_ros.tools.cli import main
    return main(list(argv))


def test_replay_fails_on_a_non_finite_recorded_load(tmp_path, capsys):
    from airfoil_ros.tools.validate import cases
    case = cases.rotor_case(0.2)
    case.loads.cm[50] = math.nan
    path = cases.write_case_bag(str(tmp_path / 'nan.mcap'), case)
    assert _cli('replay', str(path)) == 1
    assert 'FAIL: 1 non-finite values in the recording' in capsys.readouterr().err


@pytest.mark.parametrize('tolerance', ('nan', '-1e-9', 'inf'))
def test_replay_refuses_a_tolerance_that_is_not_finite_and_positive(tmp_path, capsys,
                                                                    tolerance):
    from airfoil_ros.tools.validate import cases
    path = cases.write_case_bag(str(tmp_path / 'ok.mcap'), cases.rotor_case(0.1))
    assert _cli('replay', str(path), f'--tolerance={tolerance}') == 2
    assert f'--tolerance = {float(tolerance)}: expected a finite number >= 0' in (
        capsys.readouterr().err)


def _writer(path, topics=('/alpha', '/q', '/mach')):
    writer = BagWriter(path, log_topics(topics, '/airloads', QoSProfile(depth=10)))
    assert writer.open() is None, writer.error
    return writer


def test_one_pass_reads_the_topics_chosen_by_the_metadata_before_them(tmp_path):
    path = tmp_path / 'run.mcap'
    writer = _writer(path)
    writer.put_metadata('airfoil_ros', {'input_mode': 'topics'})
    for i in range(1, 301):
        writer.put('/alpha', i * 1000, 0.001 * i)
        writer.put('/mach', i * 1000 + 1, 0.4)
    writer.close()
    chosen = []

    def select(topic, schema, metadata):
        chosen.append((topic, [dict(data) for _, data in metadata]))
        return topic == '/alpha' and metadata[0][1]['input_mode'] == 'topics'

    found = scan(path, select)
    assert set(found.columns) == {'/alpha'}
    np.testing.assert_allclose(found.columns['/alpha'].position[:, 0],
                               0.001 * np.arange(1, 301), rtol=0, atol=1e-15)
    assert found.types['/alpha'] == found.types['/mach'] == 'std_msgs/msg/Float64'
    assert set(found.types) == found.topics >= {'/alpha', '/mach', '/airloads'}
    # Each channel is chosen once, with the metadata written before its first message.
    assert sorted(topic for topic, _ in chosen) == sorted(found.topics)
    assert all(metadata[:1] == [{'input_mode': 'topics'}] for _, metadata in chosen)


def test_an_existing_log_is_never_overwritten(tmp_path):
    path = tmp_path / 'run.mcap'
    path.write_bytes(b'an earlier log')
    writer = _writer(path)
    writer.put('/alpha', 5, 0.25)
    writer.close()
    assert path.read_bytes() == b'an earlier log'
    assert writer.file_path == tmp_path / 'run_1.mcap'
    assert writer.notice == (f'{path} exists: not overwritten, logging to '
                             f'{tmp_path / "run_1.mcap"} instead')
    assert writer.notice in writer.status()
    assert [(t, m.data) for t, _, m in read_messages(writer.file_path)] == [('/alpha', 0.25)]


def test_a_second_writer_to_the_same_file_is_told_and_logs_elsewhere(tmp_path):
    path = tmp_path / 'shared.mcap'
    first, second = _writer(path), _writer(path)
    try:
        assert first.file_path == path and is_being_written(path)
        assert second.file_path == tmp_path / 'shared_1.mcap'
        assert 'being written by another process' in second.notice
        for k in range(50):
            first.put('/alpha', k, float(k))
            second.put('/alpha', k, -float(k))
    finally:
        first.close()
        second.close()
    assert not is_being_written(path)
    for file_path, sign in ((path, 1.0), (tmp_path / 'shared_1.mcap', -1.0)):
        with AnyReader([file_path]) as reader:               # both files are whole
            values = [reader.deserialize(raw, c.msgtype).data
                      for c, _, raw in reader.messages()]
        assert values == [sign * k for k in range(50)]


def test_tools_tell_a_file_still_being_written(tmp_path, capsys):
    writer = _writer(tmp_path / 'live.mcap')
    try:
        assert cli_main(['info', str(writer.file_path)]) == 2        # nothing on disk yet
        assert 'live.mcap is being written and holds no whole record yet' in (
            capsys.readouterr().err)
        writer.put('/alpha', 5, 0.25)
        writer.kick()
        deadline = time.monotonic() + 10
        while writer.file_path.stat().st_size < 100 and time.monotonic() < deadline:
            time.sleep(0.05)                       # until its first chunk is out (1 s)
        assert cli_main(['info', str(writer.file_path)]) == 0
        assert 'live.mcap: being written (a writer process holds its lock)' in (
            capsys.readouterr().out)
        assert cli_main(['reindex', str(writer.file_path)]) == 2
        assert 'is being written by another process: reindex it once its writer has stopped' in (
            capsys.readouterr().err)
    finally:
        writer.close()
    assert not (tmp_path / 'live_reindexed').exists()


def test_bag_folders_are_unique_within_one_second(tmp_path):
    writers = [_writer(tmp_path) for _ in range(3)]
    for writer in writers:
        writer.close()
    folders = [writer.folder for writer in writers]
    assert len(set(folders)) == 3 and all(f.parent == tmp_path for f in folders)
    for writer in writers:
        info = yaml.safe_load((writer.folder / 'metadata.yaml').read_text())
        assert info['rosbag2_bagfile_information']['relative_file_paths'] == [
            writer.file_path.name]


def test_one_schema_per_type_and_an_empty_bag_starts_at_int64_max(tmp_path):
    writer = _writer(tmp_path / 'empty.mcap')
    writer.close()
    with open(writer.file_path, 'rb') as stream:
        reader = make_reader(stream)
        schemas = sorted(s.name for s in reader.get_summary().schemas.values())
        metadata = {r.name: r.metadata for r in reader.iter_metadata()}
    assert schemas == ['sensor_msgs/msg/JointState', 'std_msgs/msg/Float64']
    bag = yaml.safe_load(metadata['rosbag2']['serialized_metadata'])
    assert bag['starting_time']['nanoseconds_since_epoch'] == 2 ** 63 - 1
    assert bag['duration']['nanoseconds'] == 0 and bag['message_count'] == 0


def _namespaced_bag(path, namespaces=('/wing1',)):
    """Write inputs, stamped JointState inputs and ticks under ``namespaces``."""
    qos = QoSProfile(depth=10)
    topics = {}
    for space in namespaces:
        topics.update(log_topics({f'{space}/alpha': Float64, f'{space}/inputs': JointState},
                                 f'{space}/airloads', qos))
    writer = BagWriter(path, topics)
    assert writer.open() is None, writer.error
    for k in range(20):
        tick = 2_000_000_000 + k * 1_000_000
        for space in namespaces:
            writer.put(f'{space}/alpha', tick - 1000, 0.01 * k)
            sample = JointState(name=['alpha', 'mach'], position=[0.01 * k, 0.4])
            sample.header.stamp.sec, sample.header.stamp.nanosec = 7, 1000 * k   # sender clock
            writer.put(f'{space}/inputs', tick - 500, sample)
            writer.put(f'{space}/airloads', tick, (tick, (0.0,) * 7))
    writer.close()
    return writer.file_path


def test_play_publishes_the_inputs_of_a_namespaced_bag_with_their_stamps(tmp_path):
    # Issue 11, defect 12: a bag recorded under __ns:=/wing1 had "none of the topics".
    path = _namespaced_bag(tmp_path / 'wing.mcap')
    context = rclpy.Context()
    rclpy.init(context=context)
    node = rclpy.create_node('play_listener', context=context)
    received = {'alpha': [], 'inputs': []}
    qos = QoSProfile(depth=100)
    node.create_subscription(Float64, '/wing1/alpha', received['alpha'].append, qos)
    node.create_subscription(JointState, '/wing1/inputs', received['inputs'].append, qos)
    executor = rclpy.executors.SingleThreadedExecutor(context=context)
    executor.add_node(node)
    play = subprocess.Popen([os.path.join(BIN, 'airfoil-ros'), 'play', str(path), '--rate',
                             '0.2'], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 60
        while play.poll() is None and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)
        for _ in range(20):
            executor.spin_once(timeout_sec=0.05)
        out, err = play.communicate(timeout=30)
    finally:
        executor.shutdown()
        node.destroy_node()
        context.try_shutdown()
    assert play.returncode == 0, err
    assert 'playing 40 messages' in out and 'Traceback' not in err
    assert [m.data for m in received['alpha']] == [0.01 * k for k in range(20)]
    assert [(m.header.stamp.sec, m.header.stamp.nanosec) for m in received['inputs']] == [
        (7, 1000 * k) for k in range(20)]                  # the recorded CDR, as it was
    assert list(received['inputs'][3].name) == ['alpha', 'mach']


def test_play_chooses_among_namespaces_only_when_told(tmp_path, capsys):
    path = _namespaced_bag(tmp_path / 'two.mcap', namespaces=('/wing1', '/wing2'))
    assert cli_main(['play', str(path)]) == 2
    assert ('has input topics under several namespaces (/wing1, /wing2): choose one with '
            '--namespace') in capsys.readouterr().err
    assert cli_main(['play', str(path), '--namespace', 'wing3']) == 2
    assert ('has no input topics under the namespace /wing3 (it has them under: /wing1, '
            '/wing2)') in capsys.readouterr().err
    events = play_events(path, clock=True, namespace='wing2')
    assert {topic for _, topic, *_ in events} == {'/wing2/alpha', '/wing2/inputs',
                                                  '/wing2/airloads'}
    assert len(events) == 60 and [e[0] for e in events] == sorted(e[0] for e in events)


def _wrench_log(path, extra_stamps):
    """Write a topics-mode log of 20 ticks and their wrenches, and wrenches at ``extra_stamps``."""
    from airfoil_ros.bag.record import run_metadata
    from airfoil_ros.model import AirfoilParams, Model
    from airfoil_ros.model.loads import section_wrench
    params = AirfoilParams()
    writer = BagWriter(path, log_topics(('/alpha', '/q', '/mach'), '/airloads', QoSProfile(
        depth=10), '/wrench'), queue_size=1000)
    assert writer.open() is None
    values = dict(parameters_defaults(), density=1.2, span=0.5)
    writer.put_metadata('airfoil_ros', run_metadata(params, 1000.0, 'steady', 'topic', values))
    model = Model(params, 1e-3)
    wrenches = {}
    for k in range(20):
        stamp = START_NS + k * 1_000_000
        inputs = (0.02 + 0.001 * k, 0.001, 0.4)
        loads = model.step(*inputs)
        writer.put('/airloads', stamp, (stamp, inputs + tuple(loads)))
        wrenches[stamp] = section_wrench(loads.cn, loads.cc, loads.cm, 0.4,
                                         params.speed_of_sound, 1.2, params.chord, 0.5)
        writer.put('/wrench', stamp, (stamp, wrenches[stamp]))
    for stamp in extra_stamps:
        writer.put('/wrench', stamp, (stamp, wrenches[START_NS]))
    writer.close(timeout=60)
    return path


def test_defect17_09_replay_of_a_cut_log_with_the_wrench_logged(tmp_path):
    # The cut kept the wrench of a step whose airloads message it lost: replay passes.
    path = _wrench_log(tmp_path / 'cut.mcap', [START_NS + 20 * 1_000_000])
    recording, _, errors = compare(path)
    assert len(recording.stamps_ns) == 20
    assert errors['wrench'][0] <= 1e-9 and max(e for e, _ in errors.values()) <= 1e-9
    # A wrench inside the run without its step is still an error.
    inside = _wrench_log(tmp_path / 'inside.mcap', [START_NS + 5 * 1_000_000 + 1])
    with pytest.raises(ValueError, match='has no airloads tick'):
        compare(inside)


def test_defect17_11_a_parameter_change_does_not_log_the_stall_table_again(tmp_path):
    # The stall model's table is stored once (the run's first record); each parameter
    # change logs a record that refers to it, and the replay takes it from there.
    table = Path(__file__).resolve().parent.parent / 'config' / 'airfoils' / 'naca0012.yaml'
    path = tmp_path / 'stall.mcap'
    rig = Rig(stall_table=str(table), mcap_path=str(path))
    try:
        for k in range(60):
            rig.send(alpha=math.radians(12 + 8 * math.sin(0.1 * k)), q=0.0, mach=0.3)
            rig.tick()
            if k % 20 == 10:
                assert rig.node.set_parameters([Parameter('density', value=1.0 + k)])[
                    0].successful
    finally:
        rig.close()
    records = [data for name, data in read_metadata(path) if name == 'airfoil_ros']
    assert len(records) == 4
    first, *changes = records
    assert len(first['stall_params']) > 2000                      # the table, whole
    for record in changes:
        assert 'stall_params' not in record and record['stall_params_from_tick_ns'] == '0'
        assert sum(len(value) for value in record.values()) < len(first['stall_params'])
    _, _, errors = compare(path)
    for name, (largest, _) in errors.items():
        assert largest <= 1e-12, (name, largest)
