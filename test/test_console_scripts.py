# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The console scripts as subprocesses: real DDS between processes, clean shutdown."""

import math
import os
import re
import shutil
import signal
import subprocess
import sys
import threading
import time

from airfoil_ros.bag.columns import read_columns
from airfoil_ros.bag.record import AIRLOADS_FIELDS
from airfoil_ros.model import AirfoilParams, simulate
import numpy as np
import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64

BIN = os.path.dirname(sys.executable)
PARAMS = AirfoilParams(mach_min=0.05, mach_max=0.95)


def _script(name):
    path = shutil.which(name, path=BIN + os.pathsep + os.environ.get('PATH', ''))
    assert path is not None, f'{name} is not installed: pip install -e .'
    return path


def _start(name, *ros_args):
    return subprocess.Popen([_script(name), '--ros-args', *ros_args],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _stop(process, sig=signal.SIGINT):
    process.send_signal(sig)
    out, err = process.communicate(timeout=60)
    return process.returncode, out + err


class Probe:
    """Publishers of inputs and /clock and a recorder of airloads, in this process."""

    def __init__(self):
        self.context = rclpy.Context()
        rclpy.init(context=self.context)
        self.node = Node('probe', context=self.context)
        qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
        self.inputs = {name: self.node.create_publisher(Float64, name, qos)
                       for name in ('alpha', 'q', 'mach')}
        self.clock = self.node.create_publisher(Clock, '/clock', 10)
        self.airloads = []
        self.node.create_subscription(JointState, 'airloads', self.airloads.append, qos)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)

    def spin_until(self, condition, timeout=60.0):
        end = time.monotonic() + timeout
        while not condition():
            assert time.monotonic() < end, 'timed out'
            self.executor.spin_once(timeout_sec=0.01)

    def close(self):
        self.executor.shutdown()
        self.node.destroy_node()
        self.context.try_shutdown()


@pytest.fixture
def probe():
    made = Probe()
    yield made
    made.close()


def _stamp(message):
    return message.header.stamp.sec * 1_000_000_000 + message.header.stamp.nanosec


def test_node_process_driven_by_clock_matches_simulate(probe):
    node = _start('airloads_node', '-p', 'use_sim_time:=true', '-p', 'rate_hz:=500.0')
    try:
        # Reliable delivery starts when our writers have matched the node's readers.
        probe.spin_until(lambda: all(p.get_subscription_count() > 0 for p in (
            *probe.inputs.values(), probe.clock)) and probe.node.count_publishers('airloads'))
        time.sleep(0.5)
        period = 2_000_000
        t = np.arange(60) * period * 1e-9
        alpha = 0.03 * np.sin(2 * math.pi * 10 * t)
        q = 0.004 * np.cos(2 * math.pi * 10 * t)
        mach = 0.5 + 0.1 * np.sin(2 * math.pi * 5 * t)
        for k, sample in enumerate(zip(alpha, q, mach)):
            for publisher, value in zip(probe.inputs.values(), sample):
                publisher.publish(Float64(data=float(value)))
            # Inputs and clock travel on separate topics: give the inputs a head start.
            probe.executor.spin_once(timeout_sec=0.02)
            probe.clock.publish(Clock(clock=rclpy.time.Time(
                nanoseconds=10**9 + k * period).to_msg()))
            probe.spin_until(lambda: probe.airloads and _stamp(probe.airloads[-1])
                             == 10**9 + k * period)
    finally:
        code, output = _stop(node)
    assert code == 0 and 'Traceback' not in output, output
    got = np.array([m.position for m in probe.airloads])
    np.testing.assert_array_equal(got[:, :3], np.column_stack([alpha, q, mach]))
    expected = simulate(PARAMS, t, alpha, q, mach)
    np.testing.assert_allclose(got[:, 3:], np.column_stack(expected), rtol=0, atol=1e-9)


