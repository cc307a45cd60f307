# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""What a wing's ``airloads`` message costs: bytes, bandwidth, publish time (issue 19).

``python -m airfoil_ros.tools.bench.wing_message [N ...]`` prints, for each number
of sections N, the bytes of one message (7 names and values a section), the
bandwidth at 1 kHz, and the CPU time of one publish (no subscriber) of the
message as an rclpy object (names converted at every publish) and as the
bytes of ``bag.joint_state_template`` (the node's way); then the same for a
compact form measured before any is offered: the values alone, as the CDR bytes
of a ``std_msgs/Float64MultiArray`` with the (sections, fields) layout (no names),
its bytes and the CPU time of one publish of them.
"""

import sys
import time

from airfoil_ros.bag.joint_state_template import JointStateTemplate
from airfoil_ros.interface import AIRLOADS_FIELDS, AIRLOADS_FRAME
import numpy as np

COUNTS = (1, 10, 50, 200, 1000)


def _cpu_us(call, repeats):
    """Median CPU time of ``call()`` [us] over ``repeats`` runs of 20 calls."""
    times = []
    for _ in range(repeats):
        start = time.thread_time_ns()
        for _ in range(20):
            call()
        times.append((time.thread_time_ns() - start) / 20e3)
    return float(np.median(times))


def message_figures(count, publisher_of, compact_publisher_of, repeats=15):
    """Return the figures of N sections' message and of its compact form.

    (bytes, MB/s at 1 kHz, rclpy publish us, template publish us, compact bytes,
    compact publish us). ``publisher_of()`` returns a JointState publisher with no
    subscriber, ``compact_publisher_of()`` a Float64MultiArray one.
    """
    from rclpy.serialization import serialize_message
    from std_msgs.msg import Float64MultiArray, MultiArrayDimension
    from sensor_msgs.msg import JointState
    names = [f's{index:03d}/{field}' for index in range(count) for field in AIRLOADS_FIELDS]
    values = np.random.default_rng(count).normal(size=len(names))
    template = JointStateTemplate(names, AIRLOADS_FRAME)
    publisher = publisher_of()
    message = JointState(name=names)
    message.header.frame_id = AIRLOADS_FRAME

    def as_object():
        message.position = values.tolist()
        message.header.stamp.sec += 1
        publisher.publish(message)

    def as_bytes():
        publisher.publish(template(1_000_000_000, values))

    compact = Float64MultiArray(data=values.tolist())
    compact.layout.dim = [
        MultiArrayDimension(label='sections', size=count, stride=len(names)),
        MultiArrayDimension(label='fields', size=len(AIRLOADS_FIELDS),
                            stride=len(AIRLOADS_FIELDS))]
    compact_bytes = serialize_message(compact)
    compact_publisher = compact_publisher_of()

    def as_compact_bytes():
        compact_publisher.publish(compact_bytes)

    return (template.size, template.size * 1e-3, _cpu_us(as_object, repeats),
            _cpu_us(as_bytes, repeats), len(compact_bytes), _cpu_us(as_compact_bytes, repeats))


def run_message_benchmark(counts=COUNTS, print_line=print):
    """Print the message figures of each section count."""
    import rclpy
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64MultiArray
    context = rclpy.Context()
    rclpy.init(context=context)
    node = rclpy.create_node('wing_message_bench', context=context)
    try:
        print_line('wing airloads message (JointState, 7 values a section; CPU of one '
                   'publish, no subscriber, median of 15 x 20)')
        print_line(f"  {'sections':>8s} {'bytes':>9s} {'MB/s @1kHz':>11s} "
                   f"{'rclpy msg us':>13s} {'bytes us':>9s} {'compact B':>10s} "
                   f"{'compact us':>11s}")
        for count in counts:
            size, bandwidth, object_us, bytes_us, compact_size, compact_us = message_figures(
                count, lambda: node.create_publisher(JointState, f'airloads_{count}', 10),
                lambda: node.create_publisher(Float64MultiArray, f'compact_{count}', 10))
            print_line(f'  {count:8d} {size:9d} {bandwidth:11.2f} {object_us:13.1f} '
                       f'{bytes_us:9.1f} {compact_size:10d} {compact_us:11.1f}')
    finally:
        node.destroy_node()
        context.try_shutdown()


if __name__ == '__main__':
    run_message_benchmark([int(arg) for arg in sys.argv[1:]] or COUNTS)
