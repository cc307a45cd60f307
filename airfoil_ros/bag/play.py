# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""``airfoil-ros play``: publish a bag's input topics with their original timing.

For driving ``airloads_node`` from a recording where ``ros2 bag play`` is not
installed (the same files play with ``ros2 bag play`` in a ROS install). With
``clock``, ``/clock`` is published at every recorded tick time (the stamps of
``/airloads``), so a node under ``use_sim_time`` ticks at the recorded times;
where an input was logged at the very instant of a tick, play waits until the
node has published that tick's loads (same header stamp as recorded) before it
sends the input, so the node's tick sees what the recorded one saw.
"""

from collections import defaultdict
import struct
import time

from airfoil_ros.bag.reader import iter_raw
from airfoil_ros.bag.rosbag2 import BagError, message_class, profile_from_yaml
import rclpy
from rclpy.duration import Duration
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message
from rosgraph_msgs.msg import Clock

# The node's input topics (the last name component): the three scalars, and the
# stamped JointState inputs of the ``stamped`` and ``joint_states`` input modes.
INPUT_NAMES = ('alpha', 'q', 'mach', 'inputs', 'joint_states')
TICK_NAME = 'airloads'
TICK_PAUSE_S = 0.005            # without a node publishing the loads: a fixed pause
# Longest wait for the node's loads of a tick (normally a few ms; a loaded machine
# stalls a node for seconds now and then): the ticks it ran out on are reported.
TICK_WAIT_S = 5.0
ACK_TIMEOUT_S = 2.0
_HEADER_STAMP = struct.Struct('<iI')       # std_msgs/Header stamp, behind the CDR header


def _header_stamp_ns(data):
    sec, nanosec = _HEADER_STAMP.unpack_from(data, 4)
    return sec * 1_000_000_000 + nanosec


class _TickListener:
    """The header stamps of the loads the driven node publishes."""

    def __init__(self, node, topic, message_type):
        self.stamps = set()
        self.missed = 0                 # ticks whose loads did not come within TICK_WAIT_S
        self._node, self._topic = node, topic
        node.create_subscription(message_type, topic, self._on_loads, QoSProfile(
            depth=1000, reliability=ReliabilityPolicy.BEST_EFFORT))   # matches either kind
        self._executor = SingleThreadedExecutor(context=node.context)
        self._executor.add_node(node)

    def _on_loads(self, message):
        self.stamps.add(message.header.stamp.sec * 1_000_000_000 + message.header.stamp.nanosec)

    def close(self):
        """Stop the executor (the node is destroyed by its owner)."""
        self._executor.shutdown()

    def wait_for(self, stamp_ns):
        """Spin until loads stamped ``stamp_ns`` arrived (at most TICK_WAIT_S); return [s]."""
        begin = time.monotonic()
        if not self._node.count_publishers(self._topic):
            time.sleep(TICK_PAUSE_S)
            return TICK_PAUSE_S
        while stamp_ns not in self.stamps:
            if time.monotonic() - begin > TICK_WAIT_S:
                self.missed += 1
                break
            self._executor.spin_once(timeout_sec=0.002)
        return time.monotonic() - begin


def _namespace_and_name(topic):
    namespace, _, name = topic.rpartition('/')
    return namespace or '/', name


def _events(path, clock, namespace=None):
    """(log time ns, topic, raw bytes, schema name, qos yaml) in log-time order.

    The input topics are found by their last name component, in the one
    namespace the bag records them in (``namespace`` chooses when there are
    several). Every message is checked to decode as its type before anything is
    published, so a damaged bag is refused whole.
    """
    names = INPUT_NAMES + ((TICK_NAME,) if clock else ())
    found = defaultdict(list)
    for schema, channel, message in iter_raw(path):
        space, name = _namespace_and_name(channel.topic)
        if name in names:
            found[space].append((message.log_time, channel.topic, message.data, schema.name,
                                 channel.metadata.get('offered_qos_profiles', '')))
    if namespace is not None:
        namespace = '/' + namespace.strip('/') if namespace.strip('/') else '/'
        if namespace not in found:
            raise BagError(f'{path} has no input topics under the namespace {namespace} '
                           f'(it has them under: {", ".join(sorted(found)) or "none"})')
    elif len(found) > 1:
        raise BagError(f'{path} has input topics under several namespaces '
                       f'({", ".join(sorted(found))}): choose one with --namespace')
    events = found.get(namespace, []) if namespace else next(iter(found.values()), [])
    if not any(_namespace_and_name(event[1])[1] in INPUT_NAMES for event in events):
        raise BagError(f'{path} has none of the input topics {", ".join(INPUT_NAMES)} '
                       '(in any namespace)')
    classes = {}
    for stamp, topic, data, type_name, _ in events:
        if topic.endswith('/' + TICK_NAME):
            continue
        cls = classes.get(type_name) or classes.setdefault(type_name, message_class(type_name))
        try:
            deserialize_message(data, cls)
        except Exception as error:  # noqa: B902 (rclpy raises its RMWError on bad CDR)
            raise BagError(f'{path}: the {topic} message logged at {stamp} ns does not decode '
                           f'as {type_name} ({type(error).__name__}): the bag is damaged, '
                           'nothing published') from None
    # Write order breaks ties of equal log times (sim time: an input received at
    # the instant of the tick it follows).
    events.sort(key=lambda event: event[0])
    return events


def play(path, rate=1.0, clock=False, namespace=None, domain_id=None, print_line=print,
         discovery_timeout=10.0):
    """Publish the bag's inputs (and /clock) in real time scaled by ``rate``.

    The recorded CDR is published as it is, so stamped inputs keep their stamps.
    """
    if not 0 < rate < float('inf'):
        raise ValueError(f'rate = {rate} must be a finite number > 0')
    events = _events(path, clock, namespace)
    kinds = {}                                      # topic -> (message class, QoS profile)
    for _, topic, _, type_name, qos in events:
        if topic not in kinds:
            kinds[topic] = ((Clock, QoSProfile(depth=10)) if topic.endswith('/' + TICK_NAME)
                            else (message_class(type_name),
                                  profile_from_yaml(qos) if qos else QoSProfile(depth=10)))
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=domain_id)
    node = Node('airfoil_play', context=context)
    publishers = {topic: node.create_publisher(cls, '/clock' if cls is Clock else topic,
                                               profile)
                  for topic, (cls, profile) in kinds.items()}
    ticks = next((_TickListener(node, topic, message_class(type_name))
                  for _, topic, _, type_name, _ in events if topic.endswith('/' + TICK_NAME)),
                 None)
    # Reliable delivery starts only once a subscriber has matched: wait for one on
    # every topic (up to discovery_timeout), as a first sample lost changes a run.
    deadline = time.monotonic() + discovery_timeout
    while time.monotonic() < deadline and not all(
            publisher.get_subscription_count() for publisher in publishers.values()):
        time.sleep(0.05)
    time.sleep(0.2)
    print_line(f'playing {len(events)} messages from {path} at rate {rate:g}')
    first = events[0][0]
    start = time.monotonic()
    published = 0
    try:
        for index, (stamp, topic, data, _, _) in enumerate(events):
            delay = start + (stamp - first) * 1e-9 / rate - time.monotonic()
            if delay > 0:
                time.sleep(delay)
            if topic.endswith('/' + TICK_NAME):
                publishers[topic].publish(Clock(clock=rclpy.time.Time(
                    nanoseconds=stamp).to_msg()))
                if index + 1 < len(events) and events[index + 1][0] == stamp:
                    # Under sim time an input can be logged at the very instant of the
                    # tick before it: let the node finish that tick first.
                    start += ticks.wait_for(_header_stamp_ns(data))
            else:
                publishers[topic].publish(data)        # CDR bytes, as recorded
            published += 1
        for publisher in publishers.values():     # reliable: the last samples arrive too
            publisher.wait_for_all_acked(Duration(seconds=ACK_TIMEOUT_S))
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if ticks is not None:
            ticks.close()
        node.destroy_node()
        context.try_shutdown()
    print_line(f'published {published} messages')
    if ticks is not None and ticks.missed:
        print_line(f'{ticks.missed} ticks: the node published no loads within {TICK_WAIT_S:g} s; '
                   'the inputs logged at their instant went out without them (the node may '
                   'have stepped on them early)')
    return published
