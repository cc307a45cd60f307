# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Reading rosbag2-format MCAP bags: files, messages, metadata and summaries.

Every file is read front to back, record by record, so that whatever is
readable is read: a file without a summary (its writer was killed) up to its
last whole record, a chunk that does not decompress or fails its CRC is skipped
and reading goes on after it. What could not be read is reported as a
``BagReadWarning`` (one line each, naming the file and the byte offset); the
command line prints them. A file that is not MCAP at all is a ``BagError``.
Messages come in write order (per file), which for our logs is log-time order
but for the inputs logged between two ticks.
"""

import fcntl
from io import BytesIO
from pathlib import Path
import struct
import warnings

from airfoil_ros.bag.rosbag2 import BagError, message_class
from mcap.data_stream import ReadDataStream
from mcap.opcode import Opcode
from mcap.reader import make_reader
from mcap.records import (
    Attachment, Channel, Chunk, DataEnd, Footer, Header, Message, Metadata, Schema,
)
from mcap.stream_reader import breakup_chunk
from rclpy.serialization import deserialize_message
import yaml

MAGIC = b'\x89MCAP0\r\n'
_RECORD_HEAD = struct.Struct('<BQ')           # opcode, content length
# The records a reader needs from the data section (the summary repeats them).
_RECORDS = {Opcode.HEADER: Header, Opcode.SCHEMA: Schema, Opcode.CHANNEL: Channel,
            Opcode.CHUNK: Chunk, Opcode.METADATA: Metadata, Opcode.ATTACHMENT: Attachment,
            Opcode.DATA_END: DataEnd, Opcode.FOOTER: Footer}


class BagReadWarning(UserWarning):
    """Part of a bag could not be read (the rest was)."""


def _note(text):
    warnings.warn(text, BagReadWarning, stacklevel=3)


def is_being_written(path):
    """Whether a writer process holds the lock (``flock``) of the file ``path``."""
    try:
        with open(path, 'rb') as stream:
            fcntl.flock(stream.fileno(), fcntl.LOCK_SH | fcntl.LOCK_NB)
    except BlockingIOError:
        return True
    except OSError:
        pass                                    # a folder, or gone: nobody writes it
    return False


def mcap_files(path):
    """List the MCAP files of a bag: the file itself, or those of a bag folder.

    A folder's ``metadata.yaml`` is trusted only as far as it is verified: its
    ``relative_file_paths`` must name, once each, files inside the folder that are
    exactly the folder's ``.mcap`` files; anything else is a ``BagError`` with the
    reason (a tampered or stale file must not redirect the tools). A metadata.yaml
    that is not rosbag2's at all is noted and the folder's ``.mcap`` files are read.
    """
    path = Path(path)
    if path.is_dir():
        files = sorted(path.glob('*.mcap'))
        metadata = path / 'metadata.yaml'
        if metadata.exists():
            try:
                info = yaml.safe_load(metadata.read_text())['rosbag2_bagfile_information']
                listed = info['relative_file_paths']
            except (yaml.YAMLError, TypeError, KeyError, UnicodeDecodeError) as error:
                _note(f'{metadata} is not a rosbag2 metadata.yaml ({error!r}): reading the '
                      "folder's .mcap files instead")
            else:
                return _verified_files(path, metadata, listed, files)
        if not files:
            raise BagError(f'{path} holds no .mcap file')
        return files
    if not path.exists():
        raise BagError(f'{path} does not exist')
    return [path]


def _verified_files(folder, metadata, listed, found):
    """Return the files ``metadata.yaml`` lists, each checked against the folder's own."""
    if not isinstance(listed, list) or not all(isinstance(name, str) for name in listed):
        raise BagError(f'{metadata}: relative_file_paths = {listed!r}: expected a list of '
                       'file names')
    if not listed:
        raise BagError(f'{metadata}: relative_file_paths is empty: the bag lists no file '
                       f'(the folder holds {len(found)} .mcap files)')
    inside = folder.resolve()
    files = []
    for name in listed:
        file_path = folder / name
        if Path(name).is_absolute() or not file_path.resolve().is_relative_to(inside):
            raise BagError(f'{metadata}: relative_file_paths names {name!r}, outside the bag '
                           f'folder {folder}: refused')
        if file_path in files:
            raise BagError(f'{metadata}: relative_file_paths names {name!r} twice')
        files.append(file_path)
    if set(files) != set(found):
        missing = sorted(str(p.relative_to(folder)) for p in set(files) - set(found))
        unlisted = sorted(p.name for p in set(found) - set(files))
        raise BagError(f'{metadata} does not match the folder: '
                       + '; '.join(text for text in (
                           f"listed but not found as .mcap files: {', '.join(missing)}"
                           if missing else '',
                           f"not listed: {', '.join(unlisted)}" if unlisted else '') if text)
                       + ' (was a file added, removed or renamed? `airfoil-ros reindex` '
                       'of one of its .mcap files writes a consistent folder)')
    return files


