# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""MCAP logger throughput and replay speed (``airfoil-ros bench --log``)."""

import os
import tempfile
import time


def logger_throughput(messages=200_000):
    """Messages per second BagWriter sustains (airloads-like mix), and the file size."""
    from airfoil_ros.bag.writer import BagWriter
    from airfoil_ros.bag.record import log_topics
    from rclpy.qos import QoSProfile
    topics = log_topics(['/alpha'], '/airloads', QoSProfile(depth=10))
    with tempfile.TemporaryDirectory() as folder:
        writer = BagWriter(os.path.join(folder, 'throughput.mcap'), topics,
                           queue_size=messages + 10)
        writer.open()
        start = time.perf_counter()
        values = (0.1, 0.0, 0.4, 0.7, -0.01, 0.07, 0.01)
        for i in range(messages // 2):
            writer.put('/alpha', i * 1_000_000, 0.1)
            writer.put('/airloads', i * 1_000_000 + 1, (i * 1_000_000 + 1, values))
        writer.close(timeout=600)
        elapsed = time.perf_counter() - start
        size = os.path.getsize(writer.file_path)
    return messages / elapsed, size


def replay_speed(duration_s=60.0):
    """Measure replay on a bag of a simulated 1 kHz run (inputs and loads, 4 topics).

    Returns ticks per second of decoding the bag (``columns.read_columns`` of
    the four topics, best of three), of the whole ``replay.compare`` (read,
    simulate, compare), and the replay's largest error.
    """
    from airfoil_ros.tools.validate import cases
    from airfoil_ros.bag.columns import read_columns
    from airfoil_ros.bag.replay import compare
    with tempfile.TemporaryDirectory() as folder:
        path = os.path.join(folder, 'replay_speed.mcap')
        cases.write_case_bag(path, cases.rotor_case(duration_s))
        decode = []
        for _ in range(3):
            start = time.perf_counter()
            columns = read_columns(path, ['/alpha', '/q', '/mach', '/airloads'])
            decode.append(time.perf_counter() - start)
        start = time.perf_counter()
        recording, _, errors = compare(path)
        elapsed = time.perf_counter() - start
    ticks = len(columns['/airloads'].log_ns)
    return (ticks / min(decode), len(recording.stamps_ns) / elapsed,
            max(error for error, _ in errors.values()))
