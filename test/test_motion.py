# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The standard forcings against closed forms and their own definitions."""

import math
import time

from airfoil_ros.motion import (
    build_motion, CsvMotion, omega_from_reduced_frequency, PitchOscillation, Ramp,
    RotorSection,
)
from airfoil_ros.nodes.motion_node import motion_defaults
import numpy as np
import pytest

CHORD, A = 0.3, 340.3


def _values(**changes):
    values = motion_defaults()
    values.update(changes)
    return values


def test_reduced_frequency():
    # k = omega c / (2 V): at M = 0.4, k = 0.075, V = 136.12 m/s, omega = 68.06 rad/s.
    omega = omega_from_reduced_frequency(0.075, 0.4, CHORD, A)
    assert omega == pytest.approx(2 * 0.075 * 0.4 * A / CHORD, rel=1e-15)
    assert omega * CHORD / (2 * 0.4 * A) == pytest.approx(0.075, rel=1e-15)


@pytest.mark.parametrize('motion', (
    PitchOscillation(0.4, 0.05, 0.08, 68.0, CHORD, A, harmonics=((3, 0.01, 0.3),)),
    RotorSection(0.5, 0.2, 0.07, 0.05, 1.0, 5.0, CHORD, A),
), ids=('pitch', 'rotor'))
def test_pitch_rate_is_alpha_dot_c_over_v(motion):
    t = np.linspace(0.0, 0.3, 300_001)
    alpha, q, mach = motion(t)
    alpha_dot = np.gradient(alpha, t)
    np.testing.assert_allclose(q[1:-1], (alpha_dot * CHORD / (mach * A))[1:-1],
                               rtol=0, atol=1e-6 * np.max(np.abs(q)))


def test_pitch_harmonics_add_up():
    motion = PitchOscillation(0.4, 0.05, 0.08, 68.0, CHORD, A, harmonics=((3, 0.01, 0.3),))
    t = np.array([0.0, 0.01, 0.123])
    expected = 0.05 + 0.08 * np.sin(68.0 * t) + 0.01 * np.sin(3 * 68.0 * t + 0.3)
    np.testing.assert_allclose(motion(t)[0], expected, rtol=1e-15)


def test_ramp_starts_and_stops_with_its_rate():
    motion = Ramp(0.2, 0.0, math.radians(10.0), 2.0, 0.1, CHORD, A)
    alpha, q, mach = motion(np.array([0.0, 0.1, 0.15, 0.2, 1.0]))
    np.testing.assert_allclose(alpha, [0.0, 0.0, 0.1, math.radians(10.0), math.radians(10.0)],
                               rtol=1e-15)
    assert q[2] == pytest.approx(2.0 * CHORD / (0.2 * A), rel=1e-15)
    assert q[0] == q[4] == 0.0 and np.all(mach == 0.2)


def test_plunge_and_step_from_parameters():
    plunge = build_motion('plunge', _values(alpha_amplitude=0.03, mach=0.2, k=0.125))
    omega = omega_from_reduced_frequency(0.125, 0.2, CHORD, A)
    alpha, q, _ = plunge(math.pi / (2 * omega))
    assert alpha == pytest.approx(0.03, rel=1e-12) and q == 0.0
    step = build_motion('step', _values(alpha_mean=0.0, alpha_end=0.1, start_time=0.5))
    assert step(np.array([0.49, 0.5]))[0].tolist() == [0.0, 0.1]


def test_csv_motion_interpolates_holds_and_loops(tmp_path):
    path = tmp_path / 'motion.csv'
    path.write_text('time,alpha,q,mach\n0,0,0,0.3\n1,0.1,0.01,0.5\n')
    alpha, q, mach = CsvMotion(path)(np.array([0.5, 2.0]))
    np.testing.assert_allclose(alpha, [0.05, 0.1], rtol=1e-15)
    np.testing.assert_allclose(mach, [0.4, 0.5], rtol=1e-15)
    looped = CsvMotion(path, loop=True)(1.25)
    assert looped[0] == pytest.approx(0.025, rel=1e-12)