def _drive(probe, node_args, motion_args, input_topic, count):
    """Run airloads_node, then motion_node (M 0.4, k 0.075), until ``count`` loads; stop both.

    ``input_topic`` is the airloads_node subscription motion_node must find first;
    both processes must exit cleanly.
    """
    node = _start('airloads_node', *node_args)
    probe.spin_until(lambda: probe.node.count_publishers('airloads') > 0
                     and probe.node.count_subscribers(input_topic) > 0)
    motion = _start('motion_node', *motion_args, '-p', 'mach:=0.4', '-p', 'k:=0.075')
    try:
        probe.spin_until(lambda: len(probe.airloads) >= count)
    finally:
        results = [_stop(process) for process in (motion, node)]
    for code, output in results:
        assert code == 0 and 'Traceback' not in output, output
    return [output for _, output in results]


def test_motion_node_drives_airloads_node_in_real_time(probe, tmp_path):
    log = tmp_path / 'drive.mcap'
    _drive(probe, ['-p', 'rate_hz:=1000.0', '-p', f'mcap_path:={log}'], ['-p', 'motion:=pitch'],
           'alpha', 1500)
    # Every tick carries the inputs it used: re-running the model over them at the
    # recorded tick times (gaps of missed ticks included) must reproduce the loads.
    # From the node's own log, which holds every tick: a listener under load can
    # lose a message, and a lost tick is not a missed one (the node stepped it).
    loads = read_columns(log, ['/airloads'])['/airloads']
    stamps, got = loads.stamp_ns, loads.position
    assert stamps.size >= 1500 and len(probe.airloads) >= 1500
    assert np.all(np.diff(stamps) % 1_000_000 == 0) and np.all(np.diff(stamps) > 0)
    fields = dict(zip(AIRLOADS_FIELDS, got.T))
    expected = simulate(PARAMS, (stamps - stamps[0]) * 1e-9, fields['alpha'], fields['q'],
                        fields['mach'])
    np.testing.assert_allclose(got[:, 3:], np.column_stack(expected), rtol=0, atol=1e-9)
    assert np.ptp(fields['alpha']) > math.radians(8.0)       # the 5 deg pitch motion
    assert np.all(fields['mach'] == 0.4)


@pytest.mark.parametrize('sig', (signal.SIGINT, signal.SIGTERM), ids=('SIGINT', 'SIGTERM'))
@pytest.mark.parametrize('name', ('airloads_node', 'motion_node'))
def test_signals_shut_down_cleanly(name, sig):
    process = _start(name)
    ready = 'stepping at' if name == 'airloads_node' else 'publishing'
    seen = []
    timer = threading.Timer(60.0, process.kill)       # never hang on a silent process
    timer.start()
    try:
        for line in process.stderr:                  # rclpy logs to stderr
            seen.append(line)
            if ready in line:
                break
    finally:
        timer.cancel()
    time.sleep(0.5)                                  # running, with messages flowing
    code, output = _stop(process, sig)
    output = ''.join(seen) + output
    assert code == 0, output
    assert 'Traceback' not in output and 'RCLError' not in output, output


def test_bad_parameter_file_value_is_reported(tmp_path):
    process = _start('airloads_node', '-p', 'rate_hz:=0.0')
    out, err = process.communicate(timeout=60)
    assert process.returncode == 2
    assert 'rate_hz' in err


def test_best_effort_output_reliability_reaches_best_effort_subscribers(probe):
    node = _start('airloads_node', '-p', 'output_reliability:=best_effort', '-p',
                  'use_sim_time:=true')
    best_effort = []
    probe.node.create_subscription(JointState, 'airloads', best_effort.append,
                                   qos_profile_sensor_data)
    try:
        probe.spin_until(lambda: all(p.get_subscription_count() > 0 for p in (
            *probe.inputs.values(), probe.clock)) and probe.node.count_publishers('airloads'))
        time.sleep(0.5)
        for k in range(20):
            for publisher in probe.inputs.values():
                publisher.publish(Float64(data=0.4))
            probe.executor.spin_once(timeout_sec=0.02)
            probe.clock.publish(Clock(clock=rclpy.time.Time(
                nanoseconds=10**9 + k * 1_000_000).to_msg()))
            probe.executor.spin_once(timeout_sec=0.02)
        probe.spin_until(lambda: len(best_effort) >= 10)
        info = probe.node.get_publishers_info_by_topic('/airloads')
    finally:
        code, output = _stop(node)
    assert code == 0, output
    assert probe.airloads == []              # the reliable subscription matches nothing
    assert [i.qos_profile.reliability for i in info] == [ReliabilityPolicy.BEST_EFFORT]


