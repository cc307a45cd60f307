# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Moved to ``airfoil_ros.tools.validate.cases`` (issue 18 item 5): an alias.

It stays until the tests that import it use the new path; then it is deleted.
"""

import sys

from airfoil_ros.tools.validate import cases

sys.modules[__name__] = cases
