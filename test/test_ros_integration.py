# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""ROS integration as a ROS user meets it, and the node's reliability against bad input.

rosdep keys, launch, parameter files and service, namespaces, QoS, diagnostics,
dimensional loads, start-up errors, signals, and a fuzz test.

Real rclpy and DDS throughout: in-process nodes (``rig.Rig``) and the console scripts.
"""

import ast
import configparser
import math
import os
from pathlib import Path
import shutil
import signal
import subprocess
import sys
import time
import xml.etree.ElementTree as ElementTree

from airfoil_ros.bag.record import AIRLOADS_FIELDS
from airfoil_ros.bag.replay import compare
from airfoil_ros.model.loads import dynamic_pressure
from airfoil_ros.nodes.airloads_node import AirloadsNode
from airfoil_ros.nodes.motion_node import motion_defaults
from airfoil_ros.nodes.parameters import defaults, PARAMETERS
from airfoil_ros.nodes.section_parameters import SECTION_PARAMETERS
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import WrenchStamped
from hypothesis import given, HealthCheck, settings, strategies as st
import pytest
from rcl_interfaces.msg import Log
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rig import full_disk_rig, Rig
from std_msgs.msg import Float64
from std_srvs.srv import Trigger
import yaml

ROOT = Path(__file__).resolve().parent.parent
BIN = os.path.dirname(sys.executable)
MACH = 0.4
TABLE = [0.2, 6.30, 0.3, 6.55, 0.4, 6.90, 0.5, 7.45, 0.6, 8.20, 0.7, 9.30, 0.8, 10.60]


# --- rosdep -----------------------------------------------------------------------------

def _package_keys():
    root = ElementTree.parse(ROOT / 'package.xml').getroot()
    return {e.text.strip() for tag in ('depend', 'build_depend', 'exec_depend', 'test_depend')
            for e in root.iter(tag)}


def _resolves_on_noble(rule):
    """Whether a rosdep rule for 'ubuntu' installs something on noble (apt or pip)."""
    if isinstance(rule, list):
        return bool(rule)
    if isinstance(rule, dict):
        if 'pip' in rule or 'apt' in rule:
            return bool((rule.get('pip') or rule.get('apt'))['packages'])
        codename = rule['noble'] if 'noble' in rule else rule.get('*')
        return _resolves_on_noble(codename)
    return False


def test_every_package_xml_key_resolves_for_jazzy_on_noble():
    data = yaml.safe_load((ROOT / 'test' / 'rosdep_keys.yaml').read_text())
    assert data['distro'] == 'jazzy' and len(data['rosdistro_commit']) == 40
    keys = data['keys']
    missing = sorted(_package_keys() - set(keys))
    assert missing == [], f'not in rosdistro (refresh test/rosdep_keys.yaml): {missing}'
    for key in _package_keys():
        entry = keys[key]
        if entry['source'] == 'jazzy/distribution.yaml':
            assert entry['repository'], key
        else:
            assert _resolves_on_noble(entry['ubuntu']), (key, entry)
    # The mcap library comes through the pip key mcap-ros2-support (requires mcap).
    assert keys['mcap-ros2-support']['ubuntu']['pip']['packages'] == ['mcap-ros2-support']


# --- launch (static: the launch package is not installable here) ------------------------

def _launch_nodes(path):
    """Parse (executable, parameter names, file names) of each launch_ros Node in a file.

    A file is ``os.path.join(config, 'a', 'b.yaml')``, given directly or through a
    variable assigned so; its name is returned relative to the config folder.
    """
    tree = ast.parse(path.read_text())
    assigned = {target.id: node.value for node in ast.walk(tree) if isinstance(node, ast.Assign)
                for target in node.targets if isinstance(target, ast.Name)}
    nodes = []
    for call in ast.walk(tree):
        if isinstance(call, ast.Call) and getattr(call.func, 'id', None) == 'Node':
            keywords = {k.arg: k.value for k in call.keywords}
            names, files = set(), set()
            for item in keywords['parameters'].elts:
                if isinstance(item, ast.Name):   # a file named by a variable
                    item = assigned[item.id]
                if isinstance(item, ast.Dict):
                    names |= {key.value for key in item.keys}
                else:                            # os.path.join(config, 'dir', 'file.yaml')
                    files.add('/'.join(part.value for part in item.args[1:]))
            nodes.append((keywords['executable'].value, names, files))
    return nodes


@pytest.fixture(scope='module')
def install_tree(tmp_path_factory):
    """Install what setup.py installs: data files (as colcon's ament_python does), scripts."""
    prefix = tmp_path_factory.mktemp('install')
    for command in (['install_data', '-d', str(prefix)], ['egg_info', '-e', str(prefix)]):
        subprocess.run([sys.executable, 'setup.py', '-q', *command], cwd=ROOT, check=True,
                       capture_output=True)
    return prefix


LAUNCH_FILES = sorted((ROOT / 'launch').glob('*.launch.py'))


@pytest.mark.parametrize('path', LAUNCH_FILES, ids=[p.name for p in LAUNCH_FILES])
def test_launch_files_name_installed_files_executables_and_declared_parameters(
        install_tree, path):
    # Every launch file (the aeroelastic loop's too, once it is added) is checked.
    share = install_tree / 'share' / 'airfoil_ros'
    assert (share / 'launch' / path.name).is_file()
    scripts = configparser.ConfigParser()
    scripts.read(install_tree / 'airfoil_ros.egg-info' / 'entry_points.txt')
    cfg = configparser.ConfigParser()
    cfg.read(ROOT / 'setup.cfg')
    assert cfg['install']['install_scripts'] == '$base/lib/airfoil_ros'   # where launch looks
    declared = {'airloads_node': {spec.name for spec in PARAMETERS},
                'motion_node': set(motion_defaults()),
                'section_node': {spec.name for spec in SECTION_PARAMETERS}}
    nodes = _launch_nodes(path)
    assert nodes
    for executable, names, files in nodes:
        assert executable in scripts['console_scripts']
        assert names <= declared[executable], (executable, names - declared[executable])
        for name in files:
            assert (share / 'config' / name).is_file(), name
    exec_depends = {e.text for e in ElementTree.parse(ROOT / 'package.xml').iter('exec_depend')}
    assert 'launch_ros' in exec_depends


def test_airfoil_launch_starts_motion_and_airloads():
    nodes = _launch_nodes(ROOT / 'launch' / 'airfoil.launch.py')
    assert sorted(executable for executable, _, _ in nodes) == ['airloads_node', 'motion_node']


# --- the console script with stacked parameter files, under a namespace -----------------

class Client:
    """A node in its own context calling other nodes' services."""

    def __init__(self):
        self.context = rclpy.Context()
        rclpy.init(context=self.context)
        self.node = Node('integration_client', context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)

    def wait(self, future, timeout=20.0):
        end = time.monotonic() + timeout
        while not future.done():
            assert time.monotonic() < end, 'no answer'
            self.executor.spin_once(timeout_sec=0.05)
        return future.result()

    def close(self):
        self.executor.shutdown()
        self.node.destroy_node()
        self.context.try_shutdown()


@pytest.fixture(scope='module')
def wing1():
    """Start airloads_node under __ns:=/wing1 with both shipped files, and a client.

    ``--params-file airloads_node.yaml --params-file measured_tables.yaml``.
    """
    config = ROOT / 'config'
    process = subprocess.Popen(
        [shutil.which('airloads_node', path=BIN), '--ros-args', '-r', '__ns:=/wing1',
         '--params-file', str(config / 'airloads_node.yaml'),
         '--params-file', str(config / 'measured_tables.yaml')],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    client = Client()
    parameters = AsyncParameterClient(client.node, '/wing1/airloads_node')
    try:
        end = time.monotonic() + 30
        while not parameters.services_are_ready():
            assert process.poll() is None and time.monotonic() < end, 'node did not start'
            client.executor.spin_once(timeout_sec=0.1)
        yield process, client, parameters
    finally:
        client.close()
        process.send_signal(signal.SIGINT)
        process.communicate(timeout=30)


def _get(client, parameters, *names):
    response = client.wait(parameters.get_parameters(list(names)))
    return [rclpy.parameter.parameter_value_to_python(v) for v in response.values]


def test_stacked_parameter_files_combine_under_a_namespace(wing1):
    process, client, parameters = wing1
    cn_alpha, table, x_ac_table, mach_min, rate = _get(
        client, parameters, 'cn_alpha', 'cn_alpha_table', 'x_ac_table', 'mach_min', 'rate_hz')
    assert list(table) == pytest.approx(TABLE, abs=0)          # the second file's table
    assert len(x_ac_table) == 14 and mach_min == 0.2
    assert cn_alpha == 0.0 and rate == 1000.0                  # the first file's values


def test_array_parameter_set_over_the_service(wing1):
    process, client, parameters = wing1
    new = [0.2, 6.3, 0.8, 10.6]
    result = client.wait(parameters.set_parameters([Parameter('cn_alpha_table', value=new)]))
    assert result.results[0].successful, result.results[0].reason
    assert list(_get(client, parameters, 'cn_alpha_table')[0]) == new
    # an integer for a double is widened, not refused
    result = client.wait(parameters.set_parameters([Parameter('cn_alpha', value=6)]))
    assert result.results[0].successful, result.results[0].reason
    assert _get(client, parameters, 'cn_alpha') == [6.0]


@pytest.mark.parametrize('name, value, reason', (
    ('cn_alpha', ['a', 'b', 'c', 'd'], "Wrong parameter type, expected 'Type.DOUBLE'"),
    ('cn_alpha_table', ['a', 'b', 'c', 'd'], "expected 'Type.DOUBLE_ARRAY'"),
    ('x_ac_table', [0.5, 0.25, 0.4, 0.24], 'strictly increasing: 0.4 follows 0.5'),
    ('rate_hz', 'abc', "expected 'Type.DOUBLE'"),
    ('use_sim_time', True, 'use_sim_time is fixed at start-up'),
), ids=('strings-for-number', 'strings-for-table', 'unsorted-table', 'string-rate',
        'sim-time'))
def test_bad_parameter_calls_are_answered_and_the_node_lives(wing1, name, value, reason):
    process, client, parameters = wing1
    result = client.wait(parameters.set_parameters([Parameter(name, value=value)]))
    assert not result.results[0].successful and reason in result.results[0].reason
    assert process.poll() is None
    assert _get(client, parameters, 'mach_min') == [0.2]        # still answering


# --- start-up errors --------------------------------------------------------------------

@pytest.mark.parametrize('script, args, expected', (
    ('airloads_node', ['-p', 'rate_hz:=abc'],
     "parameter rate_hz = 'abc' (string): expected a number (double)"),
    ('airloads_node', ['-p', 'qos_depth:=10.0'],
     'parameter qos_depth = 10.0 (double): expected an integer'),
    ('airloads_node', ['-p', 'publish_separate:=1'],
     'parameter publish_separate = 1 (integer): expected a bool'),
    ('airloads_node', ['-p', 'cn_alpha:=[a,b,c,d]'],
     "parameter cn_alpha = ['a', 'b', 'c', 'd'] (string_array): expected a number"),
    ('airloads_node', ['--params-file', '/nonexistent/airloads.yaml'],
     "Couldn't parse params file: '--params-file /nonexistent/airloads.yaml'"),
    ('airloads_node', ['--params-file', 'MALFORMED'], "Couldn't parse params file"),
    ('motion_node', ['-p', 'rate_hz:=0.0'], 'rate_hz out of range Min: 0.1'),
    ('motion_node', ['-p', 'motion:=csv', '-p', 'csv_path:=/nonexistent.csv'],
     "No such file or directory: '/nonexistent.csv'"),
), ids=('string-for-double', 'double-for-integer', 'integer-for-bool', 'strings-table',
        'missing-file', 'malformed-file', 'motion-zero-rate', 'motion-missing-csv'))
def test_start_up_errors_are_one_line_and_exit_2(tmp_path, script, args, expected):
    if 'MALFORMED' in args:
        bad = tmp_path / 'bad.yaml'
        bad.write_text('/**:\n  ros__parameters:\n    rate_hz: [1.0\n')
        args = [str(bad) if a == 'MALFORMED' else a for a in args]
    done = subprocess.run([shutil.which(script, path=BIN), '--ros-args', *args],
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 2, done.stderr
    assert 'Traceback' not in done.stderr + done.stdout
    ours = [line for line in done.stderr.splitlines() if line.startswith(f'{script}: ')]
    assert len(ours) == 1 and expected in ours[0], done.stderr


def test_an_integer_for_a_double_is_accepted_at_start_up():
    context = rclpy.Context()
    rclpy.init(context=context, args=['--ros-args', '-p', 'rate_hz:=500', '-p',
                                      'cn_alpha_table:=[0.2, 6.3, 0.8, 10.6]'])
    node = AirloadsNode(context=context)
    try:
        assert node.config.rate_hz == 500.0
        assert node.get_parameter('rate_hz').type_ == Parameter.Type.DOUBLE
        assert node.config.airfoil.lift_slope(0.5) == pytest.approx(8.45, rel=1e-12)
    finally:
        node.destroy_node()
        context.try_shutdown()


# --- in-process nodes: QoS, diagnostics, wrench, bad inputs -----------------------------

@pytest.fixture
def rig(request):
    made = Rig(**getattr(request, 'param', {}))
    yield made
    made.close()


@pytest.mark.parametrize('rig', [{'publisher_reliability': 'best_effort'}], indirect=True)
def test_a_best_effort_publisher_feeds_the_default_subscription(rig):
    rig.send(alpha=0.05, q=0.0, mach=MACH)
    out = rig.tick()
    assert out['cn'] == pytest.approx(2 * math.pi / math.sqrt(1 - MACH ** 2) * 0.05, rel=1e-12)
    info = rig.io.get_subscriptions_info_by_topic('/alpha')
    assert [i.qos_profile.reliability for i in info] == [ReliabilityPolicy.BEST_EFFORT]
    info = rig.io.get_publishers_info_by_topic('/airloads')
    assert [i.qos_profile.reliability for i in info] == [ReliabilityPolicy.RELIABLE]


def test_two_namespaced_instances_have_their_own_diagnostics():
    # Wall-clock ticks: under sim time the two rigs' /clock publishers would share /clock.
    wings = [Rig(sim_time=False, namespace='/wing1', diagnostics_period=0.2),
             Rig(sim_time=False, namespace='/wing2', hardware_id='balance-2',
                 diagnostics_period=0.2)]
    try:
        seen = {}
        wings[0].io.create_subscription(DiagnosticArray, '/diagnostics', lambda message: [
            seen.setdefault(s.name, s.hardware_id) for s in message.status], 10)
        end = time.monotonic() + 20
        while len(seen) < 2 or not all(wing.diagnostics for wing in wings):
            assert time.monotonic() < end, seen
            for wing in wings:
                wing.executor.spin_once(timeout_sec=0.01)
        assert seen == {'/wing1/airloads_node': '/wing1/airloads_node',
                        '/wing2/airloads_node': 'balance-2'}
        assert [w.diagnostics[-1].status[0].name for w in wings] == [
            '/wing1/airloads_node', '/wing2/airloads_node']
    finally:
        for wing in wings:
            wing.close()


@pytest.mark.parametrize('name, value', (('alpha', math.nan), ('alpha', 1e308), ('q', 1e308),
                                         ('q', -1e308)),
                         ids=('alpha-nan', 'alpha-huge', 'q-huge', 'q-minus-huge'))
def test_rejected_inputs_warn_and_outputs_stay_finite(rig, name, value):
    rig.send(alpha=0.05, q=0.0, mach=MACH)
    before = rig.tick()
    rig.send(**{name: value})
    after = rig.tick()
    assert all(math.isfinite(v) for v in after.values())
    assert after == pytest.approx(before, rel=1e-12, abs=1e-15)     # the last valid held
    status, values = rig.latest_diagnostics()
    assert status.level == status.WARN and f'1 {name} rejected' in status.message
    assert values[f'{name}_rejected'] == '1'


def test_a_poisoned_model_state_is_never_published_and_reset_recovers(rig):
    rig.send(alpha=0.05, q=0.0, mach=MACH)
    rig.tick()
    good = len(rig.airloads)
    state = rig.node._model.state
    # Lags no input can produce (a bug, a bit flip): the next step overflows to inf.
    rig.node._model.state = state._replace(z=(1e308,) * 8)
    assert rig.tick(expect_output=False) is None
    assert len(rig.airloads) == good
    status, values = rig.latest_diagnostics()
    assert status.level == status.ERROR and 'became non-finite' in status.message
    assert int(values['states_restored']) >= 1
    assert rig.reset().success
    out = rig.tick()
    assert all(math.isfinite(v) for v in out.values())


def test_mach_min_above_the_held_mach_is_an_error_with_the_reason(rig):
    rig.send(alpha=0.05, q=0.0, mach=MACH)
    rig.tick()
    assert rig.node.set_parameters([Parameter('mach_min', value=0.5)])[0].successful
    rig.tick(expect_output=False)
    status, _ = rig.latest_diagnostics()
    assert status.level == status.ERROR, status.message
    assert 'no output: step rejected: mach = 0.4 is outside' in status.message


@pytest.mark.parametrize('rig', [{'diagnostics_period': 0.2}], indirect=True)
def test_sim_time_without_clock_is_an_error_no_clock(rig):
    count = len(rig.diagnostics)
    rig.spin_until(lambda: len(rig.diagnostics) > count, timeout=5.0)
    status = rig.diagnostics[-1].status[0]
    assert status.level == status.ERROR and 'no /clock' in status.message


@pytest.mark.parametrize('rig', [{'density': 1.225, 'span': 0.5}], indirect=True)
def test_wrench_is_the_coefficients_times_dynamic_pressure(rig):
    wrenches = []
    rig.io.create_subscription(WrenchStamped, 'wrench', wrenches.append, 100)
    rig.spin_until(lambda: rig.io.count_publishers('wrench') > 0)
    rig.send(alpha=0.05, q=0.01, mach=MACH)
    for _ in range(5):
        out = rig.tick()
    rig.spin_until(lambda: len(wrenches) >= 5)
    wrench = wrenches[-1]
    assert wrench.header.frame_id == 'airfoil'
    assert wrench.header.stamp == rig.airloads[-1].header.stamp
    force = dynamic_pressure(1.225, MACH, 340.3) * 0.3 * 0.5       # q_dyn c b [N]
    assert wrench.wrench.force.z == pytest.approx(force * out['cn'], rel=1e-12)
    assert wrench.wrench.force.x == pytest.approx(force * out['cc'], rel=1e-12)
    assert wrench.wrench.torque.y == pytest.approx(-force * 0.3 * out['cm'], rel=1e-12)
    assert wrench.wrench.force.y == wrench.wrench.torque.x == wrench.wrench.torque.z == 0.0


def test_wrench_is_logged_beside_the_airloads(tmp_path):
    from rosbags.highlevel import AnyReader
    path = tmp_path / 'wing.mcap'
    rig = Rig(density=1.225, span=0.5, mcap_path=str(path))
    try:
        rig.send(alpha=0.05, q=0.0, mach=MACH)
        for _ in range(10):
            out = rig.tick()
    finally:
        rig.close()
    with AnyReader([path]) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
        wrench = [reader.deserialize(raw, c.msgtype) for c, _, raw in reader.messages(
            [c for c in reader.connections if c.topic == '/wrench'])][-1]
    assert counts['/wrench'] == counts['/airloads'] == 10
    force = dynamic_pressure(1.225, MACH, 340.3) * 0.3 * 0.5
    assert wrench.wrench.force.z == pytest.approx(force * out['cn'], rel=1e-12)


def test_logged_wrench_replays_across_a_density_change(tmp_path):
    path = tmp_path / 'wing.mcap'
    rig = Rig(density=1.225, span=0.5, mcap_path=str(path))
    try:
        rig.send(alpha=0.05, q=0.0, mach=MACH)
        for _ in range(10):
            rig.tick()
        assert rig.node.set_parameters([Parameter('density', value=0.9)])[0].successful
        rig.send(alpha=0.08, q=0.01, mach=MACH)
        for _ in range(10):
            rig.tick()
    finally:
        rig.close()
    _, _, errors = compare(path)
    largest, rms = errors['wrench']
    # (replayed with the first density throughout, the second half would be 36 % off)
    assert largest <= 1e-9 and rms <= 1e-9


def test_messages_dropped_by_the_logger_warn(tmp_path):
    rig = Rig(log_queue=100, mcap_path=str(tmp_path / 'x.mcap'))
    try:
        rig.send(alpha=0.05, q=0.0, mach=MACH)
        rig.tick()
        log = rig.node._log
        for k in range(20000):              # far faster than the writer drains 100
            log.put('/alpha', k, 0.0)
        status, _ = rig.latest_diagnostics()
        assert log.dropped > 10000
        assert status.level == status.WARN and 'logger dropped' in status.message
    finally:
        rig.close()


def test_a_thousand_asynchronous_resets_are_all_answered(rig):
    client = rig.io.create_client(Trigger, 'airloads_node/reset', qos_profile=QoSProfile(
        depth=1000, reliability=ReliabilityPolicy.RELIABLE))
    rig.spin_until(client.service_is_ready)
    futures = [client.call_async(Trigger.Request()) for _ in range(1000)]
    rig.spin_until(lambda: all(f.done() for f in futures), timeout=60.0)
    assert all(f.result().success for f in futures)


def test_a_second_node_with_the_same_name_is_reported():
    first, second = Rig(), Rig()
    try:
        first.spin_until(lambda: sum(1 for name, ns in first.node.get_node_names_and_namespaces()
                                     if (name, ns) == ('airloads_node', '/')) == 2)
        first.send(alpha=0.05, q=0.0, mach=MACH)
        first.tick()
        status, _ = first.latest_diagnostics()
        assert status.level == status.WARN
        assert '1 other node(s) with this fully qualified name' in status.message
    finally:
        first.close()
        second.close()


# --- fuzz: the parameter service and the input topics -----------------------------------

_NUMBERS = st.one_of(st.floats(allow_nan=True, allow_infinity=True),
                     st.sampled_from([0.0, -0.0, 1e308, -1e308, 5e-324, 0.4, math.pi]))
_VALUES = st.one_of(_NUMBERS, st.integers(-2**63, 2**63 - 1), st.booleans(),
                    st.text(max_size=8), st.lists(_NUMBERS, max_size=6),
                    st.lists(st.text(max_size=3), min_size=1, max_size=4))
_ACTIONS = st.lists(st.one_of(
    st.tuples(st.just('set'), st.sampled_from([s.name for s in PARAMETERS] + ['use_sim_time']),
              _VALUES),
    st.tuples(st.just('input'), st.sampled_from(['alpha', 'q', 'mach']), _NUMBERS),
    st.tuples(st.just('tick'), st.integers(1, 3), st.none())), max_size=8)


def test_fuzz_parameter_service_and_inputs(rig):
    parameters = AsyncParameterClient(rig.io, 'airloads_node')
    rig.spin_until(parameters.services_are_ready)
    writable = [Parameter(spec.name, value=value) for spec, value in zip(
        PARAMETERS, defaults().values()) if not spec.read_only and not spec.table]

    def answered(future):
        rig.spin_until(future.done, timeout=10.0)
        return future.result()

    @settings(max_examples=40, deadline=None, database=None,
              suppress_health_check=[HealthCheck.too_slow])
    @given(_ACTIONS)
    def run(actions):
        for kind, name, value in actions:
            if kind == 'set':
                try:
                    parameter = Parameter(name, value=value)
                except (TypeError, ValueError):      # not a ROS parameter value at all
                    continue
                result = answered(parameters.set_parameters([parameter]))
                assert len(result.results) == 1             # answered, with or without reason
            elif kind == 'input':
                rig.inputs[name].publish(Float64(data=value))
                rig.spin_for(0.005)
            else:
                rig.tick(name, expect_output=False)
        for message in rig.airloads:
            assert all(math.isfinite(v) for v in message.position), message.position
        rig.airloads.clear()
        # The node still answers and ticks with its defaults and valid inputs.
        assert all(r.successful for r in answered(parameters.set_parameters(writable)).results)
        assert answered(parameters.set_parameters([Parameter('cn_alpha_table', value=[]),
                                                   Parameter('x_ac_table', value=[])]))
        rig.send(alpha=0.05, q=0.0, mach=MACH)
        out = rig.tick()
        assert all(math.isfinite(out[name]) for name in AIRLOADS_FIELDS)

    run()


STARTED_TOPIC = {'airloads_node': 'airloads', 'motion_node': 'alpha',
                 'section_node': 'joint_states'}


@pytest.mark.parametrize('script', sorted(STARTED_TOPIC))
def test_a_second_sigint_during_shutdown_is_harmless(tmp_path, script):
    # Ctrl-C under ros2 launch: the terminal signals the process group, launch forwards it.
    args = ['-p', f'mcap_path:={tmp_path}/'] if script == 'airloads_node' else []
    namespace = f'/sigint_{script}'                  # no other process publishes there
    process = subprocess.Popen([shutil.which(script, path=BIN), '--ros-args', '-r',
                                f'__ns:={namespace}', *args],
                               stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    client = Client()
    topic = f'{namespace}/{STARTED_TOPIC[script]}'
    try:
        end = time.monotonic() + 60
        while not client.node.count_publishers(topic):      # running, past start-up
            assert time.monotonic() < end and process.poll() is None, 'did not start'
            time.sleep(0.05)
    finally:
        client.close()
    time.sleep(0.5)
    for _ in range(3):
        process.send_signal(signal.SIGINT)
        time.sleep(0.03)
    try:
        out, _ = process.communicate(timeout=60)
    finally:
        if process.poll() is None:                   # hung: leave nothing behind
            process.kill()
            process.communicate()
    assert process.returncode == 0, out
    assert 'Traceback' not in out and 'Fatal' not in out, out


def test_a_write_failure_reaches_the_ros_log(tmp_path):
    rig = full_disk_rig(tmp_path / 'full.mcap')
    try:
        records = []
        rig.io.create_subscription(Log, '/rosout', records.append, 100)
        rig.spin_until(lambda: rig.node.count_subscribers('/rosout') > 0)
        for k in range(600):                           # values that do not compress away
            rig.send(alpha=0.02 * math.sin(1.7 * k * k), q=0.0, mach=MACH)
            rig.tick()
        rig.spin_until(rig.node._log.failed)
        rig.latest_diagnostics()
        rig.spin_until(lambda: any('MCAP logging failed' in r.msg for r in records))
        failed = [r for r in records if 'MCAP logging failed' in r.msg]
        assert failed[0].level == Log.ERROR and 'File too large' in failed[0].msg
    finally:
        rig.close()
