# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""MCAP files in rosbag2's format (as Jazzy's rosbag2_storage_mcap writes them).

Writing runs in a separate process fed through a bounded queue, so a real-time
caller never waits on the disk nor shares its GIL with the MCAP library: a full
queue drops the message and counts it.
Conventions (rosbag2 jazzy, ``rosbag2_storage_mcap/src/mcap_storage.cpp``):

- header profile ``ros2``; one schema per type, name ``pkg/msg/Type``, encoding
  ``ros2msg``, data = the .msg text followed by each dependency's text behind a
  line of 80 ``=`` and ``MSG: pkg/Type`` (dependencies sorted, each once, as
  ``LocalMessageDefinitionSource::get_full_text``);
- message encoding ``cdr`` (``rclpy.serialization``), log and publish time in
  integer nanoseconds;
- channel metadata ``offered_qos_profiles`` (YAML, version-9 form) and
  ``topic_type_hash`` (RIHS01, from the installed ``share/<pkg>/msg/<Type>.json``);
- chunked (zstd), a Statistics record and the summary; the ``rosbag2`` metadata
  record with ``serialized_metadata`` (BagMetadata version 9), and in a bag
  folder a ``metadata.yaml`` as ``ros2 bag record`` writes.

Chunks are finished at least every ``flush_period`` seconds. If the node dies
(even by SIGKILL) the writer process still finishes the file; if both die, the
file reads up to the last finished chunk.
"""

import collections
import contextlib
from datetime import datetime
import importlib
import json
import multiprocessing
import os
from pathlib import Path
import re
import signal
import struct
import sys
import threading
import time

from mcap.exceptions import McapError
from mcap.reader import make_reader, NonSeekingReader
from mcap.records import Metadata
from mcap.stream_reader import StreamReader
from mcap.writer import CompressionType, Writer
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message, serialize_message
import yaml

ROS_DISTRO = 'jazzy'
DELIMITER = '=' * 80 + '\n'
# rosbag2_cpp's field-type patterns and primitive types for .msg dependencies.
_FIELD_TYPE = re.compile(r'(?:^|\n)\s*([a-zA-Z0-9_/]+)(?:\[[^\]]*\])?\s+')
_PRIMITIVES = {'bool', 'byte', 'char', 'float32', 'float64', 'int8', 'uint8', 'int16',
               'uint16', 'int32', 'uint32', 'int64', 'uint64', 'string'}
_TYPE_NAME = re.compile(r'^([a-zA-Z0-9_]+)/(?:msg/)?([a-zA-Z0-9_]+)$')
_STAMP = struct.Struct('<iI')              # builtin_interfaces/Time, little-endian CDR


class BagError(ValueError):
    """A bag cannot be read or lacks what a tool needs."""


def _share_directories():
    prefixes = os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep)
    prefixes.append(sys.prefix)          # ROS wheels in a venv install into <venv>/share
    return [Path(prefix) / 'share' for prefix in prefixes if prefix]


def _interface_file(type_name, extension):
    match = _TYPE_NAME.match(type_name)
    if match is None:
        raise BagError(f'type {type_name!r} is not of the form pkg/msg/Type')
    package, name = match.groups()
    for share in _share_directories():
        path = share / package / 'msg' / f'{name}.{extension}'
        if path.exists():
            return path
    raise BagError(f'no {name}.{extension} for {type_name} in any share/ directory')


def message_definition(type_name):
    """Full ros2msg text of ``type_name`` with its dependencies, as rosbag2 writes it."""
    seen = set()

    def append(name):
        package = _TYPE_NAME.match(name).group(1)
        text = _interface_file(name, 'msg').read_text()
        dependencies = set()
        for field_type in _FIELD_TYPE.findall(text):
            if field_type in _PRIMITIVES:
                continue
            dependencies.add(field_type if '/' in field_type else f'{package}/{field_type}')
        for dependency in sorted(dependencies):
            if dependency not in seen:
                seen.add(dependency)
                text += '\n' + DELIMITER + f'MSG: {dependency}\n' + append(dependency)
        return text
    return append(type_name)


def type_hash(type_name):
    """RIHS01 hash of ``type_name`` from its installed .json type description."""
    description = json.loads(_interface_file(type_name, 'json').read_text())
    full_name = _full_type_name(type_name)
    for entry in description['type_hashes']:
        if entry['type_name'] == full_name:
            return entry['hash_string']
    raise BagError(f'no type hash for {full_name}')


def _full_type_name(type_name):
    package, name = _TYPE_NAME.match(type_name).groups()
    return f'{package}/msg/{name}'


def type_name_of(message_class):
    """``pkg/msg/Type`` of a generated message class."""
    module = message_class.__module__.split('.')
    return f'{module[0]}/msg/{message_class.__name__}'


def message_class(type_name):
    """Import the generated class of ``pkg/msg/Type``."""
    package, name = _TYPE_NAME.match(type_name).groups()
    return getattr(importlib.import_module(f'{package}.msg'), name)


def _duration(value):
    sec, nsec = divmod(value.nanoseconds, 1_000_000_000)
    return {'sec': sec, 'nsec': nsec}


def qos_profiles(profiles):
    """rosbag2's version-9 ``offered_qos_profiles`` (a list of dicts) of QoSProfiles."""
    # rmw's policy strings are the lower-case enum names (keep_last, best_effort, ...).
    return [{
        'history': p.history.name.lower(), 'depth': p.depth,
        'reliability': p.reliability.name.lower(), 'durability': p.durability.name.lower(),
        'deadline': _duration(p.deadline), 'lifespan': _duration(p.lifespan),
        'liveliness': p.liveliness.name.lower(),
        'liveliness_lease_duration': _duration(p.liveliness_lease_duration),
        'avoid_ros_namespace_conventions': p.avoid_ros_namespace_conventions,
    } for p in profiles]


