# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""section_node under real rclpy and DDS, alone and in the loop with airloads_node.

Its exact step, conventions and bad input; the aeroelastic loop against
``loop_matrices`` in sim time, and its decay and growth in real time.
"""

from dataclasses import replace
import math
import os
import re
import shutil
import signal
import subprocess
import sys
import time

from airfoil_ros.model import AirfoilParams
from airfoil_ros.model.aeroelastic import (
    loop_flutter_speed, loop_matrices, SectionError, structure_step,
)
from airfoil_ros.nodes.airloads_node import AirloadsNode
from airfoil_ros.nodes.common import build_qos
from airfoil_ros.nodes.section_node import SectionNode
from airfoil_ros.nodes.section_parameters import (
    section_config, section_defaults, section_markdown_table,
)
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
import numpy as np
import pytest
from rcl_interfaces.msg import Log
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64
from std_srvs.srv import Trigger

START_NS = 1_000_000_000
SECTION = section_config(section_defaults()).section
AIRFOIL = AirfoilParams(chord=0.3, speed_of_sound=340.3, mach_min=0.05, mach_max=0.95)
PARAMETER_DOCS = os.path.join(os.path.dirname(__file__), '..', 'doc', 'parameters.md')


def _stamp(message):
    return message.header.stamp.sec * 1_000_000_000 + message.header.stamp.nanosec


def _state(message):
    """[h, theta, h_dot, theta_dot] (book convention) from a joint_states message."""
    pitch, plunge = message.name.index('pitch'), message.name.index('plunge')
    return np.array([-message.position[plunge], message.position[pitch],
                     -message.velocity[plunge], message.velocity[pitch]])


class LoopRig:
    """A SectionNode (and optionally an AirloadsNode) on sim time, each with its executor.

    Spinning the executors one after the other makes the order of events within a
    tick fixed: section tick, airloads tick, then both deliveries.
    """

    def __init__(self, section=(), airloads=None):
        self.context = rclpy.Context()
        rclpy.init(context=self.context)
        sim = [Parameter('use_sim_time', value=True)]
        self.section = SectionNode(context=self.context, parameter_overrides=sim + [
            Parameter(name, value=value) for name, value in dict(section).items()])
        self.section.start(build_qos('reliable', 100))
        self.io = Node('loop_io', context=self.context)
        qos = build_qos('reliable', 1000)
        self.clock_pub = self.io.create_publisher(Clock, '/clock', 10)
        self.loads_pub = self.io.create_publisher(JointState, 'airloads', qos)
        self.joints, self.machs, self.airloads = [], [], []
        self.io.create_subscription(JointState, 'joint_states', self.joints.append, qos)
        self.io.create_subscription(Float64, 'mach', self.machs.append, qos)
        self.io.create_subscription(JointState, 'airloads', self.airloads.append, qos)
        self.perturb_client = self.io.create_client(Trigger, 'section_node/perturb')
        self.executors = []
        for node in (self.section, self.io):
            executor = SingleThreadedExecutor(context=self.context)
            executor.add_node(node)
            self.executors.append(executor)
        self.airloads_node = None
        if airloads is not None:
            self.airloads_node = AirloadsNode(context=self.context, parameter_overrides=sim + [
                Parameter(name, value=value) for name, value in airloads.items()])
            self.airloads_node.start(build_qos('reliable', 100))
            executor = SingleThreadedExecutor(context=self.context)
            executor.add_node(self.airloads_node)
            self.executors.append(executor)
        self.now_ns = START_NS
        self.spin_until(lambda: self.section.count_subscribers('/clock') > 0
                        and self.io.count_subscribers('joint_states') > 0
                        and self.section.count_publishers('airloads') > 0)

    def spin_until(self, condition, executors=None, timeout=10.0):
        end = time.monotonic() + timeout
        while not condition():
            if time.monotonic() > end:
                raise AssertionError(f'condition not met within {timeout} s')
            for executor in executors or self.executors:
                executor.spin_once(timeout_sec=0.002)

    def set_clock(self, t_ns):
        self.clock_pub.publish(Clock(clock=rclpy.time.Time(nanoseconds=t_ns).to_msg()))
        self.now_ns = t_ns

    def tick(self, expect_loads=True):
        """Advance one period; return the section's published state at the new time.

        With an AirloadsNode, ``expect_loads=False`` on the first tick: it has no
        joint state yet to compute loads from.
        """
        section_exec, io_exec = self.executors[0], self.executors[1]
        target = self.now_ns + self.section.config.period_ns
        self.set_clock(target)
        self.spin_until(lambda: self.joints and _stamp(self.joints[-1]) == target,
                        [section_exec, io_exec])
        if self.airloads_node is not None:
            # airloads_node ticks (loads stamped target - input_delay), then both nodes
            # receive what the other published at this tick.
            delay = self.airloads_node.config.inputs.delay_ns
            received = self.airloads_node._inputs.latches['joint_states']
            count = len(self.joints)
            airloads_exec = self.executors[2]
            if expect_loads:
                self.spin_until(lambda: self.airloads and _stamp(self.airloads[-1])
                                == target - delay, [airloads_exec, io_exec])
                self.spin_until(lambda: self.section._load_stamp_ns == target - delay,
                                [section_exec])
            mach = self.airloads_node._inputs.latches['mach']
            self.spin_until(lambda: received.received >= count and mach.received >= 1,
                            [airloads_exec])
        return _state(self.joints[-1])

    def publish_loads(self, names, values, stamp_ns=None):
        message = JointState(name=list(names), position=[float(v) for v in values])
        stamp_ns = self.now_ns if stamp_ns is None else stamp_ns
        message.header.stamp.sec, message.header.stamp.nanosec = divmod(stamp_ns, 10 ** 9)
        counts = self.section.counts
        before = counts['loads_received'] + counts['loads_rejected']
        self.loads_pub.publish(message)
        self.spin_until(lambda: counts['loads_received'] + counts['loads_rejected'] > before,
                        self.executors[:2])

    def perturb(self):
        self.spin_until(self.perturb_client.service_is_ready, self.executors[:2])
        future = self.perturb_client.call_async(Trigger.Request())
        self.spin_until(future.done, self.executors[:2])
        return future.result()

    def close(self):
        for executor in self.executors:
            executor.shutdown()
        for node in (self.section, self.io, self.airloads_node):
            if node is not None:
                node.destroy_node()
        self.context.try_shutdown()


@pytest.fixture
def rig():
    made = LoopRig()
    yield made
    made.close()


def test_held_loads_give_the_exact_discrete_response_and_joint_conventions(rig):
    phi, gamma = structure_step(SECTION, 30.0, 1000.0)
    assert np.allclose(rig.tick(), 0.0, atol=0)
    # Extra names and another order: C_N and C_M are found by name.
    rig.publish_loads(('cd', 'cm', 'extra', 'cn', 'alpha'), (0.0, -0.02, 5.0, 0.1, 0.0))
    expected = np.zeros(4)
    for _ in range(50):
        expected = phi @ expected + gamma @ np.array([0.1, -0.02])
        assert rig.tick() == pytest.approx(expected, rel=1e-12, abs=1e-18)
    message = rig.joints[-1]
    assert list(message.name) == ['pitch', 'plunge']
    # The joint carries -h: positive lift (C_N > 0) lifts the section, h (down) < 0.
    assert message.position[1] == pytest.approx(-expected[0], rel=1e-12)
    assert expected[0] < 0
    rig.spin_until(lambda: rig.machs, rig.executors[:2])
    assert rig.machs[-1].data == pytest.approx(30.0 / 340.3, rel=1e-15)


def test_perturb_kicks_the_free_section(rig):
    phi, _ = structure_step(SECTION, 30.0, 1000.0)
    rig.tick()
    response = rig.perturb()
    assert response.success and 'theta' in response.message
    first = rig.tick()
    kick = np.array([0.0, math.radians(1.0), 0.0, 0.0])
    assert first == pytest.approx(kick, rel=1e-15, abs=0)
    state = first
    for _ in range(100):
        state = rig.tick()
    assert state == pytest.approx(np.linalg.matrix_power(phi, 100) @ kick, rel=1e-10,
                                  abs=1e-16)


def test_bad_loads_are_rejected_and_the_last_valid_held(rig):
    phi, gamma = structure_step(SECTION, 30.0, 1000.0)
    rig.tick()
    rig.publish_loads(('cn', 'cm'), (0.05, 0.0))
    rig.publish_loads(('cn', 'cc'), (9.0, 0.0))           # no cm
    rig.publish_loads(('cn', 'cm'), (math.nan, 0.0))      # not finite
    message = JointState(name=['cn', 'cm'], position=[9.0])  # lengths differ
    rig.loads_pub.publish(message)
    rig.spin_until(lambda: rig.section.counts['loads_rejected'] == 3, rig.executors[:2])
    assert rig.section.counts['loads_received'] == 1
    state = rig.tick()
    assert state == pytest.approx(gamma @ np.array([0.05, 0.0]), rel=1e-12)
    assert rig.section.loads == (0.05, 0.0)


def test_pitch_limit_stops_the_section_and_diagnostics_say_so():
    rig = LoopRig(section={'pitch_limit': 0.01, 'perturb_pitch': 0.02,
                           'diagnostics_period': 0.05})
    reports = []
    rig.io.create_subscription(DiagnosticArray, '/diagnostics', reports.append, 10)
    try:
        for _ in range(60):                      # 60 ms of sim time, no loads
            rig.tick()
        rig.spin_until(lambda: reports, rig.executors[:2])
        status = reports[-1].status[0]
        assert status.level == DiagnosticStatus.WARN
        assert 'no airloads received' in status.message
        rig.perturb()
        stopped = rig.tick()
        assert stopped[1] == pytest.approx(0.02, rel=1e-15)
        for _ in range(60):                      # held at its last state
            assert np.all(rig.tick() == stopped)
        rig.spin_until(lambda: reports[-1].status[0].level == DiagnosticStatus.ERROR,
                       rig.executors[:2])
        assert 'stopped at pitch_limit' in reports[-1].status[0].message
        assert rig.section.set_parameters([Parameter('pitch_limit', value=0.35)])[0].successful
        rig.perturb()
        assert rig.tick() == pytest.approx([0.0, 0.02, 0.0, 0.0], rel=1e-15, abs=0)
        assert not rig.section.stopped
    finally:
        rig.close()


@pytest.mark.parametrize('name, value, pattern, at_run_time', (
    ('mu', -20.0, r'mu = -20.0 is outside \[0.001, 100000.0\]',
     r'mu out of range Min: 0.001, Max: 100000.0, value: -20.0'),
    ('sigma', 0.0, r'sigma = 0.0 is outside \[0.001, 100.0\]',
     r'sigma out of range Min: 0.001, Max: 100.0, value: 0.0'),
    ('r2', 0.01, r'r2 = 0.01 must be > x_theta\^2 = \(e - a\)\^2 = 0.01', None),
), ids=('negative-mu', 'zero-sigma', 'r2-not-above-x2'))
def test_bad_section_parameters_are_refused_at_run_time(rig, name, value, pattern,
                                                        at_run_time):
    # The descriptor's range (rclpy's message) or section_config's check (ours).
    result = rig.section.set_parameters([Parameter(name, value=value)])[0]
    assert not result.successful
    assert re.search(at_run_time or pattern, result.reason)
    assert rig.section.config.section.mu == 20.0            # keeps running as it was
    assert np.all(rig.tick() == 0.0)
    values = section_defaults()
    values[name] = value
    with pytest.raises(ValueError, match=pattern):
        section_config(values)


def test_start_up_with_a_bad_section_names_value_and_limit():
    context = rclpy.Context()
    rclpy.init(context=context)
    try:
        with pytest.raises(SectionError, match=r'r2 = 0.005 must be > x_theta\^2'):
            SectionNode(context=context, parameter_overrides=[Parameter('r2', value=0.005)])
    finally:
        context.try_shutdown()


def test_parameter_docs_list_the_section_parameters():
    with open(PARAMETER_DOCS) as stream:
        assert section_markdown_table() in stream.read()


def test_defect17_10_perturb_answers_a_burst_of_a_thousand_calls(rig):
    # rclpy's default service depth 10 answered 53 of 1000 asynchronous calls.
    client = rig.io.create_client(Trigger, 'section_node/perturb', qos_profile=QoSProfile(
        depth=1000, reliability=ReliabilityPolicy.RELIABLE))
    rig.spin_until(client.service_is_ready, rig.executors[:2])
    futures = [client.call_async(Trigger.Request()) for _ in range(1000)]
    rig.spin_until(lambda: all(f.done() for f in futures), rig.executors[:2], timeout=60.0)
    assert all(f.result().success for f in futures)


def test_defect17_13_airloads_that_stop_are_an_error_with_a_log_line():
    # Killed airloads_node: the section steps on the last loads held; that is an ERROR
    # (with the loads it holds) in diagnostics and in the ROS log, not "moves without loads".
    rig = LoopRig(section={'diagnostics_period': 0.05})
    reports, rosout = [], []
    rig.io.create_subscription(DiagnosticArray, '/diagnostics', reports.append, 10)
    rig.io.create_subscription(Log, '/rosout', rosout.append, 100)
    try:
        rig.tick()
        rig.publish_loads(('cn', 'cm'), (0.05, -0.01))
        for _ in range(120):                     # two diagnostics periods, no more loads
            rig.tick()
        rig.spin_until(lambda: reports and 'no airloads for' in reports[-1].status[0].message,
                       rig.executors[:2])
        status = reports[-1].status[0]
        assert status.level == DiagnosticStatus.ERROR
        assert 'the section steps on the last loads held (C_N = 0.05, C_M = -0.01)' in (
            status.message)
        rig.spin_until(lambda: any('no airloads for' in m.msg and m.level == Log.ERROR
                                   for m in rosout), rig.executors[:2])
    finally:
        rig.close()


def test_defect17_14_an_integer_mu_is_taken_as_a_double():
    # -p mu:=20 was refused by section_node (declared as a double), taken by airloads_node.
    context = rclpy.Context()
    rclpy.init(context=context)
    try:
        node = SectionNode(context=context, parameter_overrides=[Parameter('mu', value=20),
                                                                 Parameter('density', value=1)])
        assert node.config.section.mu == 20.0 and node.get_parameter('mu').value == 20.0
        assert node.set_parameters([Parameter('mu', value=30)])[0].successful
        assert node.get_parameter('mu').value == 30.0
        node.destroy_node()
    finally:
        context.try_shutdown()


# --- the loop with airloads_node ------------------------------------------------------

def _airloads_parameters(delay_s, section=SECTION):
    return {'input_mode': 'joint_states', 'plunge_joint': 'plunge',
            'pitch_axis': section.pitch_axis, 'chord': 2 * section.semichord,
            'speed_of_sound': 340.3, 'input_delay': delay_s, 'tick_source': 'timer',
            'publish_separate': False,
            # the loop model's first-order hold of the joint states, on time
            'interpolation': 'linear', 'underrun_policy': 'hold'}


@pytest.mark.parametrize('ratio', (0.9, 1.1), ids=('below', 'above'))
def test_dds_loop_in_sim_time_is_the_loop_model(ratio):
    # One tick of input_delay (d = 1); from rest, then ~/perturb: X = [x, z, x_prev].
    speed = ratio * loop_flutter_speed(SECTION, AIRFOIL, 1000.0, 1,
                                       speeds=np.linspace(25.0, 40.0, 16))
    rig = LoopRig(section={'speed': speed}, airloads=_airloads_parameters(1e-3))
    try:
        assert np.all(rig.tick(expect_loads=False) == 0.0)
        for _ in range(5):
            assert np.all(rig.tick() == 0.0)
        rig.perturb()
        loop = loop_matrices(SECTION, AIRFOIL, speed, 1000.0, 1)
        state = np.zeros(loop.transition.shape[0])
        state[1] = math.radians(1.0)
        assert rig.tick() == pytest.approx(state[:4], rel=1e-15)
        worst = 0.0
        for _ in range(300):
            state = loop.transition @ state
            worst = max(worst, np.max(np.abs(rig.tick() - state[:4])
                                      / np.maximum(np.abs(state[:4]).max(), 1e-300)))
        assert worst < 1e-9
        growth = loop.growth_rate()
        assert (growth > 0) == (ratio > 1)
    finally:
        rig.close()


BIN = os.path.dirname(sys.executable)


def _start(name, parameters):
    path = shutil.which(name, path=BIN + os.pathsep + os.environ.get('PATH', ''))
    assert path is not None, f'{name} is not installed: pip install -e .'
    arguments = [path, '--ros-args']
    for key, value in parameters.items():
        arguments += ['-p', f'{key}:={value}']
    return subprocess.Popen(arguments, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            text=True)


# The same nondimensional section (same k and M at flutter), 3.3 times larger and slower:
# b = 0.5 m, omega_theta = 30 rad/s. The loop's tick and its DDS delays are then short
# against the structural period, so the test holds on a loaded machine.
SLOW = replace(SECTION, semichord=0.5, omega_theta=30.0)
SLOW_AIRFOIL = replace(AIRFOIL, chord=1.0)


@pytest.mark.parametrize('ratio', (0.8, 1.2), ids=('below-decays', 'above-grows'))
def test_dds_loop_in_real_time_decays_below_and_grows_above_flutter(ratio):
    # In real time the loads a tick uses are older than one tick, and on a loaded
    # machine much older (missed ticks, stalls). The loop model of SLOW at 0.8 x its
    # flutter speed (33.35 m/s) decays at -1.3 1/s with 1 tick of delay, -1.9 with 8,
    # -0.46 with 32; at 1.2 it grows at +3.7 to +2.6 1/s over the same delays. (The
    # shipped section at 0.8 x decays at -5.9 1/s with 1 tick but grows with 16.)
    speed = ratio * loop_flutter_speed(SLOW, SLOW_AIRFOIL, 1000.0, 1,
                                       speeds=np.linspace(25.0, 40.0, 16))
    airloads = {key: value for key, value in _airloads_parameters(1e-3, SLOW).items()
                if key != 'tick_source'}
    section = {'speed': speed, 'perturb_pitch': 0.005, 'semichord': SLOW.semichord,
               'omega_theta': SLOW.omega_theta}
    processes = [_start('airloads_node', airloads),
                 _start('section_node', section)]
    rig = None
    try:
        rig = LoopRig.__new__(LoopRig)            # a probe only: no node of its own
        rig.context = rclpy.Context()
        rclpy.init(context=rig.context)
        rig.io = Node('loop_probe', context=rig.context)
        pitch, loads = [], []
        qos = build_qos('reliable')
        rig.io.create_subscription(
            JointState, 'joint_states',
            lambda m: pitch.append((time.monotonic(), m.position[0])), qos)
        rig.io.create_subscription(JointState, 'airloads', loads.append, qos)
        client = rig.io.create_client(Trigger, 'section_node/perturb')
        executor = SingleThreadedExecutor(context=rig.context)
        executor.add_node(rig.io)
        rig.executors = [executor]
        # The loop is closed once loads flow and section_node subscribes to them.
        rig.spin_until(lambda: client.service_is_ready() and len(loads) > 200
                       and rig.io.count_subscribers('airloads') >= 2, timeout=30.0)
        future = client.call_async(Trigger.Request())
        rig.spin_until(future.done)
        start = time.monotonic()
        rig.spin_until(lambda: time.monotonic() - start > 3.3, timeout=8.0)
        times = np.array([t for t, _ in pitch]) - start
        values = np.array([v for _, v in pitch])
        early = np.abs(values[(times > 0.05) & (times < 0.3)]).max()
        late = np.abs(values[(times > 3.0) & (times < 3.3)]).max()
        # Predicted over 2.95 s: a factor exp(-0.46 * 2.95) = 1/3.9 at the slowest decay
        # above (1/46 with one tick), exp(2.6 * 2.95) = 2000 at the slowest growth.
        if ratio > 1:
            assert late > 3 * early
        else:
            assert late < early / 3
    finally:
        for process in processes:
            process.send_signal(signal.SIGINT)
        for process in processes:
            process.communicate(timeout=30)
        if rig is not None:
            rig.executors[0].shutdown()
            rig.io.destroy_node()
            rig.context.try_shutdown()


def test_flutter_demo_runs_the_loop_and_reports_its_figures():
    from airfoil_ros.tools.demo.flutter import run_loop
    lines = []
    result = run_loop(1.2, 1.0, print_line=lines.append,
                      domain_id=int(os.environ.get('ROS_DOMAIN_ID', '51')))
    assert result is not None
    assert result['speed'] == pytest.approx(1.2 * result['loop_speed'], rel=1e-12)
    assert result['predicted'] > 0 and result['predicted_effective'] > 0
    assert result['summary']['ticks'] > 500 and result['summary']['loads_received'] > 300
    assert 'predicted growth rate' in lines[0] and len(lines) >= 3
