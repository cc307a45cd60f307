# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""``airfoil-ros bench``: the model, the node in real time, its fidelity, the log, tables.

``machine`` holds the machine's own figures (the bare-loop floor, CPU and RSS of a
process) that the others are read against.
"""