def check_start(file_path):
    """Return the size of an MCAP file [bytes] after checking its start.

    Raises
    ------
    BagError
        The file is empty, does not start with the MCAP magic bytes, ends before
        its first record, or is being written and holds no whole record yet.
    """
    size = Path(file_path).stat().st_size
    if size < len(MAGIC) + _RECORD_HEAD.size and is_being_written(file_path):
        raise BagError(f'{file_path} is being written and holds no whole record yet')
    with open(file_path, 'rb') as stream:
        magic = stream.read(len(MAGIC))
        head = stream.read(_RECORD_HEAD.size)
    if not magic:
        raise BagError(f'{file_path} is empty: not an MCAP file')
    if magic != MAGIC[:len(magic)] or (len(magic) < len(MAGIC) and size > len(magic)):
        raise BagError(f'{file_path} is not an MCAP file (it does not start with the '
                       'MCAP magic bytes)')
    length = _RECORD_HEAD.unpack(head)[1] if len(head) == _RECORD_HEAD.size else None
    if length is None or length > size - len(magic) - len(head):
        raise BagError(f'{file_path} ({size} bytes) ends before its first whole '
                       'MCAP record: nothing to read')
    return size


def scan_records(file_path, chunks=True):
    """Yield the data-section records of one MCAP file, chunks broken up, in file order.

    With ``chunks`` False, chunks are not decompressed (nor yielded): the
    metadata and attachment records are outside them. Reads what is readable:
    stops at a record cut off by the end of the file and skips a chunk that
    cannot be decoded, each time with a ``BagReadWarning``.

    Raises
    ------
    BagError
        The file is empty, does not start with the MCAP magic bytes, or ends
        before its first record.
    """
    size = check_start(file_path)
    with open(file_path, 'rb') as stream:
        magic = stream.read(len(MAGIC))
        offset, whole = len(magic), 0
        while True:
            head = stream.read(_RECORD_HEAD.size)
            length = _RECORD_HEAD.unpack(head)[1] if len(head) == _RECORD_HEAD.size else None
            if length is None or length > size - offset - len(head):
                if not whole:
                    raise BagError(f'{file_path} ({size} bytes) ends before its first whole '
                                   'MCAP record: nothing to read')
                if offset == size:
                    _note(f'{file_path}: ends after {whole} records at byte {offset}, without '
                          'its summary (the file was not finished)')
                    return
                rest = stream.read()
                salvaged = (_cut_chunk_records(rest[_RECORD_HEAD.size - len(head):])
                            if head[:1] == bytes((Opcode.CHUNK,)) else [])
                _note(f'{file_path}: could not read the last {size - offset} bytes (from '
                      f'byte {offset}: a record cut off, the file was not finished)'
                      + (f'; read {len(salvaged)} records from the start of that chunk'
                         if salvaged else ''))
                if chunks:
                    yield from salvaged
                return
            opcode = head[0]
            body = stream.read(length)
            record = (None if opcode == Opcode.CHUNK and not chunks
                      else _parse(file_path, offset, opcode, body))
            offset += len(head) + length
            whole += 1
            if record is None:
                continue
            if isinstance(record, list):
                yield from record
                continue
            yield record
            if isinstance(record, DataEnd):
                return