def bag_paths(path, now=None):
    """(file, folder or None) for ``mcap_path``: a .mcap file, or a new bag folder in it."""
    path = Path(path)
    if path.suffix == '.mcap':
        return path, None
    stamp = (now or datetime.now()).strftime('%Y_%m_%d-%H_%M_%S')
    folder = path / f'airloads_{stamp}'
    return folder / f'{folder.name}_0.mcap', folder


def canonical_cdr(message):
    """CDR bytes of ``message`` without the trailing bytes rclpy may append.

    ``rclpy.serialization.serialize_message`` returns, for some types (e.g.
    JointState with empty trailing float64 sequences), 8 bytes past the end of
    the CDR data; strict readers (rosbags) reject those. The shortest prefix that
    deserializes to the same message is the message. Probing prints FastCDR
    errors, so it runs with stderr silenced: for templates made once, not per message.
    """
    raw = serialize_message(message)
    cls = type(message)
    length = len(raw)
    with _quiet_stderr():
        while length > 4 and _round_trips(raw[:length - 1], cls, message):
            length -= 1
    return raw[:length]


def _round_trips(raw, cls, message):
    try:
        return deserialize_message(raw, cls) == message
    except Exception:                   # noqa: B902 (any failure means: not this length)
        return False


@contextlib.contextmanager
def _quiet_stderr():
    """Silence file descriptor 2 (C++ libraries print there) for a moment."""
    sys.stderr.flush()
    saved = os.dup(2)
    with open(os.devnull, 'w') as null:
        os.dup2(null.fileno(), 2)
    try:
        yield
    finally:
        os.dup2(saved, 2)
        os.close(saved)


class TemplateSerializer:
    """CDR bytes of a fixed-size message in which only float64 values (and the stamp) change.

    The template is serialized once with ``rclpy.serialization``; each call
    writes the new values (and ``header.stamp``, when the message starts with a
    std_msgs/Header) into a copy at offsets found by serializing probe values.
    A round trip through ``deserialize_message`` checks the layout on creation.

    Parameters
    ----------
    template : message
        Message with every field that does not change already set.
    assign : callable
        ``assign(message, values)`` puts ``count`` floats into the message.
    count : int
        Number of float64 values.
    stamped : bool
        Whether the message begins with a std_msgs/Header whose stamp changes.
    """

    def __init__(self, template, assign, count, stamped=False):
        self._format = struct.Struct(f'<{count}d')
        probe = [1000.0 + 0.1234567890123 * (i + 1) for i in range(count)]
        assign(template, probe)
        raw = bytearray(canonical_cdr(template))
        packed = self._format.pack(*probe)
        if raw[:4] != b'\x00\x01\x00\x00' or raw.count(packed) != 1:
            raise BagError(f'{type(template).__name__}: layout not recognised for patching')
        self._offset = raw.index(packed)
        # Zero the alignment padding (uninitialised memory) so files are reproducible.
        with _quiet_stderr():
            for i in range(4, len(raw)):
                if raw[i] and not self._offset <= i < self._offset + len(packed):
                    kept, raw[i] = raw[i], 0
                    if not _round_trips(bytes(raw), type(template), template):
                        raw[i] = kept
        self._raw = raw
        self._stamped = stamped
        values = [-0.5 * (i + 1) for i in range(count)]
        check = deserialize_message(self(values, 1_234_567_890_123), type(template))
        assign(template, values)
        if stamped:
            template.header.stamp.sec, template.header.stamp.nanosec = 1234, 567_890_123
        if check != template:
            raise BagError(f'{type(template).__name__}: patched bytes do not round-trip')

    def __call__(self, values, stamp_ns=None):
        """Return the CDR bytes with ``values`` (and the stamp) written in."""
        buffer = self._raw
        self._format.pack_into(buffer, self._offset, *values)
        if self._stamped and stamp_ns is not None:
            _STAMP.pack_into(buffer, 4, *divmod(stamp_ns, 1_000_000_000))
        return bytes(buffer)


