# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Test set-up: keep DDS traffic on this machine and in a domain of its own."""

import fcntl
import os
import tempfile

# Domains a test run may take; each is held by an exclusive lock on a file for the
# run's lifetime, so two runs on one machine never share a domain.
DOMAINS = range(100, 200)


def _claim_domain():
    """Lock the first free domain of ``DOMAINS``; return (domain, the open lock file)."""
    start = os.getpid() % len(DOMAINS)
    for offset in range(len(DOMAINS)):
        domain = DOMAINS[(start + offset) % len(DOMAINS)]
        path = os.path.join(tempfile.gettempdir(), f'airfoil_ros_test_domain_{domain}.lock')
        lock = open(path, 'w')
        try:
            fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            lock.close()
            continue
        return domain, lock
    raise RuntimeError(f'every ROS domain of {DOMAINS} is taken by another test run')


# Before any rclpy import: discovery stays on localhost, in a domain no other test run
# on this machine uses (unless ROS_DOMAIN_ID is set).
os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
if 'ROS_DOMAIN_ID' not in os.environ:
    _DOMAIN, _DOMAIN_LOCK = _claim_domain()
    os.environ['ROS_DOMAIN_ID'] = str(_DOMAIN)
