# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The airloads node's wing parameters (issue 19): ``sections`` and one array a quantity.

Rows of the node's ``parameters.PARAMETERS`` table; ``wing.WingConfig`` validates
them (an error names the entry). Empty ``sections`` is the single-section node,
unchanged. The names (sections and joints) shape the messages and the input
picks, so they are fixed at start-up: the node refuses a change
(``wing.check_layout``; rclpy cannot declare an empty array read-only).
"""

from airfoil_ros.nodes.parameter_spec import ParameterSpec
from airfoil_ros.wing import MAX_SECTIONS, SECTION_LIMITS

_UNITS = {name: (low, high, unit) for name, _, low, high, unit, _ in SECTION_LIMITS}


def _range(name):
    low, high, unit = _UNITS[name]
    return f'each in [{low:g}, {high:g}] [{unit}]'


WING_PARAMETERS = (
    ParameterSpec('sections', [], 'names of the wing sections stepped together (strip theory, '
                  f'up to {MAX_SECTIONS}; outputs named SECTION/FIELD); empty = one '
                  'section (chord, pitch_axis, span...); fixed at start-up', strings=True),
    ParameterSpec('section_chords', [], 'chord of each section; empty = chord for all '
                  f'({_range("section_chords")})', array=True),
    ParameterSpec('section_spans', [], 'span width each section stands for (its strip, for '
                  f'the wrench); empty = span for all ({_range("section_spans")})',
                  array=True),
    ParameterSpec('section_pitch_axes', [], 'joint_states: pitch axis of each section '
                  '[fraction of chord from the leading edge]; empty = pitch_axis for all '
                  f'({_range("section_pitch_axes")})', array=True),
    ParameterSpec('section_twists', [], 'incidence of each section: added to its pitch '
                  '(joint_states), the turn of its loads in the wrench; empty = 0 '
                  f'({_range("section_twists")})', array=True),
    ParameterSpec('section_positions', [], "spanwise station of each section's quarter "
                  "chord along the frame's y axis, the lever arm of the wrench; empty = 0 "
                  f'({_range("section_positions")})', array=True),
    ParameterSpec('section_pitch_joints', [], 'joint_states: the pitch joint of each '
                  'section (one name repeated: a rigid wing with twist); empty = pitch_joint '
                  'for all; fixed at start-up', strings=True),
    ParameterSpec('section_plunge_joints', [], 'joint_states: the plunge joint of each '
                  "section ('' = none); empty = plunge_joint for all; fixed at start-up",
                  strings=True),
    ParameterSpec('section_wrenches', False, 'with sections and the wrench on: also publish '
                  'section_wrenches (JointState, SECTION/force_x .. torque_z about the '
                  'frame origin)'),
)
