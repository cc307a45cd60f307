# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Test set-up: keep DDS traffic on this machine and in a domain of its own."""

import os

# Before any rclpy import: discovery stays on localhost, in a domain unlikely to
# collide with another test run on the same machine.
os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
os.environ.setdefault('ROS_DOMAIN_ID', str(100 + os.getpid() % 100))
