# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The parameter table, its validation, input plausibility and the diagnostics rule (no DDS)."""

import array
import math
import re

from airfoil_ros.model.loads import dynamic_pressure, section_wrench
from airfoil_ros.nodes.diagnostics import assess, ERROR, OK, WARN, Window
from airfoil_ros.nodes.parameter_spec import widen
from airfoil_ros.nodes.parameters import (
    defaults, input_error, node_config, ParameterError, PARAMETERS,
)
import pytest
from rclpy.parameter import Parameter

TABLE = [0.2, 6.3, 0.8, 10.6]


def _config(**changes):
    values = defaults()
    values.update(changes)
    return node_config(values)


@pytest.mark.parametrize('table', (TABLE, tuple(TABLE), array.array('d', TABLE)),
                         ids=('list', 'tuple', 'array.array'))
def test_tables_arrive_as_any_sequence_rclpy_hands_over(table):
    config = _config(cn_alpha_table=table, x_ac_table=array.array('d', [0.2, 0.24, 0.8, 0.21]))
    assert config.airfoil.lift_slope(0.5) == pytest.approx(8.45, rel=1e-12)
    assert config.airfoil.aerodynamic_centre(0.5) == pytest.approx(0.225, rel=1e-12)


def test_an_empty_table_leaves_the_number_in_use():
    config = _config(cn_alpha=6.0, cn_alpha_table=[], x_ac=0.3, x_ac_table=array.array('d'))
    assert config.airfoil.lift_slope(0.5) == 6.0 and config.airfoil.aerodynamic_centre(0.5) == 0.3


def test_a_table_replaces_the_number():
    assert _config(cn_alpha=6.0, cn_alpha_table=TABLE).airfoil.lift_slope(0.2) == 6.3


@pytest.mark.parametrize('name, value, match', (
    ('cn_alpha', 'abc', r"cn_alpha = 'abc': expected a number"),
    ('cn_alpha', [0.1, 6.0], r'cn_alpha = \[0.1, 6.0\]: expected a number'),
    ('cn_alpha_table', ['a', 'b', 'c', 'd'], r"cn_alpha_table = \['a', 'b', 'c', 'd'\]: "
                                             'expected a list of numbers'),
    ('cn_alpha_table', [0.2, 6.0, 0.8], r'got 3 numbers'),
    ('qos_depth', 10.0, r'qos_depth = 10.0: expected an integer'),
    ('publish_separate', 1, r'publish_separate = 1: expected true or false'),
    ('rate_hz', math.nan, r'rate_hz = nan is not finite'),
    ('x_ac', -100.0, r'x_ac = -100.0 is outside \[0.0, 1.0\]'),
    ('input_reliability', 'fast', r"input_reliability = 'fast' is not one of"),
), ids=('string-for-number', 'list-for-number', 'strings-in-table', 'odd-table',
        'double-for-integer', 'integer-for-bool', 'nan', 'x_ac-outside-chord', 'reliability'))
def test_wrong_types_and_values_are_refused_naming_them(name, value, match):
    with pytest.raises(ParameterError, match=match):
        _config(**{name: value})


def test_every_parameter_has_one_ros_type():
    for spec in PARAMETERS:
        expected = Parameter.Type.DOUBLE_ARRAY if spec.table or spec.array else (
            Parameter.Type.STRING_ARRAY if spec.strings else
            Parameter.Type.from_parameter_value(spec.default))
        assert expected != Parameter.Type.BYTE_ARRAY, spec.name
        assert spec.ros_type == expected, spec.name


@pytest.mark.parametrize('given, expected, value', (
    (Parameter('p', Parameter.Type.INTEGER, 500), Parameter.Type.DOUBLE, 500.0),
    (Parameter('p', Parameter.Type.INTEGER_ARRAY, [1, 2]), Parameter.Type.DOUBLE_ARRAY,
     [1.0, 2.0]),
    (Parameter('p', Parameter.Type.NOT_SET, None), Parameter.Type.DOUBLE_ARRAY, []),
    (Parameter('p', Parameter.Type.STRING, 'abc'), Parameter.Type.DOUBLE, 'abc'),
    (Parameter('p', Parameter.Type.DOUBLE, 10.0), Parameter.Type.INTEGER, 10.0),
), ids=('int-to-double', 'int-array', 'yaml-empty-list', 'string-kept', 'double-kept'))
def test_widen_converts_only_without_loss(given, expected, value):
    widened = widen(given, expected)
    assert widened.value == value and isinstance(widened.value, type(value))


