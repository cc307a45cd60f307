# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Pure models (numpy/scipy, no rclpy anywhere below this package).

The public names: ``from airfoil_ros.model import Model, simulate, ...``.
"""

from airfoil_ros.model.attached import (  # noqa: F401 (the package's public names)
    __all__, AirfoilParams, Airloads, AttachedLags, decay_rates, frequency_response, HOLDS,
    indicial_response, jones_indicial, jones_matrices, K_MAX, MACH_FLOOR, MachTable,
    matrices, Model, ModelInputError, ModelState, nondimensional_pitch_rate, ParameterError,
    simulate, STATE_NAMES, theodorsen,
)
from airfoil_ros.model.batch import BatchModel, simulate_sections  # noqa: F401
from airfoil_ros.model.kinematics import joint_inputs  # noqa: F401
