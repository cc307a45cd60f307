# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Starting and stopping the package's nodes from the tools (demo, benchmarks).

``executable`` finds a console script, ``config_file`` a shipped parameter file,
``domain_id`` the quiet ROS domain a benchmark uses, ``demo_domain_id`` a demo's,
``stop_processes`` ends them with SIGINT (as a user's Ctrl-C) and kills what does
not stop, ``tool_node`` runs a tool's own node (a probe or a publisher) beside them.
"""

import contextlib
import os
from pathlib import Path
import shutil
import signal
import subprocess
import sys
import time

import rclpy
from rclpy.executors import SingleThreadedExecutor


def executable(name):
    """Path of an installed console script (beside this Python first)."""
    found = shutil.which(name, path=os.path.dirname(sys.executable) + os.pathsep
                         + os.environ.get('PATH', ''))
    if found is None:
        raise RuntimeError(f'{name} is not installed (pip install -e . first)')
    return found


def config_file(name):
    """Path of a shipped config file: the installed share/ copy, else the source tree's."""
    try:
        from ament_index_python.packages import get_package_share_directory
        path = Path(get_package_share_directory('airfoil_ros')) / 'config' / name
        if path.exists():
            return path
    except (ImportError, LookupError, OSError, ValueError):
        pass
    return Path(__file__).resolve().parents[2] / 'config' / name


# How long a probe listens for other nodes in a domain [s]: on one machine, discovery
# of a running node took under 0.2 s here (the shared-memory and loopback locators).
PROBE_LISTEN_S = 0.6


def domain_is_quiet(domain, listen_s=PROBE_LISTEN_S):
    """Return True when no node but a probe of ours shows up in ``domain`` within ``listen_s``."""
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=domain)
    try:
        node = rclpy.create_node('airfoil_ros_domain_probe', context=context,
                                 enable_rosout=False, start_parameter_services=False)
        try:
            deadline = time.monotonic() + listen_s
            while time.monotonic() < deadline:
                others = [name for name, _ in node.get_node_names_and_namespaces()
                          if name != 'airfoil_ros_domain_probe']
                if others:
                    return False
                time.sleep(0.05)
            return True
        finally:
            node.destroy_node()
    finally:
        context.try_shutdown()


def domain_id(first, count):
    """Return a quiet ROS domain for a run, among ``first`` .. ``first + count - 1``.

    The search starts at the one the pid picks and takes the first domain in which no
    other node shows up (``domain_is_quiet``), so a run's figures are its own nodes'
    and not those of another run or a rig on the same network.

    Raises
    ------
    RuntimeError
        Every domain of the range has nodes in it.
    """
    start = os.getpid() % count
    for offset in range(count):
        candidate = first + (start + offset) % count
        if domain_is_quiet(candidate):
            return candidate
    raise RuntimeError(f'every ROS domain of {first}..{first + count - 1} has nodes in it: '
                       'set ROS_DOMAIN_ID to the one to use')


# rclpy accepts ROS_DOMAIN_ID 0..232 (the DDS port arithmetic's limit).
DOMAIN_ID_MAX = 232


def demo_domain_id(first=60, count=40):
    """Return a demo's ROS domain: ``ROS_DOMAIN_ID`` when set, else ``domain_id(first, count)``.

    With ``ROS_DOMAIN_ID`` exported, ``ros2 topic echo /airloads`` in the same shell
    sees the demo; without it the demo runs in a domain where no other node is.

    Raises
    ------
    ValueError
        ``ROS_DOMAIN_ID`` is set but is not an integer in 0..232.
    """
    text = os.environ.get('ROS_DOMAIN_ID', '').strip()
    if not text:
        return domain_id(first, count)
    try:
        value = int(text)
    except ValueError:
        value = -1
    if not 0 <= value <= DOMAIN_ID_MAX:
        raise ValueError(f'ROS_DOMAIN_ID = {text!r}: expected an integer in 0..{DOMAIN_ID_MAX}')
    return value


def stop_processes(processes, timeout=10.0):
    """SIGINT each process, wait for all, kill those still running after ``timeout``."""
    for process in processes:
        process.send_signal(signal.SIGINT)
    for process in processes:
        try:
            process.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            process.kill()


@contextlib.contextmanager
def tool_node(node_class, domain_id):
    """Yield ``(node, executor)``: a ``node_class`` in a context of its own on ``domain_id``.

    The tool spins ``executor`` itself; on leaving, the executor, the node and the
    context are shut down (after whatever the ``with`` block's own cleanup stops).
    """
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=domain_id)
    node = node_class(context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    try:
        yield node, executor
    finally:
        executor.shutdown()
        node.destroy_node()
        context.try_shutdown()