@pytest.mark.parametrize('delay, policy', (
    ('0.05', 'hold'), ('0.002', 'wait')), ids=('50ms-hold', '2ms-wait'))
def test_joint_states_from_motion_node_give_the_solution_of_the_samples(
        probe, tmp_path, delay, policy):
    # A rig's path over DDS between processes: motion_node publishes stamped joint
    # states at 1 kHz, airloads_node evaluates them in the past: 50 ms (longer than
    # this VM's stalls) holding on an underrun, or 2 ms waiting for late samples.
    # Against simulate of the samples interpolated at the loads' stamps: the issue's
    # margins, 0.1 % of amplitude rms and 0.5 % max.
    from airfoil_ros.bag.columns import read_columns
    log = tmp_path / 'joints.mcap'
    motion_output, node_output = _drive(probe, [
        '-p', 'input_mode:=joint_states', '-p', f'input_delay:={delay}',
        # reliable: best effort loses samples while a process stalls (measured:
        # one at a stall's start, all past ~250 ms of a stopped receiver)
        '-p', 'input_reliability:=reliable',
        '-p', f'underrun_policy:={policy}', '-p', 'plunge_joint:=plunge',
        # linear interpolation: the first-order hold simulate is compared with
        '-p', 'interpolation:=linear',
        '-p', f'mcap_path:={log}'], ['-p', 'output:=joint_states'], 'joint_states', 3000)
    columns = read_columns(log, ['/airloads', '/joint_states', '/mach'])
    loads, joints = columns['/airloads'], columns['/joint_states']
    assert joints.names[:2] == ('pitch', 'plunge') and np.all(columns['/mach'].position == 0.4)
    # motion_node samples its grid: a stall delays samples, leaves no gap in them but
    # those it skips after one beyond its max_catch_up (1 s), and it counts those.
    skipped = int(re.search(r'skipped after a stall beyond 1 s: (\d+)', motion_output)[1])
    steps = np.diff(joints.stamp_ns)
    assert np.all(steps > 0) and np.all(steps % 1_000_000 == 0)
    assert np.sum(steps // 1_000_000 - 1) <= skipped, steps[steps != 1_000_000]
    stamps = loads.stamp_ns
    # Interpolate on times relative to the first tick: float64 of ns since 1970 has
    # a 256 ns resolution.
    relative, sample_times = ((x - stamps[0]).astype(float) for x in (stamps, joints.stamp_ns))
    theta = np.interp(relative, sample_times, joints.position[:, 0])
    theta_dot = np.interp(relative, sample_times, joints.velocity[:, 0])
    speed = 0.4 * PARAMS.speed_of_sound
    expected = np.column_stack(simulate(PARAMS, relative * 1e-9, theta,
                                        theta_dot * PARAMS.chord / speed, 0.4))
    live = loads.position[:, 3:7]
    kept = np.ones(stamps.size, dtype=bool)
    if policy == 'hold':
        # The exception: a stall longer than the delay may underrun. Leave out
        # the loads from 50 ms before each sample that arrived more than 50 ms after its
        # stamp (a stall of the sender, the transport or the VM; also motion_node's
        # catch-up burst when its start-up stalls) to 0.1 s after its arrival.
        late = joints.log_ns - joints.stamp_ns > 50_000_000
        for sent, received in zip(joints.stamp_ns[late], joints.log_ns[late]):
            kept &= ~((stamps >= sent - 50_000_000) & (stamps <= received + 100_000_000))
        # How many stalls there are is the machine's (at load 7-8: a quarter of the run).
        assert np.count_nonzero(kept) >= 1000, (np.count_nonzero(kept), stamps.size)
    else:
        # Every instant of the tick grid once, in order (late ones waited for), but those
        # the node counts as not stepped: skipped after a stall beyond max_catch_up (its
        # run summary) and dropped after waiting input_timeout (its last diagnostics in
        # the log; seen under load: a 1.2 s stall, 1201 + 194 instants, the whole gap).
        from airfoil_ros.bag.reader import read_messages
        diagnostics = [message for topic, _, message in read_messages(log)
                       if topic == '/diagnostics'][-1].status[0].values
        dropped = int({kv.key: kv.value for kv in diagnostics}['input_wait_dropped'])
        instants_skipped = int(re.search(r'instants_skipped (\d+)', node_output)[1])
        assert np.all(np.diff(stamps) > 0) and np.all(np.diff(stamps) % 1_000_000 == 0)
        assert np.sum(np.diff(stamps) // 1_000_000 - 1) <= instants_skipped + dropped
    for column, name in enumerate(('cn', 'cm')):
        amplitude = 0.5 * np.ptp(expected[:, column])
        difference = (live[kept, column] - expected[kept, column]) / amplitude
        worst = int(np.argmax(np.abs(difference)))
        at = stamps[kept][worst]
        near = np.abs(joints.stamp_ns - at) < 100_000_000
        where = (f'{name}: worst {difference[worst]:.4f} at {(at - stamps[0]) * 1e-6:.1f} ms '
                 f'of {(stamps[-1] - stamps[0]) * 1e-6:.0f} ms; sample latency within 0.1 s: '
                 f'{np.max(joints.log_ns[near] - joints.stamp_ns[near]) * 1e-6:.1f} ms max')
        assert np.sqrt(np.mean(difference ** 2)) <= 1e-3, where
        assert np.max(np.abs(difference)) <= 5e-3, where
    assert np.ptp(theta) > math.radians(9.0)          # the 5 deg pitch, from the joint


def test_joint_states_on_the_defaults_give_the_offline_loads_of_the_motion(probe, tmp_path):
    # The demo's path: motion_node's joint states over DDS, airloads_node on its
    # defaults (input_delay 2 ms, extrapolate with the prediction, hermite, cubic
    # hold). Against the offline solution of the commanded motion at the loads'
    # stamps: the margins, 0.1 % of amplitude rms and 2 % max, but at the
    # instants held beyond extrapolation_limit (a stall no method can bridge) and
    # 0.1 s after them, as the node's own log shows them.
    from airfoil_ros.bag.columns import read_columns
    from airfoil_ros.tools import fidelity
    from airfoil_ros.tools.processes import config_file
    log = tmp_path / 'defaults.mcap'
    origin_ns = time.time_ns() + 3_000_000_000
    motion_file = config_file('demo_motion.yaml')
    _drive(probe, ['-p', 'input_mode:=joint_states', '-p', f'mcap_path:={log}'],
           ['--params-file', str(motion_file), '-p', 'output:=joint_states',
            '-p', f'time_origin_ns:={origin_ns}'], 'joint_states', 4000)
    columns = read_columns(log, ['/airloads', '/joint_states'])
    loads = columns['/airloads']
    held = loads.stamp_ns[fidelity.beyond_limit(loads, columns['/joint_states'], 10_000_000)]
    stamps = loads.stamp_ns
    # The model's start-up transient: from 0.5 s past the motion's start or the first load.
    kept = stamps >= max(origin_ns, int(stamps[0])) + 500_000_000
    for instant in held:
        kept &= ~((stamps >= instant) & (stamps <= instant + 100_000_000))
    assert np.count_nonzero(kept) >= 1500, (np.count_nonzero(kept), held.size)
    offline = fidelity.offline_loads(AirfoilParams(), fidelity.motion_values(
        motion_file, output='joint_states', time_origin_ns=origin_ns), stamps[kept])
    errors = fidelity.errors_percent(loads.position[kept, 3:7], offline)
    for name in ('cn', 'cm'):
        rms, largest = errors[name]
        assert rms <= 0.1 and largest <= 2.0, (name, errors, held.size)
    # Replay re-runs predictions and corrections from the logged receive times.
    from airfoil_ros.bag.replay import read_recording, replay_run
    _, replayed = replay_run(read_recording(log))
    np.testing.assert_allclose(replayed, loads.position[:, 3:7], rtol=0, atol=1e-12)


def test_demo_compares_live_with_offline_and_counts_the_finished_file(tmp_path):
    import re
    from airfoil_ros.bag.reader import read_summary
    log = tmp_path / 'demo.mcap'
    result = subprocess.run([_script('airfoil-ros'), 'demo', '--duration', '4', '--mcap',
                             str(log)], capture_output=True, text=True, timeout=120)
    output = result.stdout + result.stderr
    assert result.returncode == 0 and 'Traceback' not in output, output
    assert 'inputs joint_states, input_delay 2 ms' in output
    lines = re.findall(r'C_(N|M|C|D): rms +([0-9.]+) %, max +([0-9.]+) %', output)
    assert [line[0] for line in lines] == ['N', 'M', 'C', 'D'], output
    written = int(re.search(r'\((\d+) messages in the file\)', output).group(1))
    assert written == sum(topic['count'] for topic in read_summary(log).values())
    assert (tmp_path / 'demo.png').stat().st_size > 10_000
    run, missed, due = (int(value) for value in re.search(
        r'(\d+) ticks run, (\d+) missed \([0-9.]+ % of (\d+) due\)', output).groups())
    assert run + missed == due and run > 0, output
    assert re.search(r'^verdict: (ok|WARNING)', output, re.MULTILINE), output


def test_demo_refuses_figures_a_foreign_publisher_shares(tmp_path):
    # Another graph in the demo's domain (ROS_DOMAIN_ID set: the demo does not search
    # for a quiet one) publishing on `airloads`: the demo's figures would mix its loads.
    import rclpy
    from sensor_msgs.msg import JointState
    context = rclpy.Context()
    rclpy.init(context=context)
    stranger = rclpy.create_node('stranger', context=context)
    stranger.create_publisher(JointState, 'airloads', 10)
    try:
        result = subprocess.run([_script('airfoil-ros'), 'demo', '--duration', '2'],
                                capture_output=True, text=True, timeout=120)
    finally:
        stranger.destroy_node()
        context.try_shutdown()
    assert result.returncode == 1, result.stdout + result.stderr
    assert '2 publishers on airloads in ROS domain' in result.stderr


def test_demo_refuses_a_duration_that_is_not_positive():
    result = subprocess.run([_script('airfoil-ros'), 'demo', '--duration=-1'],
                            capture_output=True, text=True, timeout=60)
    assert result.returncode == 2
    assert 'argument --duration: -1 is not a finite number > 0' in result.stderr


def test_defect18_7_flutter_demo_output_and_defect17_16_its_domain():
    import re
    # The flutter demo printed "+nan", "the 1 ticks" and a 3 s fit window in a 2.5 s run;
    # issue 17 #16: it picked its own ROS domain even with ROS_DOMAIN_ID set, so a user
    # could not watch it. Here a listener on ROS_DOMAIN_ID hears its joint states.
    domain = 30 + os.getpid() % 10
    demo = subprocess.Popen([_script('airfoil-ros'), 'demo', '--case', 'flutter',
                             '--duration', '2.5'], env=dict(os.environ, ROS_DOMAIN_ID=str(domain)),
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    output = []
    reader = threading.Thread(target=lambda: output.append(demo.stdout.read()))
    reader.start()
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=domain)
    heard = []
    try:
        node = Node('flutter_demo_listener', context=context)
        node.create_subscription(JointState, 'joint_states', heard.append, 100)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        deadline = time.monotonic() + 120
        while demo.poll() is None and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)
        executor.shutdown()
        node.destroy_node()
    finally:
        context.try_shutdown()
        if demo.poll() is None:
            demo.kill()
        reader.join(timeout=10)
    text = ''.join(output)
    assert demo.wait(timeout=10) in (0, 1) and 'Traceback' not in text, text
    assert len(heard) > 100, text           # joint states at 1 kHz for 2.5 s, on that domain
    assert 'nan' not in text and not re.search(r'\b1 ticks\b', text), text
    assert 'with 1 tick of delay' in text, text
    # The growth fit ends at 3 s, the end of the run or the pitch limit: never past the run.
    fit_end = float(re.search(r'pitch peaks 0\.1 to ([0-9.]+) s after the kick', text).group(1))
    assert fit_end <= 2.5 + 1e-9, text
