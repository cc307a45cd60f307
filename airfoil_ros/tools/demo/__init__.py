# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""``airfoil-ros demo``: motion_node driving airloads_node (``airloads``), the flutter loop.

``config_file`` is re-exported here for the tests that still import it from its old
path (``airfoil_ros.tools.demo``); it lives in ``airfoil_ros.tools.processes``.
"""

from airfoil_ros.tools.processes import config_file  # noqa: F401 (the old path)
