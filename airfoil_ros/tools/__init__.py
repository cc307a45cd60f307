# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The ``airfoil-ros`` command line and what it runs.

``cli`` parses (and nothing else); ``freq``, ``flutter``, ``bags`` (replay, info,
play, reindex) are commands; ``validate/`` the cases with their checks, ``bench/``
the benchmarks, ``demo/`` the demos; ``processes`` starts and stops the nodes;
``fidelity`` compares live loads with the offline solution (demo and bench).
"""