@pytest.mark.parametrize('text, pattern', (
    ('time,alpha,q,mach\n0,0,0,0.3\n', 'at least 2 rows'),
    ('0,0,0,0.3\n0,0.1,0,0.3\n', 'time must increase strictly'),
    ('0,0,x,0.3\n1,0,0,0.3\n', 'expected numbers'),
), ids=('one-row', 'time', 'text'))
def test_bad_csv_files_are_rejected(tmp_path, text, pattern):
    path = tmp_path / 'bad.csv'
    path.write_text(text)
    with pytest.raises(ValueError, match=pattern):
        CsvMotion(path)


def test_unknown_motion_and_bad_harmonics():
    with pytest.raises(ValueError, match=r"motion = 'wiggle' is not one of"):
        build_motion('wiggle', _values())
    with pytest.raises(ValueError, match=r'harmonics = \[3.0, 0.1\]: expected'):
        build_motion('pitch', _values(harmonics=[3.0, 0.1]))


@pytest.mark.parametrize('kind', ('pitch', 'plunge', 'rotor'))
def test_joint_motion_gives_the_motion_back_through_the_kinematics(kind):
    from airfoil_ros.model import joint_inputs
    from airfoil_ros.motion import joint_motion
    motion = build_motion(kind, _values(motion=kind, mach_amplitude=0.1, alpha_mean=0.02))
    t = np.linspace(0.0, 0.3, 301)
    theta, theta_dot, h, h_dot = joint_motion(motion, t, CHORD, A)
    alpha, q, mach = motion(t)
    got_alpha, got_q = joint_inputs(theta, theta_dot, h_dot, mach, CHORD, A)
    np.testing.assert_allclose(got_alpha, alpha, rtol=0, atol=1e-15)
    np.testing.assert_allclose(got_q, q, rtol=0, atol=1e-15)
    if kind == 'plunge':                  # a real plunge: h_dot is the derivative of h
        assert np.ptp(theta) == 0 and np.ptp(h) > 0.1
        np.testing.assert_allclose(np.gradient(h, t)[5:-5], h_dot[5:-5], rtol=0,
                                   atol=1e-3 * np.max(np.abs(h_dot)))
    else:
        assert np.all(h == 0) and np.all(h_dot == 0)


@pytest.mark.parametrize('name, value, pattern', (
    ('motion', 'spin', "motion = 'spin' is not one of: pitch, plunge, ramp"),
    ('output', 'udp', "output = 'udp' is not one of: topics, stamped, joint_states, all"),
    ('qos', 'fast', "qos = 'fast' is not one of: reliable, sensor_data"),
    ('rate_hz', 0.0, r'rate_hz = 0.0 is outside \[0.1, 10000.0\]'),
    ('realtime_priority', 100, r'realtime_priority = 100 is outside \[0, 99\]'),
    ('harmonics', [3.0, 'x', 0.0], r"harmonics = \[3.0, 'x', 0.0\]: expected a list of numbers"),
), ids=('motion', 'output', 'qos', 'rate', 'priority', 'harmonics'))
def test_motion_node_parameters_name_the_accepted_values(name, value, pattern):
    from airfoil_ros.nodes.motion_node import motion_config
    with pytest.raises(ValueError, match=pattern):
        motion_config(_values(**{name: value}))


def test_motion_node_changes_its_motion_at_run_time_and_refuses_bad_values():
    import rclpy
    from rclpy.parameter import Parameter
    from airfoil_ros.nodes.motion_node import MotionNode
    context = rclpy.Context()
    rclpy.init(context=context)
    node = MotionNode(context=context)
    try:
        assert node.set_parameters([Parameter('alpha_amplitude', value=0.2)])[0].successful
        assert node.motion.amplitude == 0.2
        assert node.set_parameters([Parameter('rate_hz', value=500.0)])[0].successful
        assert node._new_rate == 500.0                         # from the next tick on
        assert node.config.period_ns == 1_000_000
        refused = node.set_parameters([Parameter('motion', value='spin')])[0]
        assert not refused.successful and 'is not one of: pitch' in refused.reason
        fixed = node.set_parameters([Parameter('output', value='all')])[0]
        assert not fixed.successful and 'read-only' in fixed.reason
        assert node.motion.amplitude == 0.2
    finally:
        node.destroy_node()
        context.try_shutdown()


