# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""QoS, executor, start-up errors, spin and shutdown shared by the nodes.

A node's parameters come from ``parameter_spec``, its ticks from ``ticker``.
"""

import signal
import sys
import threading

import rclpy
from rclpy._rclpy_pybind11 import RCLError
from rclpy.exceptions import (
    InvalidParameterTypeException, InvalidParameterValueException, ParameterException,
)
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.qos import qos_profile_sensor_data, QoSProfile, ReliabilityPolicy

RELIABILITY = {'reliable': ReliabilityPolicy.RELIABLE,
               'best_effort': ReliabilityPolicy.BEST_EFFORT}


class StartupError(ValueError):
    """A command-line argument, parameter file or parameter a node cannot start with."""


def spin_until_stopped(executor, finished=lambda: False, stop=None):
    """Spin ``executor`` until ``stop`` is set, ``finished()`` or the context shuts down.

    ``stop`` is the threading.Event that ``run_node`` sets on SIGINT and SIGTERM.
    Without it, the signals set a flag of this call's own while it runs (and raise
    as before once it returned). The spin uses ``spin_once`` with a timeout because
    ``EventsExecutor.spin()`` never returns here.
    """
    handlers = {}
    if stop is None:
        stop = threading.Event()
        handlers = {number: signal.signal(number, lambda *_: stop.set())
                    for number in (signal.SIGINT, signal.SIGTERM)}
    try:
        while not stop.is_set() and not finished() and executor.context.ok():
            executor.spin_once(timeout_sec=0.1)
    finally:
        for number, handler in handlers.items():
            signal.signal(number, handler)


def build_qos(kind, depth=10):
    """Build a topic QoS: ``reliable`` or ``best_effort`` with ``depth``, or ``sensor_data``."""
    if kind == 'sensor_data':
        return qos_profile_sensor_data
    return QoSProfile(depth=depth, reliability=RELIABILITY[kind])


def build_executor(kind):
    """Build the executor named by the ``executor`` parameter."""
    if kind == 'events':
        from rclpy.experimental import EventsExecutor
        return EventsExecutor()
    return SingleThreadedExecutor()


# --- start-up ---------------------------------------------------------------------------

_STARTUP_ERRORS = (StartupError, ParameterException, InvalidParameterTypeException,
                   InvalidParameterValueException, ValueError, TypeError, OSError)


def startup_message(error):
    """One line for a start-up error: rcl's first line, or the exception's text."""
    text = str(error).strip()
    if isinstance(error, RCLError):
        # "failed to initialize rcl: Couldn't parse params file: '...'. Error: ..., at x.c:1"
        text = text.split(', at ')[0].replace('\n', ' ')
    return text.splitlines()[0] if text else type(error).__name__


def run_node(program, make, spin, args=None):
    """Run a node's entry point: one line and exit code 2 for any start-up error.

    Parameters
    ----------
    program : str
        Name printed before an error message.
    make : callable
        ``make() -> node``: declares and validates parameters (may raise).
    spin : callable
        ``spin(node, stop)``: runs until the threading.Event ``stop`` is set.
    args : list of str, optional
        Command line, as for ``rclpy.init``.

    Returns
    -------
    int
        0 after a clean stop, 2 after a start-up error (also printed to stderr).
    """
    try:
        rclpy.init(args=args)
    except RCLError as error:              # malformed or missing --params-file, bad --ros-args
        print(f'{program}: {startup_message(error)}', file=sys.stderr)
        return 2
    # From here to the exit, SIGINT and SIGTERM only set ``stop``: no KeyboardInterrupt
    # is raised inside a callback (the EventsExecutor logs it as FATAL) or while the
    # EventsExecutor is destroyed (C++ calling into Python: pybind11 aborts the
    # process). A second signal is the rule: Ctrl-C in a terminal (or `timeout`)
    # signals the process group, and ros2 launch forwards it once more.
    stop = threading.Event()
    for number in (signal.SIGINT, signal.SIGTERM):
        signal.signal(number, lambda *_: stop.set())
    node = None
    try:
        try:
            node = make()
        except _STARTUP_ERRORS as error:
            print(f'{program}: {startup_message(error)}', file=sys.stderr)
            return 2
        spin(node, stop)
    except ExternalShutdownException:
        pass
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
        # The process exits next; Python's finalization resets handlers it installed
        # to the default (a late signal would kill it), but leaves "ignore" alone.
        for number in (signal.SIGINT, signal.SIGTERM):
            signal.signal(number, signal.SIG_IGN)
    return 0


def summary_line(summary):
    """``run summary: key value, ...`` of a node's whole-run figures (floats rounded)."""
    return 'run summary: ' + ', '.join(
        f'{key} {value:.0f}' if isinstance(value, float) else f'{key} {value}'
        for key, value in summary.items())


def say_at_shutdown(node, text, limited_log=None):
    """Log ``text`` (INFO) as a node shuts down, and first what ``limited_log`` holds back.

    After SIGINT/SIGTERM the context is shut down and /rosout gone: the lines go to
    stderr in the logger's format instead.
    """
    if node.context.ok():
        if limited_log is not None:
            limited_log.flush()
        node.get_logger().info(text)
        return
    if limited_log is not None:
        limited_log.flush(lambda level, line: print(
            f'[{level.upper()}] [{node.get_name()}]: {line}', file=sys.stderr))
    print(f'[INFO] [{node.get_name()}]: {text}', file=sys.stderr)
