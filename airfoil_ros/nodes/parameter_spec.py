# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""One way for a node to have parameters: a table of ``ParameterSpec`` rows.

From a node's table come its typed declarations with descriptors and ranges
(``ParameterTable``), the check of a full set of values (``check_values``, no ROS
needed), the defaults (``defaults``) and the documentation table
(``markdown_table``). ``ParameterTable`` validates every change in one callback
(the node's ``validate(values) -> config``): a refused change is answered with the
reason, never raised. Every parameter has one ROS type (that of its default;
``array`` and ``table`` ones are double arrays), so parameter files stack and
``ros2 param set`` types are checked; an integer given for a double is widened.
"""

import array
from dataclasses import dataclass
import math
from numbers import Real
from typing import Optional, Tuple

from airfoil_ros.model import ParameterError
from rcl_interfaces.msg import (
    FloatingPointRange, IntegerRange, ParameterDescriptor, SetParametersResult,
)
from rclpy.parameter import Parameter


@dataclass(frozen=True)
class ParameterSpec:
    """One node parameter.

    ``low``/``high`` bound numbers (inclusive), ``choices`` bound strings;
    ``read_only`` ones are fixed at start-up; ``array`` ones are lists of numbers
    (double arrays); ``table`` ones are double arrays holding a flat ``[mach,
    value, mach, value, ...]`` list or nothing (unused); ``strings`` ones are lists
    of strings (string arrays).
    """

    name: str
    default: object
    description: str
    low: Optional[float] = None
    high: Optional[float] = None
    choices: Optional[Tuple[str, ...]] = None
    read_only: bool = False
    table: bool = False
    array: bool = False
    strings: bool = False

    @property
    def ros_type(self):
        """Return the parameter's one ROS type."""
        if self.strings:
            return Parameter.Type.STRING_ARRAY
        if self.table or self.array:
            return Parameter.Type.DOUBLE_ARRAY
        return Parameter.Type.from_parameter_value(self.default)


# --- checks without ROS -----------------------------------------------------------------

def _check_type(spec, value):
    """Refuse a value whose type is not the parameter's, naming the expected type."""
    if spec.strings:
        ok = not isinstance(value, (str, bytes)) and all(isinstance(v, str) for v in value)
        expected = 'a list of strings'
    elif spec.table or spec.array:
        ok = not isinstance(value, (str, bytes)) and all(
            isinstance(v, Real) and not isinstance(v, bool) for v in value)
        expected = 'a list of numbers'
        if ok and not all(math.isfinite(v) for v in value):
            raise ParameterError(f'{spec.name} = {list(value)}: every value must be finite')
    elif isinstance(spec.default, bool):
        ok, expected = isinstance(value, bool), 'true or false'
    elif isinstance(spec.default, int):
        ok, expected = isinstance(value, int) and not isinstance(value, bool), 'an integer'
    elif isinstance(spec.default, float):
        ok, expected = isinstance(value, Real) and not isinstance(value, bool), 'a number'
    else:
        ok, expected = isinstance(value, str), 'a string'
    if not ok:
        raise ParameterError(f'{spec.name} = {value!r}: expected {expected}')
    if isinstance(value, Real) and not math.isfinite(value):
        raise ParameterError(f'{spec.name} = {value} is not finite')


def check_values(values, specs):
    """Check every value of ``specs`` against its type, choices and range.

    Raises
    ------
    ParameterError
        Naming the first bad value and its limit.
    """
    for spec in specs:
        value = values[spec.name]
        _check_type(spec, value)
        if spec.choices is not None and value not in spec.choices:
            raise ParameterError(f'{spec.name} = {value!r} is not one of: '
                                 + ', '.join(spec.choices))
        if spec.low is not None and not spec.low <= value <= spec.high:
            raise ParameterError(
                f'{spec.name} = {value} is outside [{spec.low}, {spec.high}]')


def defaults(specs):
    """Every parameter's default value, by name."""
    return {spec.name: spec.default for spec in specs}


def markdown_table(specs):
    """Write the documentation's parameter list from ``specs``."""
    lines = ['| parameter | default | range | description |', '|---|---|---|---|']
    for spec in specs:
        if spec.choices:
            limits = ' / '.join(spec.choices)
        elif spec.low is not None:
            limits = f'{spec.low:g} .. {spec.high:g}'
        else:
            limits = 'Mach table' if spec.table else ''
        note = ' (read-only)' if spec.read_only else ''
        lines.append(f'| `{spec.name}` | `{spec.default!r}` | {limits} | '
                     f'{spec.description}{note} |')
    return '\n'.join(lines)


# --- ROS declarations -------------------------------------------------------------------

_TYPE_NAMES = {
    Parameter.Type.BOOL: 'a bool (true or false)', Parameter.Type.INTEGER: 'an integer',
    Parameter.Type.DOUBLE: 'a number (double)', Parameter.Type.STRING: 'a string',
    Parameter.Type.DOUBLE_ARRAY: 'a list of numbers (double array)',
    Parameter.Type.STRING_ARRAY: 'a list of strings (string array)',
}
_ARRAYS = (Parameter.Type.DOUBLE_ARRAY, Parameter.Type.STRING_ARRAY)


def descriptor(spec):
    """Build the ParameterDescriptor of ``spec``: description, read-only, range or choices."""
    built = ParameterDescriptor(description=spec.description, read_only=spec.read_only)
    if spec.table:
        built.additional_constraints = ('empty, or [mach, value, ...] with at least two '
                                        'pairs, Mach strictly increasing')
    elif spec.low is not None and isinstance(spec.default, int):
        built.integer_range = [IntegerRange(from_value=int(spec.low),
                                            to_value=int(spec.high), step=1)]
    elif spec.low is not None:
        built.floating_point_range = [FloatingPointRange(from_value=float(spec.low),
                                                         to_value=float(spec.high))]
    if spec.choices:
        built.additional_constraints = 'one of: ' + ', '.join(spec.choices)
    return built


def widen(parameter, expected):
    """Convert ``parameter`` to the ``expected`` type where no information is lost.

    An integer becomes a double, an integer array a double array, an empty
    array of any type (or the no-value rcl's YAML parser makes of ``[]``) an empty
    double or string array; anything else is returned unchanged.
    """
    value = parameter.value
    if expected in _ARRAYS and parameter.type_ == Parameter.Type.NOT_SET:
        return Parameter(parameter.name, expected, [])
    if expected == Parameter.Type.STRING_ARRAY and parameter.type_ != expected and (
            isinstance(value, (list, tuple, array.array)) and len(value) == 0):
        return Parameter(parameter.name, expected, [])
    if expected == Parameter.Type.DOUBLE and parameter.type_ == Parameter.Type.INTEGER:
        return Parameter(parameter.name, expected, float(value))
    if expected == Parameter.Type.DOUBLE_ARRAY and parameter.type_ != expected and (
            parameter.type_ == Parameter.Type.INTEGER_ARRAY or (
                isinstance(value, (list, tuple, array.array)) and len(value) == 0)):
        return Parameter(parameter.name, expected, [float(v) for v in value])
    return parameter


def declare_typed(node, specs):
    """Declare ``specs`` statically typed, widening and checking the start-up overrides.

    Raises
    ------
    ParameterError
        Naming the parameter, the value given and the type expected.
    """
    # rclpy keeps the command-line and file overrides in Node._parameter_overrides and
    # reads them while declaring: widen them first (500 for a double is 500.0). A
    # parameter declared by type takes its value from there, so the default goes there
    # too when nothing overrides it; rclpy infers a byte array from [], so empty arrays
    # are set after declaring (they cannot be read-only).
    overrides = node._parameter_overrides
    empty = []
    for spec in specs:
        name, type_ = spec.name, spec.ros_type
        override = widen(overrides.get(name, Parameter(name, type_, spec.default)), type_)
        if override.type_ != type_:
            raise ParameterError(f'parameter {name} = {override.value!r} '
                                 f'({override.type_.name.lower()}): expected '
                                 f'{_TYPE_NAMES.get(type_, type_.name)}')
        if type_ in _ARRAYS and not len(override.value):
            overrides.pop(name, None)
            empty.append(override)
        else:
            overrides[name] = override
        node.declare_parameter(name, type_, descriptor(spec))
    if empty:
        node.set_parameters(empty)


# Errors a node's ``validate`` may raise on a bad set of values: refused with the text.
VALIDATION_ERRORS = (ParameterError, TypeError, ValueError, OverflowError, OSError)


class ParameterTable:
    """A node's parameters from its ``ParameterSpec`` table.

    Declares them (typed, with descriptors), widens what clients send, and checks
    every change in one callback with ``validate(values) -> config``: a change
    ``validate`` refuses is answered with its reason. ``config`` is the validated
    configuration of the values at start-up; after an accepted change the
    callback given to ``on_change`` receives the new one (in the executor).

    Parameters
    ----------
    node : rclpy.node.Node
    specs : sequence of ParameterSpec
    validate : callable
        ``validate(values) -> config``, raising one of ``VALIDATION_ERRORS``.
    fixed : tuple of str
        Parameters declared elsewhere (``use_sim_time``) whose value is fixed at
        start-up: a change is refused naming them.
    """

    def __init__(self, node, specs, validate, fixed=('use_sim_time',)):
        self._node, self.specs, self._validate = node, tuple(specs), validate
        self._fixed = {name: node.get_parameter(name).value for name in fixed}
        declare_typed(node, self.specs)
        self.config = validate(self.values())
        self._apply = None
        types = {spec.name: spec.ros_type for spec in self.specs}
        node.add_pre_set_parameters_callback(
            lambda parameters: [widen(p, types[p.name]) if p.name in types else p
                                for p in parameters])
        node.add_on_set_parameters_callback(self._check)
        node.add_post_set_parameters_callback(self._changed)

    def values(self, overrides=()):
        """Every parameter's current value by name, with ``overrides`` (Parameters) applied."""
        get = self._node.get_parameter
        values = {spec.name: get(spec.name).value for spec in self.specs}
        values.update({p.name: p.value for p in overrides if p.name in values})
        return values

    def value(self, name):
        """One parameter's current value."""
        return self._node.get_parameter(name).value

    def on_change(self, apply):
        """Call ``apply(config)`` with the validated configuration after each accepted change."""
        self._apply = apply

    def _check(self, parameters):
        # Whatever a client sends is answered: refused with a reason, never raised.
        for parameter in parameters:
            if parameter.name in self._fixed and parameter.value != self._fixed[parameter.name]:
                return SetParametersResult(successful=False, reason=(
                    f'{parameter.name} is fixed at start-up (it selects the tick source): '
                    f'restart the node with -p {parameter.name}:=...'))
        try:
            self._validate(self.values(parameters))
        except VALIDATION_ERRORS as error:
            return SetParametersResult(successful=False, reason=str(error))
        return SetParametersResult(successful=True)

    def _changed(self, parameters):
        if self._apply is not None and any(p.name not in self._fixed for p in parameters):
            self._apply(self._validate(self.values()))
