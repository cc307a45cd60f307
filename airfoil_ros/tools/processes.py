# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Starting and stopping the package's nodes from the tools (demo, benchmarks).

``executable`` finds a console script, ``config_file`` a shipped parameter file,
``domain_id`` the ROS domain a run uses, ``stop_processes`` ends them with SIGINT
(as a user's Ctrl-C) and kills what does not stop.
"""

import os
from pathlib import Path
import shutil
import signal
import subprocess
import sys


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


def domain_id(first, count):
    """Return a ROS domain for a run: one of ``first`` .. ``first + count - 1`` from the pid.

    Runs of the tools stay apart from each other and from other nodes this way.
    """
    return first + os.getpid() % count


def stop_processes(processes, timeout=10.0):
    """SIGINT each process, wait for all, kill those still running after ``timeout``."""
    for process in processes:
        process.send_signal(signal.SIGINT)
    for process in processes:
        try:
            process.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            process.kill()
