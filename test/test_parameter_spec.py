# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""ParameterTable on a real rclpy node: typed declarations, widening, one validation callback."""

from airfoil_ros.nodes.parameter_spec import (
    check_values, defaults, ParameterError, ParameterSpec, ParameterTable,
)
import pytest
import rclpy
from rclpy.node import Node
from rclpy.parameter import Parameter

SPECS = (
    ParameterSpec('rate_hz', 100.0, 'a rate [Hz]', 1.0, 1000.0),
    ParameterSpec('names', [], 'a list of names', strings=True),
    ParameterSpec('gains', [0.0, 1.0], 'a list of numbers', array=True),
    ParameterSpec('mode', 'a', 'a choice', choices=('a', 'b'), read_only=True),
)


def _validate(values):
    check_values(values, SPECS)
    if len(set(values['names'])) != len(values['names']):
        raise ParameterError(f"names = {list(values['names'])}: each name once")
    return dict(values)


@pytest.fixture
def table(request):
    context = rclpy.Context()
    rclpy.init(context=context)
    overrides = [Parameter(name, value=value)
                 for name, value in getattr(request, 'param', {}).items()]
    node = Node('spec_probe', context=context, parameter_overrides=overrides)
    try:
        made = ParameterTable(node, SPECS, _validate)
        changes = []
        made.on_change(changes.append)
        yield made, node, changes
    finally:
        node.destroy_node()
        context.try_shutdown()


def test_defaults_and_types(table):
    made, node, _ = table
    assert made.config == defaults(SPECS)
    assert node.get_parameter('names').type_ == Parameter.Type.STRING_ARRAY
    assert node.get_parameter('gains').type_ == Parameter.Type.DOUBLE_ARRAY


@pytest.mark.parametrize('table', [{'names': ['left', 'right'], 'rate_hz': 200,
                                    'gains': [1, 2]}], indirect=True)
def test_start_up_overrides_are_widened(table):
    made, _, _ = table
    assert made.config['names'] == ['left', 'right'] and made.config['rate_hz'] == 200.0
    assert list(made.config['gains']) == [1.0, 2.0]


def test_changes_are_validated_in_one_callback_and_applied(table):
    made, node, changes = table
    assert node.set_parameters([Parameter('names', value=['x', 'y'])])[0].successful
    assert changes[-1]['names'] == ['x', 'y']
    refused = node.set_parameters([Parameter('names', value=['x', 'x'])])[0]
    assert not refused.successful and "names = ['x', 'x']: each name once" in refused.reason
    assert node.set_parameters([Parameter('rate_hz', value=50)])[0].successful   # widened
    assert node.get_parameter('rate_hz').value == 50.0
    fixed = node.set_parameters([Parameter('use_sim_time', value=True)])[0]
    assert not fixed.successful and 'use_sim_time is fixed at start-up' in fixed.reason
    assert len(changes) == 2


@pytest.mark.parametrize('value, match', (
    (['a', 1], r"names = \['a', 1\]: expected a list of strings"),
    ('a', r"names = 'a': expected a list of strings"),
), ids=('mixed', 'string'))
def test_a_string_array_takes_strings_only(value, match):
    values = defaults(SPECS)
    values['names'] = value
    with pytest.raises(ParameterError, match=match):
        check_values(values, SPECS)
