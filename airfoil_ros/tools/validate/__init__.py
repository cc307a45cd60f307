# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""``airfoil-ros validate``: the paper's cases, the flutter cases, the NASA stall frames."""
