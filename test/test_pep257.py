# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""ament_pep257 over the package (as in the ROS 2 ament_python templates)."""

from ament_pep257.main import main
import pytest


@pytest.mark.linter
@pytest.mark.pep257
def test_pep257():
    # numpydoc layout (summary on the first line) instead of ament's D213 default.
    rc = main(argv=['.', 'test', '--convention', 'numpy', '--add-ignore',
                    'D100', 'D101', 'D102', 'D103', 'D104', 'D105', 'D106'])
    assert rc == 0, 'Found code style errors / warnings'
