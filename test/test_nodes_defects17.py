# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Issue 17's node defects, each by its number: warnings, clock jumps, diagnostics, tables.

Real rclpy and DDS (``rig.Rig``); sim time where the clock is the subject, the tick
thread where the tick's cost is. Counts carry margins: the machine stalls now and then.
"""

import math
import re
import signal
import subprocess
import sys
import threading
import time

from airfoil_ros.interface import AIRLOADS_FIELDS, set_stamp, STAMPED_INPUT_NAMES
from airfoil_ros.nodes.parameters import defaults, node_config, ParameterError
from airfoil_ros.nodes.rate_limited_log import RateLimitedLog
from airfoil_ros.timing import ClockJump, run_schedule
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray
import pytest
from rcl_interfaces.msg import Log
import rclpy
from rclpy.executors import SingleThreadedExecutor
import rclpy.node
from rig import Rig, stamp_ns, START_NS
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64

MACH = 0.4
MS = 1_000_000
S = 1_000_000_000


class _Lines:
    """A logger that keeps its lines (the RateLimitedLog's contract is what it calls)."""

    def __init__(self):
        self.lines = []

    def warning(self, text):
        self.lines.append(('warning', text))

    def error(self, text):
        self.lines.append(('error', text))


@pytest.fixture
def rig(request):
    made = Rig(**getattr(request, 'param', {}))
    yield made
    made.close()


# --- 1: warnings rate-limited before the logger -----------------------------------------

def test_defect17_01_rate_limited_log_writes_one_line_a_second_with_the_count():
    now = [0]
    lines = _Lines()
    log = RateLimitedLog(lines, interval_s=1.0, clock_ns=lambda: now[0])
    built = []
    for k in range(10_000):                      # 10 s at 1 kHz, one cause
        now[0] = k * MS
        log.warn('alpha', lambda: built.append(k) or f'alpha {k}')
    log.error('other', 'once')
    # t = 0, 1, ..., 9 s: one line a second; the message is built only for those.
    assert len(built) == 10 and built == [1000 * i for i in range(10)]
    alpha_lines = [text for level, text in lines.lines if text.startswith('alpha')]
    assert alpha_lines[0] == 'alpha 0'
    assert all('(999 more since the last such line 1.0 s ago)' in text
               for text in alpha_lines[1:]), alpha_lines
    assert lines.lines[-1] == ('error', 'once')
    assert log.totals == {'alpha': 10_000, 'other': 1}
    assert log.pending() == {'alpha': 999}
    log.flush()
    assert lines.lines[-1] == ('warning', 'alpha: 999 more occurrences since the last line')


@pytest.mark.parametrize('rig', [{'sim_time': False, 'input_mode': 'stamped',
                                  'input_delay': 0.002, 'input_timeout': 10.0,
                                  'underrun_policy': 'hold', 'interpolation': 'linear'}],
                         indirect=True)
def test_defect17_01_a_warning_every_tick_leaves_the_tick_rate(rig):
    # The held sample has alpha = 0.3 rad, beyond alpha_attached_max (15 deg): every
    # step warns. With a throttled rclpy warn per step (~1 ms) a late tick stepping its
    # missed instants came later still, until 14 ticks were left of 6734 periods (here:
    # 3 ticks in a second against 822 without the warning); with the limit before the
    # logger the loop keeps the ticks it has without it. Seconds on this shared VM vary
    # twofold under load (380 .. 787 ticks without any warning), hence a fifth.
    rosout = []
    rig.io.create_subscription(Log, '/rosout', rosout.append, 100)

    def ticks_in_a_second(alpha):
        rig.send_sample('inputs', rig.node.get_clock().now().nanoseconds,
                        STAMPED_INPUT_NAMES, (alpha, MACH, 0.0))
        rig.spin_for(0.1)
        first = rig.node.timing_summary()['ticks']
        rig.spin_for(1.0)
        return rig.node.timing_summary()['ticks'] - first

    quiet = ticks_in_a_second(0.05)
    warned = ticks_in_a_second(0.3)
    assert quiet > 50 and warned >= 0.2 * quiet, (quiet, warned)
    assert rig.node.limited_log.totals['alpha_beyond_attached'] >= warned
    lines = [m for m in rosout if m.name == 'airloads_node' and 'exceeds alpha_attached_max'
             in m.msg]
    assert 1 <= len(lines) <= 3                  # one line a second (+1 at each edge)


# --- 2 and 3: clock jumps ---------------------------------------------------------------

# clock_tolerance 100 s: the samples after a jump can be sent before it.
STAMPED = {'input_mode': 'stamped', 'input_delay': 0.002, 'clock_tolerance': 100.0}


def _send_samples(rig, first_ns, count, alpha=0.05):
    for i in range(count):
        rig.send_sample('inputs', first_ns + i * MS, STAMPED_INPUT_NAMES, (alpha, MACH, 0.0))


@pytest.mark.parametrize('rig', [STAMPED], indirect=True)
def test_defect17_02_clock_jump_forward(rig):
    # A /clock jump of 60 s at 1 kHz in the stamped mode stepped each of the 60 000
    # missed instants in one tick (after 3600 s: > 12 s without a load, 968 MiB).
    # Beyond max_catch_up (1 s) the grid goes on from the new time: one step, the
    # skipped instants counted and reported at ERROR.
    rig.set_clock(START_NS)
    _send_samples(rig, START_NS - 5 * MS, 10)
    for _ in range(3):
        rig.tick()
    before = len(rig.airloads)
    jumped_to = rig.now_ns + 60 * S
    _send_samples(rig, jumped_to - 4 * MS, 5, alpha=0.06)
    rig.set_clock(jumped_to)
    rig.spin_until(lambda: len(rig.airloads) > before)
    rig.spin_for(0.05)
    after = rig.airloads[before:]
    assert len(after) == 1 and stamp_ns(after[0]) == jumped_to - 2 * MS
    assert dict(zip(AIRLOADS_FIELDS, after[0].position))['alpha'] == pytest.approx(0.06)
    status, values = rig.latest_diagnostics()
    assert status.level == status.ERROR
    assert 'clock jumped +60 s: 59 999 instants skipped' in status.message, status.message
    assert values['clock_jumps_total'] == '1' and values['instants_skipped_total'] == '59999'
    status, _ = rig.latest_diagnostics()           # one window only
    assert 'clock jumped' not in status.message


def test_defect17_02_a_jump_of_an_hour_in_topics_mode_is_counted(rig):
    rig.send(alpha=0.05, q=0.0, mach=MACH)
    rig.tick()
    out = rig.tick(periods=3_600_000)
    assert out['cn'] == pytest.approx(rig.airloads[0].position[3], rel=1e-12)  # state held
    status, _ = rig.latest_diagnostics()
    assert status.level == status.ERROR
    assert 'clock jumped +3600 s: 3 599 999 instants skipped' in status.message


def test_defect17_03_topics_mode_keeps_publishing_after_the_clock_goes_back(rig):
    rig.send(alpha=0.05, q=0.0, mach=MACH)
    rig.now_ns = 1000 * S
    for _ in range(3):
        rig.tick()
    reports = len(rig.diagnostics)
    rig.set_clock(400 * S)                     # /clock goes back 600 s
    out = rig.tick()
    assert stamp_ns(rig.airloads[-1]) == 400 * S + MS and out['alpha'] == 0.05
    for _ in range(5):
        rig.tick()
    stamps = [stamp_ns(m) for m in rig.airloads[-6:]]
    assert stamps == [400 * S + k * MS for k in range(1, 7)]
    rig.set_clock(401 * S + 2 * MS)             # past a diagnostics period after the jump
    rig.spin_until(lambda: any(stamp_ns(m) > 401 * S for m in rig.diagnostics[reports:]))
    jumped = [m.status[0] for m in rig.diagnostics[reports:]
              if 'clock jumped -600.002 s (back): the tick grid restarts at 400.001000 s'
              in m.status[0].message]     # from the last tick, 1000.003 s, to the next
    assert len(jumped) == 1 and jumped[0].level == jumped[0].ERROR


def test_defect17_02_a_stalled_tick_thread_steps_one_period_and_reports_the_jump():
    # The thread path of the bound (no ROS): a tick that stalls 300 ms with
    # max_catch_up 50 ms makes the next tick a ClockJump of >= 250 skipped periods
    # (a stall of the machine itself may add jumps, never remove this one).
    stop, ticks, jumps = threading.Event(), [], []

    def tick(periods, lateness_ns, tick_ns):
        ticks.append(periods)
        if len(ticks) == 5:
            time.sleep(0.3)
        if len(ticks) == 20:
            stop.set()

    run_schedule(MS, stop, lambda: 100_000, tick, lambda mono_ns: mono_ns,
                 lambda: 50 * MS, jumps.append)
    assert all(isinstance(jump, ClockJump) for jump in jumps)
    assert any(jump.skipped >= 250 for jump in jumps), jumps
    assert max(ticks) <= 51                      # no tick catches up more than 50 ms


def _stop(process):
    """SIGINT (after SIGCONT) and wait up to 10 s; kill a process that hangs. Its output."""
    process.send_signal(signal.SIGCONT)
    process.send_signal(signal.SIGINT)
    try:
        return process.communicate(timeout=10)[0]
    finally:
        if process.poll() is None:               # hung: leave nothing behind
            process.kill()
            process.communicate()


def test_defect17_02_sigint_is_honoured_right_after_an_hour_jump():
    # The process of the reproduction: sim time, stamped inputs, /clock at 1 kHz,
    # then +3600 s. It stepped 3.6 million instants in one tick (no load for > 12 s,
    # SIGINT ignored for > 20 s); now the first tick after the jump publishes at once
    # and SIGINT ends the process cleanly.
    namespace = '/defect17_02'
    process = subprocess.Popen(
        [sys.executable, '-m', 'airfoil_ros.nodes.airloads_node', '--ros-args',
         '-r', f'__ns:={namespace}', '-p', 'use_sim_time:=true', '-p', 'input_mode:=stamped',
         '-p', 'input_delay:=0.002', '-p', 'clock_tolerance:=3600.0'],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    context = rclpy.Context()
    rclpy.init(context=context)
    node = rclpy.node.Node('defect17_02_rig', context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    loads = []
    node.create_subscription(JointState, f'{namespace}/airloads', loads.append, 1000)
    clock = node.create_publisher(Clock, '/clock', 10)
    samples = node.create_publisher(JointState, f'{namespace}/inputs', 1000)

    def spin_until(condition, timeout):
        end = time.monotonic() + timeout
        while not condition():
            assert time.monotonic() < end and process.poll() is None, 'condition not met'
            executor.spin_once(timeout_sec=0.01)

    def publish(t_ns, alpha):
        sample = JointState(name=list(STAMPED_INPUT_NAMES), position=[alpha, MACH, 0.0])
        set_stamp(sample.header.stamp, t_ns)
        samples.publish(sample)
        clock.publish(Clock(clock=set_stamp(Time(), t_ns)))
    try:
        spin_until(lambda: node.count_subscribers(f'{namespace}/inputs')
                   and node.count_publishers(f'{namespace}/airloads'), 60.0)
        t_ns = START_NS
        while not loads:                         # until the node runs on our clock
            publish(t_ns, 0.05)
            t_ns += MS
            executor.spin_once(timeout_sec=0.002)
            assert t_ns < START_NS + 20 * S, 'no loads'
        jumped_to = t_ns + 3600 * S
        for k in range(5):
            publish(jumped_to - 4 * MS + k * MS, 0.06)
        end = time.monotonic() + 10.0            # /clock is best effort: go on ticking
        t_ns = jumped_to
        while stamp_ns(loads[-1]) < jumped_to - 2 * MS:
            assert time.monotonic() < end and process.poll() is None, 'no load after the jump'
            t_ns += MS
            publish(t_ns, 0.06)
            executor.spin_once(timeout_sec=0.05)
    finally:
        executor.shutdown()
        node.destroy_node()
        context.try_shutdown()
        out = _stop(process)
    assert process.returncode == 0, out
    assert 'clock jumped +3600' in out and 'Traceback' not in out, out


def test_defect17_02_a_suspended_process_is_a_steady_clock_jump():
    # The tick thread's clock is steady: a process stopped for 1.5 s (SIGSTOP, a
    # suspended VM) wakes 1.5 s late. Beyond max_catch_up (1 s) that is not 1500
    # periods stepped at once but a jump, reported at ERROR with its count.
    namespace = '/defect17_02_steady'
    process = subprocess.Popen(
        [sys.executable, '-m', 'airfoil_ros.nodes.airloads_node', '--ros-args',
         '-r', f'__ns:={namespace}', '-p', 'diagnostics_period:=0.2'],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    context = rclpy.Context()
    rclpy.init(context=context)
    node = rclpy.node.Node('defect17_02_steady_rig', context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    loads, reports = [], []
    node.create_subscription(JointState, f'{namespace}/airloads', loads.append, 1000)
    node.create_subscription(DiagnosticArray, '/diagnostics', lambda message: (
        reports.append(message.status[0]) if message.status[0].name
        == f'{namespace}/airloads_node' else None), 100)
    inputs = {name: node.create_publisher(Float64, f'{namespace}/{name}', 10)
              for name in ('alpha', 'q', 'mach')}

    def spin_until(condition, timeout):
        end = time.monotonic() + timeout
        while not condition():
            assert time.monotonic() < end and process.poll() is None, 'condition not met'
            executor.spin_once(timeout_sec=0.01)
    try:
        spin_until(lambda: all(node.count_subscribers(f'{namespace}/{name}')
                               for name in inputs), 60.0)
        end = time.monotonic() + 20.0
        while not loads:                         # a first message may precede matching
            assert time.monotonic() < end, 'no loads'
            for name, value in (('alpha', 0.05), ('q', 0.0), ('mach', MACH)):
                inputs[name].publish(Float64(data=value))
            executor.spin_once(timeout_sec=0.1)
        process.send_signal(signal.SIGSTOP)
        time.sleep(1.5)
        process.send_signal(signal.SIGCONT)
        spin_until(lambda: any('clock jumped +' in r.message for r in reports), 10.0)
    finally:
        executor.shutdown()
        node.destroy_node()
        context.try_shutdown()
        out = _stop(process)
    jumped = [r for r in reports if 'clock jumped +' in r.message]
    assert jumped[0].level == jumped[0].ERROR
    skipped = int(re.search(r'clock jumped \+[\d.]+ s: ([\d ]+) instants skipped',
                            jumped[0].message).group(1).replace(' ', ''))
    assert 1000 <= skipped <= 3000, jumped[0].message    # 1.5 s at 1 kHz, a stall beside
    assert process.returncode == 0, out


def _rss_bytes():
    with open('/proc/self/status') as stream:
        return next(int(line.split()[1]) * 1024 for line in stream
                    if line.startswith('VmRSS:'))


@pytest.mark.parametrize('rig', [dict(STAMPED, input_delay=0.02, underrun_policy='hold',
                                      interpolation='linear')], indirect=True)
def test_defect17_soak_warnings_jumps_both_ways_and_a_sender_that_stops(rig):
    # Issue 17's soak, CI-sized, on sim time: a warning on every step (alpha ~ 0.3 rad),
    # 100 Hz samples into a 1 kHz node (10 periods a tick), a sender that stops 1 s and
    # resumes, /clock jumps +5 s, +2 s and back -3 s, -1 s. Every instant is accounted
    # for: published, or skipped by a jump; memory stays flat.
    rig.set_clock(START_NS)
    step, published, expected, skipped = 10 * MS, 0, 0, 0
    rss = None

    def run(steps, samples=True, count=10):
        nonlocal expected
        for _ in range(steps):
            t_ns = rig.now_ns + step
            if samples:
                rig.send_sample('inputs', t_ns, STAMPED_INPUT_NAMES,
                                (0.3 + 0.01 * math.sin(t_ns * 1e-9), MACH, 0.0))
            rig.tick(periods=10, expect_output=count > 0)
            expected += count

    def start():
        # t - input_delay before the first sample: nothing, then its instant only.
        run(2, count=0)
        run(1, count=1)

    def jump(seconds):
        nonlocal expected, skipped
        target = rig.now_ns + seconds * S
        if seconds > 0:
            rig.send_sample('inputs', target, STAMPED_INPUT_NAMES, (0.3, MACH, 0.0))
            rig.tick(periods=seconds * 1000)
            expected += 1
            skipped += seconds * 1000 - 1
        else:       # the first tick after it restarts the grid and the sample ring ...
            rig.set_clock(target)
            run(1, samples=False, count=0)
            start()                              # ... which then fills as at start-up

    start()
    expected = 0
    first = len(rig.airloads)
    run(50)
    rss = _rss_bytes()
    run(150)
    jump(5)
    run(100, samples=False)                      # the sender stops for 1 s ...
    run(100)                                     # ... and resumes
    jump(-3)
    run(100)
    jump(2)
    run(100)
    jump(-1)
    run(100)
    rig.spin_for(0.1)
    published = len(rig.airloads) - first
    # + up to one per backward jump: the tick that finds it may still step on the old
    # samples (the ring restarts at the next sample).
    assert expected <= published <= expected + 2, (published, expected)
    status, values = rig.latest_diagnostics()
    assert values['clock_jumps_total'] == '4'
    assert values['instants_skipped_total'] == str(skipped) == '6998'
    assert rig.node.limited_log.totals['alpha_beyond_attached'] >= published
    assert abs(_rss_bytes() - rss) < 20 * 2 ** 20


# --- 6: diagnostics levels --------------------------------------------------------------

@pytest.mark.parametrize('rig', [dict(STAMPED, underrun_policy='wait', input_timeout=1.0)],
                         indirect=True)
def test_defect17_06_waiting_for_a_sender_an_hour_behind_is_an_error(rig):
    rig.set_clock(4000 * S)
    _send_samples(rig, 400 * S, 20)
    for _ in range(20):
        rig.tick(expect_output=False)
    assert rig.airloads == []
    status, _ = rig.latest_diagnostics()
    assert status.level == status.ERROR, status.message
    assert 'no output for' in status.message and 'underrun_policy wait' in status.message


@pytest.mark.parametrize('rig', [dict(STAMPED, input_timeout=0.05)], indirect=True)
def test_defect17_06_a_stopped_sender_is_an_error_with_the_reason(rig):
    rig.set_clock(START_NS)
    _send_samples(rig, START_NS - 5 * MS, 10)
    rig.tick()
    rig.spin_for(0.15)                           # no sample for 3 input_timeouts
    assert rig.tick() is not None                # held (stale_policy hold)
    status, _ = rig.latest_diagnostics()
    assert status.level == status.ERROR
    assert 'sender stopped: no inputs sample for more than input_timeout = 0.05 s' in (
        status.message)


# --- 15: cn_alpha_table slopes ----------------------------------------------------------

@pytest.mark.parametrize('table, match', (
    ([0.2, 1e308, 0.8, 6.0], r'cn_alpha_table: the value 1e\+308 at mach 0.2 is outside '
                             r'\(0, 100\]'),
    ([0.2, 6.0, 0.8, 0.0], r'the value 0.0 at mach 0.8 is outside \(0, 100\]'),
    ([0.2, 6.0, 0.8, -6.0], r'the value -6.0 at mach 0.8'),
), ids=('1e308', 'zero', 'negative'))
def test_defect17_15_cn_alpha_table_slopes_are_capped_as_cn_alpha(table, match):
    values = defaults()
    values['cn_alpha_table'] = table
    with pytest.raises(ParameterError, match=match):
        node_config(values)
    values['cn_alpha_table'] = [0.2, 100.0, 0.8, 6.0]     # the cap itself is accepted
    assert node_config(values).airfoil.lift_slope(0.2) == 100.0


def test_defect17_01_one_rclpy_logger_takes_every_level_from_the_rate_limit():
    # rclpy refuses a second severity from the same calling line ("Logger severity
    # cannot be changed between calls"): a warning, then an error, then info through one
    # RateLimitedLog on a node's logger must all be written.
    context = rclpy.Context()
    rclpy.init(context=context)
    node = rclpy.node.Node('defect17_01_levels', context=context)
    try:
        log = RateLimitedLog(node.get_logger())
        assert log.warn('a', 'a warning') and log.error('b', 'an error')
        assert log.info('c', 'a note') and log.debug('d', 'a detail')
        log.warn('a', 'again')                   # held back: within the second
        log.flush()                              # written at its own (warning) level
        assert log.pending() == {}
    finally:
        node.destroy_node()
        context.try_shutdown()
