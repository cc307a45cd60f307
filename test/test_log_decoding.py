# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Logs of every input mode decode with an independent reader (rosbags), every topic."""

import os
import shutil
import signal
import subprocess
import sys
import time

import pytest
from rosbags.highlevel import AnyReader

BIN = os.path.dirname(sys.executable)

# (airloads_node parameters, sender executable, sender parameters)
CASES = {
    'topics-motion_node': ({'input_mode': 'topics'}, 'motion_node', {'output': 'topics'}),
    'stamped-motion_node': ({'input_mode': 'stamped', 'input_delay': 0.003}, 'motion_node',
                            {'output': 'stamped'}),
    'joint_states-motion_node': ({'input_mode': 'joint_states', 'input_delay': 0.003,
                                  'plunge_joint': 'plunge'}, 'motion_node',
                                 {'output': 'joint_states'}),
    'joint_states-section_node': ({'input_mode': 'joint_states', 'input_delay': 0.003,
                                   'plunge_joint': 'plunge', 'publish_separate': False},
                                  'section_node', {}),
}
INPUT_TOPIC = {'topics': '/alpha', 'stamped': '/inputs', 'joint_states': '/joint_states'}


def _start(name, parameters):
    path = shutil.which(name, path=BIN + os.pathsep + os.environ.get('PATH', ''))
    assert path is not None, f'{name} is not installed: pip install -e .'
    arguments = [path, '--ros-args']
    for key, value in parameters.items():
        arguments += ['-p', f'{key}:={value}']
    return subprocess.Popen(arguments, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            text=True)


@pytest.mark.parametrize('case', sorted(CASES))
def test_every_topic_of_a_log_of_each_input_mode_decodes_with_rosbags(tmp_path, case):
    airloads, sender, sender_parameters = CASES[case]
    path = tmp_path / 'run.mcap'
    processes = [_start('airloads_node', {**airloads, 'mcap_path': str(path)}),
                 _start(sender, sender_parameters)]
    try:
        deadline = time.monotonic() + 60.0          # start-up is slow on a loaded machine
        while not path.exists() and time.monotonic() < deadline:
            time.sleep(0.1)
        time.sleep(3.0)
    finally:
        for process in processes:
            process.send_signal(signal.SIGINT)
        outputs = [process.communicate(timeout=30)[0] for process in processes]
    assert path.exists(), outputs
    counts, failures = {}, []
    with AnyReader([path]) as reader:
        for connection, _, raw in reader.messages():
            try:
                reader.deserialize(raw, connection.msgtype)
            except Exception as error:      # noqa: B902 (any decoding failure is reported)
                failures.append(f'{connection.topic}: {error}')
            counts[connection.topic] = counts.get(connection.topic, 0) + 1
    assert not failures[:3], outputs
    input_topic = INPUT_TOPIC[airloads['input_mode']]
    assert counts.get('/airloads', 0) > 100 and counts.get(input_topic, 0) > 100, (
        counts, outputs)
