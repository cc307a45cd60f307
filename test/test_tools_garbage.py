# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Every airfoil-ros subcommand on garbage: one line and exit code 2, never a traceback.

Where part of a bag is readable (a file cut off, a damaged chunk), reading what
is readable is the right answer: exit code 0 and a "could not read" note that
says where. Each test names the defect of issue 11 it covers.
"""

import os
from pathlib import Path
import subprocess
import sys

from airfoil_ros.bag.reader import read_summary
from airfoil_ros.tools.cli import main
from airfoil_ros.tools.validate import cases
from mcap.reader import make_reader
from mcap.writer import Writer
import pytest
from rosbags.highlevel import AnyReader
import yaml

BIN = os.path.dirname(sys.executable)
BAG_TOOLS = ('info', 'replay', 'reindex', 'play')
NOTE = 'could not read everything: '


def _run(capfd, *argv):
    """Run ``airfoil-ros argv`` in this process; return (exit code, stdout + stderr)."""
    try:
        status = main([str(arg) for arg in argv])
    except SystemExit as exit_:                    # argparse refuses an argument
        status = exit_.code
    out, err = capfd.readouterr()
    assert 'Traceback' not in out + err
    return status, out + err


@pytest.fixture(scope='module')
def chunked_bag(tmp_path_factory):
    """Write the Fig. 8 case as the node logs it, in 4 kB chunks (about 45 of them)."""
    case = {c.name: c for c in cases.all_cases()}['fig8_pitch']
    path = cases.write_case_bag(tmp_path_factory.mktemp('bag') / 'fig8.mcap', case,
                                chunk_size=4096)
    with open(path, 'rb') as stream:
        summary = make_reader(stream).get_summary()
    assert len(summary.chunk_indexes) > 20
    return path, summary


def _garbage(tmp_path, kind):
    path = tmp_path / f'{kind}.mcap'
    path.write_bytes({'text': b'this is a text file, not a bag\n' * 10, 'empty': b'',
                      'ten-bytes': b'0123456789'}[kind])
    return path


@pytest.mark.parametrize('tool', BAG_TOOLS)
@pytest.mark.parametrize('kind, message', (
    ('text', 'is not an MCAP file'), ('empty', 'is empty: not an MCAP file'),
    ('ten-bytes', 'is not an MCAP file')), ids=('text', 'empty', 'ten-bytes'))
def test_non_mcap_input_is_an_error(tmp_path, capfd, tool, kind, message):
    # Issue 11, defect 10: `info` on a text or empty file exited 0, a 10-byte file
    # crashed `replay`.
    status, output = _run(capfd, tool, _garbage(tmp_path, kind))
    assert status == 2
    assert output.strip() == f'airfoil-ros {tool}: {tmp_path / kind}.mcap {message}' + (
        ' (it does not start with the MCAP magic bytes)' if kind != 'empty' else '')


@pytest.mark.parametrize('tool', BAG_TOOLS)
def test_a_bag_cut_inside_its_first_record_is_an_error(tmp_path, capfd, chunked_bag, tool):
    cut = tmp_path / 'cut.mcap'
    cut.write_bytes(chunked_bag[0].read_bytes()[:10])
    status, output = _run(capfd, tool, cut)
    assert status == 2
    assert 'ends before its first whole MCAP record: nothing to read' in output


@pytest.mark.parametrize('fraction', (0.05, 0.3, 0.6, 0.95), ids=lambda f: f'{f:.0%}')
def test_a_cut_bag_reads_up_to_the_cut_in_every_tool(tmp_path, capfd, chunked_bag, fraction):
    # Issue 11, defect 10: 10 of 19 cut points crashed `info` and `replay`.
    source, summary = chunked_bag
    data = source.read_bytes()
    cut = tmp_path / 'cut.mcap'
    cut.write_bytes(data[:int(len(data) * fraction)])
    whole = [index for index in summary.chunk_indexes
             if index.chunk_start_offset + index.chunk_length <= len(cut.read_bytes())]
    with open(source, 'rb') as stream:                   # the messages of the whole chunks
        expected = sum(1 for _, _, message in make_reader(stream).iter_messages()
                       if whole and message.log_time <= whole[-1].message_end_time)
    counts = {topic: entry['count'] for topic, entry in read_summary(cut).items()}
    capfd.readouterr()
    # All messages of the whole chunks, perhaps some of the cut one (95 %: the cut is
    # in the summary, behind every message).
    assert expected <= sum(counts.values()) <= summary.statistics.message_count
    status, output = _run(capfd, 'info', cut)
    assert status == 0 and 'no summary' in output
    if sum(counts.values()) < summary.statistics.message_count:
        assert f'{NOTE}{cut}: could not read the last' in output
    assert f'messages: {sum(counts.values())}' in output
    status, output = _run(capfd, 'replay', cut)
    assert status == 0 and 'PASS' in output
    assert f"{counts['/airloads']} ticks" in output
    status, output = _run(capfd, 'reindex', cut, tmp_path / 'copy')
    assert status == 0
    with AnyReader([tmp_path / 'copy']) as reader:         # a complete bag again
        assert reader.message_count == sum(counts.values())


def test_a_damaged_chunk_is_skipped_and_reading_goes_on(tmp_path, capfd, chunked_bag):
    # Issue 11, defect 10: two writers on one file left a ZstdError for every tool.
    source, summary = chunked_bag
    data = bytearray(source.read_bytes())
    chunk = summary.chunk_indexes[10]
    middle = chunk.chunk_start_offset + chunk.chunk_length // 2
    data[middle:middle + 64] = bytes(64)
    damaged = tmp_path / 'damaged.mcap'
    damaged.write_bytes(bytes(data))
    total = summary.statistics.message_count
    status, output = _run(capfd, 'info', damaged)
    assert status == 0
    assert (f'{NOTE}{damaged}: could not read the chunk record at byte '
            f'{chunk.chunk_start_offset}') in output
    read = sum(entry['count'] for entry in read_summary(damaged).values())
    capfd.readouterr()
    assert total - 60 < read < total                      # one chunk lost, no more
    status, output = _run(capfd, 'reindex', damaged, tmp_path / 'copy')
    assert status == 0
    with AnyReader([tmp_path / 'copy']) as reader:
        assert reader.message_count == read


def _bag(path, schema_name='std_msgs/msg/Float64', qos='', data=b'\x00\x01\x00\x00' + bytes(8)):
    """Write a one-topic rosbag2-profile MCAP file with the mcap library directly."""
    with open(path, 'wb') as stream:
        writer = Writer(stream)
        writer.start(profile='ros2', library='test')
        schema = writer.register_schema(schema_name, 'ros2msg', b'float64 data')
        channel = writer.register_channel('/alpha', 'cdr', schema,
                                          {'offered_qos_profiles': qos})
        for k in range(5):
            writer.add_message(channel, 1000 + k, data, 1000 + k)
        writer.finish()
    return path


@pytest.mark.parametrize('kind, message', (
    ('unknown-schema', 'message type foo_msgs/msg/Nope is not installed here'),
    ('not-a-type', "schema 'Nope' is not a ROS message type"),
    ('bad-qos-yaml', "offered_qos_profiles 'garbage: [' is not a rosbag2 QoS profile list"),
    ('unknown-policy', 'is not a rosbag2 QoS profile list (KeyError'),
    ('tampered-cdr', 'the /alpha message logged at 1000 ns does not decode as '
                     'std_msgs/msg/Float64 (RMWError): the bag is damaged, nothing published'),
), ids=lambda value: value if ' ' not in value else '')
def test_play_refuses_what_it_cannot_publish_in_one_line(tmp_path, capfd, kind, message):
    # Issue 11, defect 10: AttributeError, ModuleNotFoundError, KeyError and RMWError
    # tracebacks.
    path = _bag(tmp_path / 'bag.mcap', **{
        'unknown-schema': {'schema_name': 'foo_msgs/msg/Nope'},
        'not-a-type': {'schema_name': 'Nope'},
        'bad-qos-yaml': {'qos': 'garbage: ['},
        'unknown-policy': {'qos': '- {history: sometimes, depth: 1}'},
        'tampered-cdr': {'data': b'\x00\x01\x00\x00\x01'},
    }[kind])
    status, output = _run(capfd, 'play', path, '--rate', '100')
    assert status == 2
    assert output.count('\n') == 1 and output.startswith('airfoil-ros play: ')
    assert message in output


@pytest.mark.parametrize('tool, status', (('info', 0), ('reindex', 0), ('replay', 2)))
def test_other_tools_on_a_foreign_schema(tmp_path, capfd, tool, status):
    path = _bag(tmp_path / 'bag.mcap', schema_name='foo_msgs/msg/Nope')
    code, output = _run(capfd, tool, path, *((tmp_path / 'copy',) if tool == 'reindex' else ()))
    assert code == status, output
    if tool == 'info':
        assert 'foo_msgs/msg/Nope' in output and '5' in output
    elif tool == 'replay':
        assert 'has no airfoil_ros metadata record' in output
    else:
        with AnyReader([tmp_path / 'copy']) as reader:
            assert reader.message_count == 5


@pytest.mark.parametrize('argv, message', (
    (('freq', '--mach', '0.5', '--k', '1e308'), 'k = 1e+308 is beyond the limit k <= 1000'),
    (('freq', '--mach', '1e-300'), 'mach = 1e-300 is outside the valid range [0.001, 1.0)'),
    (('freq', '--mach', '0.0'), 'mach = 0.0 is outside the valid range [0.001, 1.0)'),
    (('freq', '--mach', 'nan'), 'mach = nan is not finite'),
    (('freq', '--mach', '0.5', '--x-ac', '-100'), 'x_ac = -100.0 is outside the valid range'),
    (('freq', '--mach', '0.5', '--chord', '-1'), 'chord = -1.0 must be > 0'),
    (('freq', '--mach', 'abc'), "invalid float value: 'abc'"),
    (('demo', '--duration', '-1'), 'argument --duration: -1 is not a finite number > 0'),
    (('demo', '--duration', 'nan'), 'argument --duration: nan is not a finite number > 0'),
    (('bench', '--repeats', '0'), 'argument --repeats: 0 is not a finite number > 0'),
    (('bench', '--node', '--duration', '-5'), 'argument --duration: -5 is not a finite'),
    (('play', 'x.mcap', '--rate', '0'), 'argument --rate: 0 is not a finite number > 0'),
    (('replay', 'missing.mcap'), 'missing.mcap does not exist'),
    (('reindex', 'missing.mcap'), 'missing.mcap does not exist'),
    (('info', 'missing.mcap'), 'missing.mcap does not exist'),
), ids=lambda value: ' '.join(value) if isinstance(value, tuple) else '')
def test_bad_arguments_are_refused_with_the_value_and_the_limit(capfd, argv, message):
    # Issue 11, defect 13: `freq --k 1e308` printed NaN rows, `--mach 1e-300` a C_M
    # amplitude of 4e296, `demo --duration -1` was accepted.
    status, output = _run(capfd, *argv)
    assert status == 2
    assert message in output


def test_validate_into_a_file_is_refused(tmp_path, capfd):
    blocker = tmp_path / 'file'
    blocker.write_text('')
    status, output = _run(capfd, 'validate', '--out', blocker)
    assert status == 2
    assert f'airfoil-ros validate: [Errno 17] File exists: {str(blocker)!r}' in output


def test_demo_exits_non_zero_when_its_log_fails(tmp_path):
    # Issue 11, defect 7: `demo --mcap /proc/x` exited 0 and printed "log: /proc/x".
    run = subprocess.run([os.path.join(BIN, 'airfoil-ros'), 'demo', '--duration', '1',
                          '--mcap', '/proc/x'], capture_output=True, text=True, timeout=120,
                         env=dict(os.environ, ROS_DOMAIN_ID='44'))
    assert run.returncode == 1
    assert ('airfoil-ros demo: the log failed: no log file was written for mcap_path /proc/x'
            in run.stderr)
    assert 'Traceback' not in run.stdout + run.stderr


def test_reindexed_copy_has_what_rosbag2_and_rosbags_need(tmp_path, capfd, chunked_bag):
    source, summary = chunked_bag
    cut = tmp_path / 'killed.mcap'
    data = source.read_bytes()
    last = summary.chunk_indexes[-5]
    cut.write_bytes(data[:last.chunk_start_offset + last.chunk_length])   # writer killed
    with pytest.raises(Exception):
        with AnyReader([cut]) as reader:           # rosbags refuses a file without summary
            list(reader.messages())
    status, output = _run(capfd, 'reindex', cut)
    assert status == 0
    folder = tmp_path / 'killed_reindexed'
    assert f'{folder}: ' in output
    info = yaml.safe_load((folder / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert info['relative_file_paths'] == ['killed_reindexed_0.mcap']
    with open(folder / 'killed_reindexed_0.mcap', 'rb') as stream:
        reader = make_reader(stream)
        copied = reader.get_summary()
        names = [record.name for record in reader.iter_metadata()]
    assert names == ['airfoil_ros', 'rosbag2']
    assert copied.chunk_indexes and copied.statistics.message_count == info['message_count']
    assert info['message_count'] == sum(t['message_count']
                                        for t in info['topics_with_message_count'])
    with AnyReader([folder]) as reader:
        times = [stamp for _, stamp, _ in reader.messages()]
        decoded = [reader.deserialize(raw, c.msgtype) for c, _, raw in reader.messages()]
    assert len(decoded) == info['message_count'] > summary.statistics.message_count * 0.8
    assert times[0] == info['starting_time']['nanoseconds_since_epoch']
    status, output = _run(capfd, 'reindex', cut)          # never overwrites
    assert status == 0 and f'{folder} exists: not overwritten' in output
    assert Path(f'{folder}_1').is_dir()


@pytest.fixture
def bag_folder(tmp_path, capfd, chunked_bag):
    """Write a bag folder (metadata.yaml + one .mcap) with ``reindex``; return its path."""
    status, _ = _run(capfd, 'reindex', chunked_bag[0], tmp_path / 'run')
    assert status == 0
    return tmp_path / 'run'


def _tamper(folder, paths):
    metadata = folder / 'metadata.yaml'
    document = yaml.safe_load(metadata.read_text())
    document['rosbag2_bagfile_information']['relative_file_paths'] = paths
    metadata.write_text(yaml.safe_dump(document))


@pytest.mark.parametrize('tool', ('info', 'replay', 'reindex', 'play'))
@pytest.mark.parametrize('paths, message', (
    (lambda folder, outside: [str(outside)], r"names '/.*outside\.mcap', outside the bag folder"),
    (lambda folder, outside: ['../outside.mcap'], r"names '\.\./outside\.mcap', outside the bag"),
    (lambda folder, outside: [], r'relative_file_paths is empty: the bag lists no file '
                                 r'\(the folder holds 1 \.mcap files\)'),
    (lambda folder, outside: ['run_0.mcap', 'run_0.mcap'], r"names 'run_0\.mcap' twice"),
    (lambda folder, outside: 'run_0.mcap', r"relative_file_paths = 'run_0\.mcap': expected a "
                                           r'list of file names'),
    (lambda folder, outside: ['other.mcap'], r'does not match the folder: listed but not found '
                                             r'as \.mcap files: other\.mcap; not listed: '
                                             r'run_0\.mcap'),
), ids=('absolute', 'dot-dot', 'empty', 'duplicate', 'string', 'mismatch'))
def test_defect17_12_metadata_paths_outside_bag(tmp_path, capfd, bag_folder, chunked_bag,
                                                tool, paths, message):
    # Issue 17 #12: relative_file_paths was followed anywhere (absolute, ..), [] made info
    # print nothing with rc 0 and reindex write an empty bag, duplicates doubled the
    # counts, a string was iterated by character. Only what is verified is trusted.
    import re
    outside = tmp_path / 'outside.mcap'
    outside.write_bytes(chunked_bag[0].read_bytes())      # a readable bag to be lured to
    _tamper(bag_folder, paths(bag_folder, outside))
    arguments = [tool, bag_folder] + ([tmp_path / 'copy'] if tool == 'reindex' else [])
    status, output = _run(capfd, *arguments)
    assert status == 2, output
    assert output.startswith(f'airfoil-ros {tool}: {bag_folder}/metadata.yaml')
    assert re.search(message, output), output
    assert not (tmp_path / 'copy').exists()


def test_defect17_12_a_symlink_out_of_the_folder_is_refused(tmp_path, capfd, bag_folder,
                                                            chunked_bag):
    outside = tmp_path / 'outside.mcap'
    outside.write_bytes(chunked_bag[0].read_bytes())
    (bag_folder / 'run_0.mcap').unlink()
    (bag_folder / 'run_0.mcap').symlink_to(outside)
    status, output = _run(capfd, 'info', bag_folder)
    assert status == 2 and "names 'run_0.mcap', outside the bag folder" in output


def test_a_verified_metadata_yaml_is_read(capfd, bag_folder, chunked_bag):
    status, output = _run(capfd, 'info', bag_folder)
    assert status == 0, output
    assert f'files: {bag_folder}/run_0.mcap' in output
    assert f'messages: {chunked_bag[1].statistics.message_count}' in output
