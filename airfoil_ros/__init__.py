# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""airfoil_ros: real-time unsteady airloads of a 2-D airfoil (Leishman-Nguyen)."""

__version__ = '0.1.0'