class _McapFile:
    """The MCAP file itself; lives in the writer process."""

    def __init__(self, file_path, folder, topics, compression, chunk_size):
        self.file_path, self.folder, self.topics = Path(file_path), folder, topics
        self.written = 0
        self.counts = dict.fromkeys(topics, 0)
        self.times = [None, None]
        if folder is not None:
            Path(folder).mkdir(parents=True)
        else:
            self.file_path.parent.mkdir(parents=True, exist_ok=True)
        self.stream = open(self.file_path, 'wb')
        self.writer = Writer(self.stream, chunk_size=chunk_size,
                             compression=CompressionType[compression])
        self.writer.start(profile='ros2', library='airfoil_ros')
        self.channels = {}
        for name, (type_name, qos_yaml) in topics.items():
            schema = self.writer.register_schema(type_name, 'ros2msg',
                                                 message_definition(type_name).encode())
            self.channels[name] = self.writer.register_channel(
                name, 'cdr', schema, metadata={'offered_qos_profiles': qos_yaml,
                                               'topic_type_hash': type_hash(type_name)})

    def write(self, topic, log_time_ns, data):
        if topic is None:                             # a metadata record
            self.writer.add_metadata(log_time_ns, data)
            return
        self.writer.add_message(self.channels[topic], log_time_ns, data, log_time_ns)
        self.counts[topic] += 1
        self.written += 1
        first, last = self.times
        self.times = [log_time_ns if first is None else min(first, log_time_ns),
                      log_time_ns if last is None else max(last, log_time_ns)]

    def bag_metadata(self):
        first, last = self.times
        start, duration = (first or 0), (last - first if first is not None else 0)
        name = self.file_path.name
        return {
            'version': 9, 'storage_identifier': 'mcap',
            'duration': {'nanoseconds': duration},
            'starting_time': {'nanoseconds_since_epoch': start},
            'message_count': self.written,
            'topics_with_message_count': [{
                'topic_metadata': {
                    'name': topic, 'type': type_name, 'serialization_format': 'cdr',
                    'offered_qos_profiles': yaml.safe_load(qos_yaml),
                    'type_description_hash': type_hash(type_name)},
                'message_count': self.counts[topic]}
                for topic, (type_name, qos_yaml) in self.topics.items()],
            'compression_format': '', 'compression_mode': '',
            'relative_file_paths': [name],
            'files': [{'path': name, 'starting_time': {'nanoseconds_since_epoch': start},
                       'duration': {'nanoseconds': duration},
                       'message_count': self.written}],
            'custom_data': {}, 'ros_distro': ROS_DISTRO,
        }

    def finish(self):
        metadata = self.bag_metadata()
        self.writer.add_metadata('rosbag2', {
            'serialized_metadata': yaml.safe_dump(metadata, sort_keys=False)})
        self.writer.finish()
        self.stream.close()
        if self.folder is not None:
            with open(Path(self.folder) / 'metadata.yaml', 'w') as stream:
                yaml.safe_dump({'rosbag2_bagfile_information': metadata}, stream,
                               sort_keys=False)