def _parse(file_path, offset, opcode, body):
    """Return the record (a list for a chunk), or None for one not needed or unreadable."""
    kind = _RECORDS.get(opcode)
    if kind is None:
        return None
    try:
        data = ReadDataStream(BytesIO(body))
        record = kind.read(data)
        if isinstance(record, Chunk):
            return breakup_chunk(record, validate_crc=True)
        return record
    except Exception as error:  # noqa: B902 (zstd, CRC, struct: any damage means skip it)
        _note(f'{file_path}: could not read the {kind.__name__.lower()} record at byte '
              f'{offset} ({len(body)} bytes; {type(error).__name__}: {error}): skipped it')
        return None


def _cut_chunk_records(body):
    """Read the whole records at the start of a chunk cut off by the end of the file.

    A zstd stream decodes up to where it was cut; the records wholly inside
    that prefix are read (a CRC cannot be checked on a part).
    """
    fixed = struct.Struct('<QQQII')      # start, end, uncompressed size and CRC, name length
    if len(body) < fixed.size:
        return []
    name_length = fixed.unpack_from(body)[4]
    compression = body[fixed.size:fixed.size + name_length]
    data = body[fixed.size + name_length + 8:]
    try:
        if compression == b'zstd':
            import zstandard
            data = zstandard.ZstdDecompressor().decompressobj().decompress(data)
        elif compression:
            return []
    except Exception:  # noqa: B902 (damaged where it was cut: nothing to salvage)
        return []
    records, position = [], 0
    while position + _RECORD_HEAD.size <= len(data):
        opcode, length = _RECORD_HEAD.unpack_from(data, position)
        start, position = position + _RECORD_HEAD.size, position + _RECORD_HEAD.size + length
        if position > len(data):
            break
        stream = ReadDataStream(BytesIO(data[start:position]))
        if opcode == Opcode.MESSAGE:
            records.append(Message.read(stream, length))
        elif opcode in (Opcode.SCHEMA, Opcode.CHANNEL):
            records.append(_RECORDS[opcode].read(stream))
    return records


def iter_raw(path, topics=None):
    """Yield the mcap (schema, channel, message) records of a bag, in write order.

    Messages whose channel or schema record could not be read are skipped and
    counted in a ``BagReadWarning``.
    """
    wanted = None if topics is None else set(topics)
    for file_path in mcap_files(path):
        schemas, channels, orphans = {}, {}, 0
        for record in scan_records(file_path):
            if isinstance(record, Message):
                channel = channels.get(record.channel_id)
                if channel is None or channel.schema_id not in schemas:
                    orphans += 1
                elif wanted is None or channel.topic in wanted:
                    yield schemas[channel.schema_id], channel, record
            elif isinstance(record, Channel):
                channels[record.id] = record
            elif isinstance(record, Schema):
                schemas[record.id] = record
        if orphans:
            _note(f'{file_path}: could not read {orphans} messages: their channel or schema '
                  'record is missing (in a chunk that could not be read)')


def read_messages(path, topics=None):
    """Yield (topic, log_time_ns, message) from a bag, in write order per file."""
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
        except Exception:  # noqa: B902 (a damaged summary is no summary)
            return None


def read_metadata(path):
    """All metadata records of a bag, in file order: a list of (name, dict)."""
    return [(record.name, dict(record.metadata)) for file_path in mcap_files(path)
            for record in scan_records(file_path, chunks=False) if isinstance(record, Metadata)]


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