class SimMotion:
    """A MotionNode on sim time publishing stamped samples, and a probe driving /clock."""

    def __init__(self, origin, **parameters):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.node import Node
        from rclpy.parameter import Parameter
        from rosgraph_msgs.msg import Clock
        from sensor_msgs.msg import JointState
        from airfoil_ros.nodes.motion_node import MotionNode
        self.context = rclpy.Context()
        rclpy.init(context=self.context)
        overrides = dict(use_sim_time=True, output='stamped', time_origin_ns=origin,
                         rate_hz=1000.0, **parameters)
        self.node = MotionNode(context=self.context, parameter_overrides=[
            Parameter(name, value=value) for name, value in overrides.items()])
        self.probe = Node('motion_probe', context=self.context)
        self.received = []
        self.probe.create_subscription(JointState, 'inputs', self.received.append, 100)
        self._clock = self.probe.create_publisher(Clock, '/clock', 10)
        self._clock_type = Clock
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.executor.add_node(self.probe)
        self.node.start()
        self.spin_until(lambda: self.node.count_subscribers('/clock')
                        and self.probe.count_publishers('inputs'))

    def spin_until(self, condition):
        end = time.monotonic() + 5.0
        while not condition():
            assert time.monotonic() < end, 'condition not met within 5 s'
            self.executor.spin_once(timeout_sec=0.01)

    def stamps(self):
        return [m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec
                for m in self.received]

    def set_clock(self, now, sample=True):
        """Publish /clock = ``now`` [ns]; wait for the sample stamped ``now`` (or 50 ms)."""
        from rclpy.time import Time
        self._clock.publish(self._clock_type(clock=Time(nanoseconds=now).to_msg()))
        if sample:
            self.spin_until(lambda: self.received and self.stamps()[-1] == now)
        else:
            end = time.monotonic() + 0.05
            while time.monotonic() < end:
                self.executor.spin_once(timeout_sec=0.01)

    def close(self):
        self.executor.shutdown()
        self.node.destroy_node()
        self.probe.destroy_node()
        self.context.try_shutdown()


def test_motion_node_samples_every_period_through_a_stall():
    # Sim time jumps 5 periods at once: the samples of the missed instants follow,
    # each stamped with its instant and holding the motion there.
    origin = 1_000_000_000
    rig = SimMotion(origin)
    try:
        for now in (origin, origin + 1_000_000, origin + 6_000_000, origin + 7_000_000):
            rig.set_clock(now)
        stamps = rig.stamps()
        assert stamps == [origin + i * 1_000_000 for i in range(8)]
        assert rig.node.caught_up == 4 and rig.node.skipped == 0
        motion = rig.node.motion
        for stamp, message in zip(stamps, rig.received):
            alpha, q, mach = (float(v) for v in motion((stamp - origin) * 1e-9))
            assert list(message.position) == pytest.approx([alpha, mach, q], abs=1e-15)
    finally:
        rig.close()


def test_defect17_02_motion_node_skips_a_jump_beyond_max_catch_up_and_follows_it_back():
    # max_catch_up 10 ms: a /clock jump of 50 periods publishes the sample of its
    # instant only (49 skipped, counted); /clock going back restarts the grid there
    # (the ROS timer, reset by the jump, fires from the next period on).
    ms = 1_000_000
    origin = 1_000_000_000
    rig = SimMotion(origin, max_catch_up=0.01)
    try:
        for now in (origin, origin + ms, origin + 51 * ms, origin + 52 * ms):
            rig.set_clock(now)
        rig.set_clock(origin + 20 * ms, sample=False)
        for now in (origin + 21 * ms, origin + 22 * ms):
            rig.set_clock(now)
        assert rig.stamps()[:4] == [origin + k * ms for k in (0, 1, 51, 52)]
        assert rig.stamps()[-2:] == [origin + 21 * ms, origin + 22 * ms]
        assert all(origin + 20 * ms <= t <= origin + 21 * ms for t in rig.stamps()[4:-1])
        assert rig.node.skipped == 49 and rig.node.caught_up == 0
        assert rig.node._ticker.jump_count == 2
    finally:
        rig.close()
