# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""A test rig around a real AirloadsNode: real rclpy, real DDS, sim time from /clock."""

import resource
import time

from airfoil_ros.bag.record import AIRLOADS_FIELDS
from airfoil_ros.nodes.airloads_node import AirloadsNode
from airfoil_ros.nodes.common import build_qos
from diagnostic_msgs.msg import DiagnosticArray
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64
from std_srvs.srv import Trigger

START_NS = 1_000_000_000


class Rig:
    """One AirloadsNode under sim time plus the publishers and listeners a test needs."""

    def __init__(self, sim_time=True, namespace='', publisher_reliability='reliable',
                 **overrides):
        self.context = rclpy.Context()
        rclpy.init(context=self.context)
        parameters = [Parameter('use_sim_time', value=sim_time)]
        parameters += [Parameter(name, value=value) for name, value in overrides.items()]
        self.node = AirloadsNode(context=self.context, parameter_overrides=parameters,
                                 namespace=namespace)
        node_parameter = self.node.get_parameter
        # As main() builds them: from the node's reliability parameters.
        self.node.start(build_qos(node_parameter('input_reliability').value, 10),
                        build_qos(node_parameter('output_reliability').value, 10))
        self.io = Node('rig_io', context=self.context, namespace=namespace)
        qos = build_qos('reliable', 100)
        publisher_qos = build_qos(publisher_reliability, 100)
        self.inputs = {name: self.io.create_publisher(Float64, name, publisher_qos)
                       for name in ('alpha', 'q', 'mach')}
        self.samples = {name: self.io.create_publisher(JointState, name, qos)
                        for name in ('inputs', 'joint_states')}
        self.clock_pub = self.io.create_publisher(Clock, '/clock', 10)
        self.airloads = []
        self.diagnostics = []
        self.io.create_subscription(JointState, 'airloads', self.airloads.append, qos)
        # Only this node's statuses: other nodes in the domain publish on /diagnostics too.
        name = self.node.get_fully_qualified_name()
        self.io.create_subscription(DiagnosticArray, '/diagnostics', lambda message: (
            self.diagnostics.append(message) if message.status[0].name == name else None), 10)
        self.reset_client = self.io.create_client(Trigger, 'airloads_node/reset')
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.executor.add_node(self.io)
        self.now_ns = None
        self.spin_until(lambda: (self.node.count_subscribers('/clock') > 0 or not sim_time)
                        and all(self.node.count_publishers(name) > 0 for name in self.inputs))

    def spin_until(self, condition, timeout=5.0):
        """Spin both nodes until ``condition()``; fail after ``timeout`` seconds."""
        end = time.monotonic() + timeout
        while not condition():
            if time.monotonic() > end:
                raise AssertionError(f'condition not met within {timeout} s')
            self.executor.spin_once(timeout_sec=0.01)

    def spin_for(self, seconds):
        """Spin both nodes for ``seconds`` of wall time."""
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.01)

    def send(self, **values):
        """Publish inputs and wait until the node has received (or rejected) each."""
        latches = self.node._inputs.latches
        before = {name: latches[name].received + latches[name].rejected for name in values}
        for name, value in values.items():
            self.inputs[name].publish(Float64(data=float(value)))
        self.spin_until(lambda: all(latches[name].received + latches[name].rejected
                                    > before[name] for name in values))

    def send_sample(self, topic, stamp_ns, names, positions, velocities=()):
        """Publish one JointState on ``topic``; wait until it is received or rejected."""
        latch = self.node._inputs.latches[topic]
        before = latch.received + latch.rejected
        message = JointState(name=list(names), position=[float(v) for v in positions],
                             velocity=[float(v) for v in velocities])
        message.header.stamp = rclpy.time.Time(nanoseconds=stamp_ns).to_msg()
        self.samples[topic].publish(message)
        self.spin_until(lambda: latch.received + latch.rejected > before)

    def set_clock(self, t_ns):
        """Publish /clock = ``t_ns`` and wait until the node's clock shows it."""
        self.clock_pub.publish(Clock(clock=rclpy.time.Time(nanoseconds=t_ns).to_msg()))
        self.spin_until(lambda: self.node.get_clock().now().nanoseconds == t_ns)
        self.now_ns = t_ns

    def tick(self, periods=1, expect_output=True):
        """Advance sim time by ``periods`` ticks; return the airloads published at it."""
        period = self.node.config.period_ns
        target = (self.now_ns if self.now_ns is not None else START_NS) + periods * period
        count = len(self.airloads)
        self.set_clock(target)
        if not expect_output:
            self.spin_for(0.05)
            return None
        inputs = self.node.config.inputs
        stamp = target - (inputs.delay_ns if inputs.stamped else 0)
        self.spin_until(lambda: len(self.airloads) > count and stamp_ns(self.airloads[-1])
                        == stamp)
        return dict(zip(AIRLOADS_FIELDS, self.airloads[-1].position))

    def reset(self):
        """Call ~/reset and return the response."""
        self.spin_until(self.reset_client.service_is_ready)
        future = self.reset_client.call_async(Trigger.Request())
        self.spin_until(future.done)
        return future.result()

    def latest_diagnostics(self):
        """Advance sim time past a diagnostics period (whole ticks); return its status.

        Returns the status and its values as a dict, from the first diagnostics
        message stamped at or after the new time.
        """
        tick = self.node.config.period_ns
        period_ns = int(self.node.get_parameter('diagnostics_period').value * 1e9)
        target = self.now_ns + (period_ns // tick + 1) * tick
        self.set_clock(target)
        self.spin_until(lambda: self.diagnostics and stamp_ns(self.diagnostics[-1]) >= target)
        status = self.diagnostics[-1].status[0]
        return status, {kv.key: kv.value for kv in status.values}

    def close(self):
        """Destroy everything this rig made."""
        self.executor.shutdown()
        self.node.destroy_node()
        self.io.destroy_node()
        self.context.try_shutdown()


def full_disk_rig(path, **overrides):
    """Build a Rig logging to ``path`` whose writer process fails its writes after 20 kB.

    The writer process inherits a 20 kB file-size limit: its writes then fail with
    EFBIG (Python ignores SIGXFSZ), as a full disk fails them with ENOSPC.
    """
    soft, hard = resource.getrlimit(resource.RLIMIT_FSIZE)
    resource.setrlimit(resource.RLIMIT_FSIZE, (20_000, hard))
    try:
        return Rig(mcap_path=str(path), log_flush_period=0.05, **overrides)
    finally:
        resource.setrlimit(resource.RLIMIT_FSIZE, (soft, hard))


def stamp_ns(message):
    """Return the header stamp of ``message`` [ns]."""
    return message.header.stamp.sec * 1_000_000_000 + message.header.stamp.nanosec
