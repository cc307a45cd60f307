# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""CDR bytes of a ``sensor_msgs/JointState`` with fixed names and changing positions.

No ROS import. A wing's ``airloads`` message carries 7 names a section: rclpy
converts every name at every publish (about 200 us for the 1400 names of 200
sections, measured by
``python -m airfoil_ros.tools.bench.wing_message``), more than the tick may
take. The bytes are built here once, in the canonical CDR encoding of the
message (little-endian XCDR1: each primitive aligned to its size from after the
4-byte encapsulation header; a string is its length with the NUL, then its
bytes; a sequence its count, then its items; nothing past the last field), and
each tick writes the stamp and the positions in place: the node publishes the
bytes (``Publisher.publish`` takes serialized messages) and logs the same bytes.

Layout: header (stamp: int32 sec, uint32 nanosec; string frame_id), string[]
name, float64[] position, float64[] velocity (empty), float64[] effort (empty).
"""

import struct

import numpy as np

__all__ = ['JointStateTemplate']

_COUNT = struct.Struct('<I')
_STAMP = struct.Struct('<iI')
NS_PER_S = 1_000_000_000


class JointStateTemplate:
    """Serialized JointState whose stamp and positions change.

    Parameters
    ----------
    names : sequence of str
        The message's names (one position each).
    frame_id : str
        ``header.frame_id``.

    Attributes
    ----------
    size : int
        Bytes of every message.
    positions : (count,) ndarray
        The positions inside the message's bytes (writable: the next call's
        bytes carry what is written there).
    """

    def __init__(self, names, frame_id):
        raw = bytearray(b'\x00\x01\x00\x00')

        def align(size):
            raw.extend(bytes(-(len(raw) - 4) % size))

        def string(text):
            data = text.encode() + b'\x00'
            align(4)
            raw.extend(_COUNT.pack(len(data)) + data)

        raw.extend(_STAMP.pack(0, 0))
        string(frame_id)
        align(4)
        raw.extend(_COUNT.pack(len(names)))
        for name in names:
            string(name)
        align(4)
        raw.extend(_COUNT.pack(len(names)))
        if names:
            align(8)
        self._offset = len(raw)
        raw.extend(bytes(8 * len(names)))
        for _ in range(2):                  # velocity, effort: empty
            align(4)
            raw.extend(_COUNT.pack(0))
        self._raw = raw
        self.count = len(names)
        self.size = len(raw)
        # the positions as float64 in the bytes themselves: written in place
        self.positions = np.frombuffer(raw, dtype='<f8', count=self.count, offset=self._offset)

    def __call__(self, stamp_ns, values=None):
        """Return the message's bytes with ``header.stamp`` = ``stamp_ns`` and ``values``.

        ``values``: ``count`` floats (an ndarray, or any sequence numpy takes), or
        None for the positions as last written (``positions``, e.g. by
        ``np.copyto`` from another layout: one pass, no intermediate array).
        """
        raw = self._raw
        if values is not None:
            values = np.asarray(values, dtype='<f8')
            if values.shape != (self.count,):
                raise ValueError(f'{values.size} values for a JointState of {self.count} '
                                 'names')
            self.positions[:] = values
        _STAMP.pack_into(raw, 4, *divmod(int(stamp_ns), NS_PER_S))
        return bytes(raw)