def _writer_process(connection, file_path, folder, topics, flush_period, compression,
                    chunk_size):
    """Write batches received on ``connection`` until ``None`` or EOF, then finish.

    Runs in its own process, so the MCAP library's Python work never holds the
    node's GIL. EOF (the node died, even by SIGKILL) still finishes the file with
    its summary. Reports ('ready'|'status'|'error'|'done', written, error text).
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)      # the node decides when to stop
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    try:
        bag = _McapFile(file_path, folder, topics, compression, chunk_size)
    except (OSError, BagError) as error:
        connection.send(('error', 0, f'cannot write {file_path}: {error}'))
        return
    connection.send(('ready', 0, None))
    next_flush = time.monotonic() + flush_period
    error = None
    while True:
        try:
            batch = connection.recv() if connection.poll(flush_period) else []
        except (EOFError, OSError):
            batch = None
        if batch is None:
            break
        try:
            if error is None:
                for item in batch:
                    bag.write(*item)
                if time.monotonic() >= next_flush:
                    bag.writer.flush()
                    next_flush = time.monotonic() + flush_period
                    connection.send(('status', bag.written, None))
        except Exception as failure:  # noqa: B902 (any failure: report it, keep the node up)
            error = f'writing {file_path} failed: {failure!r}'
            _send_quietly(connection, ('error', bag.written, error))
    try:
        bag.finish()
    except Exception as failure:  # noqa: B902
        error = error or f'finishing {file_path} failed: {failure!r}'
    _send_quietly(connection, ('done', bag.written, error))


def _send_quietly(connection, message):
    try:
        connection.send(message)
    except (OSError, ValueError):
        pass                                          # the node is gone


class BagWriter:
    """A rosbag2-format MCAP file written by a separate process.

    ``put`` converts and queues in the caller (about a microsecond for the
    fixed-size messages), a sender thread hands batches to the writer process
    after each ``kick`` (or every ``idle_period``), and the process does the MCAP
    work on another core, outside this process's GIL.

    Parameters
    ----------
    path : str or Path
        A ``.mcap`` file, or a folder to create a new bag folder in.
    topics : dict
        topic name -> (message class, QoSProfile, converter or None); the
        converter turns what ``put`` receives into the message or its CDR bytes.
    queue_size : int
        Messages that may wait; beyond, ``put`` drops and counts.
    flush_period : float
        Longest time between finished chunks [s].
    """

    def __init__(self, path, topics, queue_size=20000, flush_period=1.0,
                 compression='ZSTD', chunk_size=1 << 20):
        self.file_path, self.folder = bag_paths(path)
        self.topics = topics
        self.flush_period = flush_period
        self.idle_period = 0.02
        self.batch_period = 0.01
        self._last_kick = 0.0
        self.dropped = 0
        self.written = 0
        self.error = None
        self._queue = collections.deque()
        self._capacity = queue_size
        self._wake = threading.Event()
        self._stopping = False
        self._thread = None
        self._process = None
        self._options = (compression, chunk_size)

    def open(self):  # noqa: A003 (opens the file, as io objects do)
        """Start the writer process and create the file; return an error text or None."""
        spec = {name: (type_name_of(cls), yaml.safe_dump(qos_profiles([qos]), sort_keys=False))
                for name, (cls, qos, _) in self.topics.items()}
        context = multiprocessing.get_context('spawn')   # no fork of a threaded process
        self._connection, child = context.Pipe()
        self._process = context.Process(
            target=_writer_process, name='mcap_writer',
            args=(child, str(self.file_path), self.folder and str(self.folder), spec,
                  self.flush_period, *self._options))
        self._process.start()
        child.close()
        if not self._connection.poll(30.0):
            self.error = f'cannot write {self.file_path}: the writer process did not start'
        else:
            kind, _, error = self._connection.recv()
            if kind == 'error':
                self.error = error
        if self.error is not None:
            self._process.join(5.0)
            return self.error
        self._thread = threading.Thread(target=self._run, daemon=True, name='mcap_sender')
        self._thread.start()
        return None

    def put(self, topic, log_time_ns, payload):
        """Queue one message for ``topic`` (never blocks; counts a drop when full)."""
        if self.error is not None:
            return
        if len(self._queue) >= self._capacity:
            self.dropped += 1
            return
        converter = self.topics[topic][2]
        message = converter(payload) if converter is not None else payload
        data = message if isinstance(message, bytes) else serialize_message(message)
        self._queue.append((topic, log_time_ns, data))     # atomic; wakes nobody

    def put_metadata(self, name, data):
        """Queue a metadata record (string keys and values), in order with messages."""
        if self.error is None:
            self._queue.append((None, name, data))

    def kick(self):
        """Hand what is queued to the writer, at most every ``batch_period``.

        A real-time caller calls this right after each tick: the sender thread then
        runs in the slack before the next tick, once per batch, not once per message.
        """
        now = time.monotonic()
        if now - self._last_kick >= self.batch_period:
            self._last_kick = now
            self._wake.set()

    def status(self):
        """One line for diagnostics."""
        if self.error is not None:
            return f'failed: {self.error}'
        return (f'{self.file_path} ({self.written} written, {self.dropped} dropped, '
                f'{len(self._queue)} queued)')

    def failed(self):
        """Whether writing failed (the caller keeps running without a log)."""
        return self.error is not None

    def _run(self):
        items, connection = self._queue, self._connection
        while True:
            self._wake.wait(timeout=self.idle_period)
            self._wake.clear()
            stopping = self._stopping
            batch = [items.popleft() for _ in range(len(items))]
            try:
                if batch:
                    connection.send(batch)
                while connection.poll():
                    self._take_report(connection.recv())
            except (OSError, EOFError, ValueError) as error:
                self.error = self.error or f'the writer process is gone: {error!r}'
                return
            if stopping:
                return

    def _take_report(self, report):
        kind, written, error = report
        self.written = written
        if error is not None:
            self.error = error

    def close(self, timeout=30.0):
        """Write what is queued, the summary and the metadata; wait for the writer."""
        if self._thread is None:
            return
        self._stopping = True
        self._wake.set()
        self._thread.join(timeout)
        self._thread = None
        try:
            self._connection.send(None)
            while self._connection.poll(timeout):
                report = self._connection.recv()
                self._take_report(report)
                if report[0] == 'done':
                    break
        except (OSError, EOFError, ValueError):
            pass
        self._process.join(timeout)
        self._connection.close()


def mcap_files(path):
    """List the MCAP files of a bag: the file itself, or those of a bag folder."""
    path = Path(path)
    if path.is_dir():
        metadata = path / 'metadata.yaml'
        if metadata.exists():
            info = yaml.safe_load(metadata.read_text())['rosbag2_bagfile_information']
            return [path / name for name in info['relative_file_paths']]
        files = sorted(path.glob('*.mcap'))
        if not files:
            raise BagError(f'{path} holds no .mcap file')
        return files
    if not path.exists():
        raise BagError(f'{path} does not exist')
    return [path]


def read_messages(path, topics=None):
    """Yield (topic, log_time_ns, message) from a bag, in log-time order per file.

    Reads a file without a summary (after a crash) up to its last whole chunk.
    """
    classes = {}
    for schema, channel, message in iter_raw(path, topics):
        cls = classes.get(schema.name)
        if cls is None:
            cls = classes[schema.name] = message_class(schema.name)
        yield channel.topic, message.log_time, deserialize_message(message.data, cls)


def file_summary(file_path):
    """Return the summary of one MCAP file, or None when it has none (its writer was killed)."""
    with open(file_path, 'rb') as stream:
        try:
            return make_reader(stream).get_summary()
        except (McapError, EOFError, ValueError):
            return None


def iter_raw(path, topics=None, file_order=False):
    """Yield the mcap (schema, channel, message) records of a bag.

    A finished file is read through its index in log-time order (in write order
    with ``file_order``); one without a summary (the writer was killed) is read
    front to back up to the last whole record, in write order.
    """
    for file_path in mcap_files(path):
        summary = file_summary(file_path)
        with open(file_path, 'rb') as stream:
            if summary is not None:
                yield from make_reader(stream).iter_messages(topics=topics,
                                                             log_time_order=not file_order)
                continue
            try:
                yield from NonSeekingReader(stream).iter_messages(topics=topics,
                                                                  log_time_order=False)
            except (McapError, EOFError, ValueError):
                pass                    # truncated after the last whole record


def read_metadata(path):
    """All metadata records of a bag, in file order: a list of (name, dict)."""
    records = []
    for file_path in mcap_files(path):
        with open(file_path, 'rb') as stream:
            try:
                for record in StreamReader(stream).records:
                    if isinstance(record, Metadata):
                        records.append((record.name, dict(record.metadata)))
            except (McapError, EOFError, ValueError):
                pass                    # truncated after the last whole record
    return records


def read_summary(path):
    """Per-topic counts and first/last log times [ns] of a bag, from its messages."""
    topics = {}
    for schema, channel, message in iter_raw(path):
        entry = topics.setdefault(channel.topic, {
            'type': schema.name, 'count': 0, 'first': message.log_time,
            'last': message.log_time})
        entry['count'] += 1
        entry['first'] = min(entry['first'], message.log_time)
        entry['last'] = max(entry['last'], message.log_time)
    return topics


def profile_from_yaml(text):
    """Return the first QoSProfile of an ``offered_qos_profiles`` YAML text (version 9)."""
    entry = yaml.safe_load(text)[0]
    return QoSProfile(history=_policy(HistoryPolicy, entry['history']), depth=entry['depth'],
                      reliability=_policy(ReliabilityPolicy, entry['reliability']),
                      durability=_policy(DurabilityPolicy, entry['durability']))


def _policy(kind, name):
    return kind[name.upper()]