@pytest.mark.parametrize('name, value, reason', (
    ('alpha', 1e308, r'\|alpha\| > alpha_limit = 3.14159'),
    ('alpha', -3.2, r'\|alpha\| > alpha_limit'),
    ('q', 1e308, r'\|q\| > q_limit = 1'),
    ('q', math.nan, 'not finite'),
    ('mach', 0.99, 'outside the valid range'),
), ids=('alpha-huge', 'alpha-beyond-pi', 'q-huge', 'q-nan', 'mach-high'))
def test_implausible_inputs_are_rejected(name, value, reason):
    error = input_error(_config(), name, value)
    assert error is not None and re.search(reason, error), error


@pytest.mark.parametrize('name, value', (('alpha', math.pi), ('alpha', -0.3), ('q', -1.0),
                                         ('mach', 0.5)), ids=('alpha-pi', 'alpha', 'q', 'mach'))
def test_plausible_inputs_pass(name, value):
    assert input_error(_config(), name, value) is None


@pytest.mark.parametrize('window, level, reason', (
    (Window(rate_target=1000.0, rate_achieved=999.0, ticks=999, published=999), OK, None),
    (Window(rejected={'alpha': 3}, published=5), WARN, '3 alpha rejected'),
    (Window(underruns=2, published=5), WARN, '2 input underruns'),
    (Window(stale=('mach',), stale_policy='hold', published=5), WARN, 'stale: mach (hold)'),
    (Window(log_dropped=986, published=5), WARN, 'logger dropped 986 messages'),
    (Window(rate_target=1000.0, rate_achieved=547.0, rate_margin=0.05, ticks=547,
            published=547), WARN, 'rate 547.0 Hz below target 1000 Hz by more than 5%'),
    (Window(duplicates=1, published=5), WARN, '1 other node(s) with this fully'),
    (Window(log_error='failed: [Errno 28] No space left', published=5), ERROR,
     'logging failed: failed: [Errno 28]'),
    (Window(states_restored=1, published=5), ERROR, 'became non-finite 1 times'),
    (Window(tick_failures=2, published=5), ERROR, '2 ticks failed: nothing stepped'),
    (Window(beyond_limit=3, no_input_ms=25.4, published=5, underrun_policy='extrapolate'),
     WARN, '3 instants further than extrapolation_limit past the newest sample, inputs '
     'held (up to 25 ms past it since start)'),
    (Window(clock_problem='no /clock: x'), ERROR, 'no /clock: x'),
    (Window(step_error='step rejected: mach = 0.4 is outside', published=0), ERROR,
     'no output: step rejected: mach = 0.4'),
), ids=('ok', 'rejected', 'underrun', 'stale', 'dropped', 'rate-shortfall', 'duplicate',
        'log-failed', 'state-restored', 'tick-failed', 'held-beyond-limit', 'no-clock',
        'held-mach-outside'))
def test_diagnostics_levels_and_reasons(window, level, reason):
    got_level, reasons = assess(window)
    assert got_level == level
    assert (reasons == []) if reason is None else any(reason in r for r in reasons), reasons


def test_rate_within_the_margin_is_ok():
    window = Window(rate_target=1000.0, rate_achieved=951.0, rate_margin=0.05, ticks=951,
                    published=951)
    assert assess(window) == (OK, [])


def test_wrench_is_coefficients_times_dynamic_pressure_chord_and_span():
    q_dyn = 0.5 * 1.225 * (0.4 * 340.3) ** 2
    assert dynamic_pressure(1.225, 0.4, 340.3) == pytest.approx(q_dyn, rel=1e-15)
    wrench = section_wrench(0.5, 0.01, -0.02, 0.4, 340.3, 1.225, 0.3, 2.0)
    assert wrench.force_z == pytest.approx(q_dyn * 0.3 * 2.0 * 0.5, rel=1e-15)
    assert wrench.force_x == pytest.approx(q_dyn * 0.3 * 2.0 * 0.01, rel=1e-15)
    # nose-up C_M > 0 is a negative torque about y (REP 103: y left, z up, x forward)
    assert wrench.torque_y == pytest.approx(q_dyn * 0.3 ** 2 * 2.0 * 0.02, rel=1e-15)
    assert (wrench.force_y, wrench.torque_x, wrench.torque_z) == (0.0, 0.0, 0.0)
