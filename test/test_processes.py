# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The tools' choice of a ROS domain: one where no other node is (real rclpy, real DDS)."""

from airfoil_ros.tools import processes
import pytest
import rclpy

# A domain no test run, tool range or default ROS set-up uses.
SPARE_DOMAIN = 231


@pytest.fixture
def node_in_spare_domain():
    """Keep a node of another context alive in ``SPARE_DOMAIN`` for the test."""
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=SPARE_DOMAIN)
    node = rclpy.create_node('someone_else', context=context)
    yield node
    node.destroy_node()
    context.try_shutdown()


def test_an_empty_domain_is_quiet():
    assert processes.domain_is_quiet(SPARE_DOMAIN)


def test_a_domain_with_a_node_is_not_quiet(node_in_spare_domain):
    # The probe must see the node within its listening time (0.2 s measured here, on a
    # loaded machine); 5 s leaves room for a 20 ms stall many times over.
    assert not processes.domain_is_quiet(SPARE_DOMAIN, listen_s=5.0)


def test_the_search_skips_a_domain_with_a_node(node_in_spare_domain):
    with pytest.raises(RuntimeError, match=f'{SPARE_DOMAIN}..{SPARE_DOMAIN}.*ROS_DOMAIN_ID'):
        processes.domain_id(SPARE_DOMAIN, 1)
    assert processes.domain_id(SPARE_DOMAIN, 2) == SPARE_DOMAIN + 1
