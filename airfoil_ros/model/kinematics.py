# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Rig kinematics: pitch and plunge joint positions and rates to the model's alpha and q.

No state: every quantity is a function of the joints at one instant.

============  ======  ===========================================================
quantity      unit    meaning
============  ======  ===========================================================
theta         rad     pitch joint position, nose up positive (revolute)
theta_dot     rad/s   pitch joint velocity
h             m       plunge joint position, up positive (prismatic, REP 103)
h_dot         m/s     plunge joint velocity
pitch_axis    -       pitch axis as a fraction of the chord from the leading edge
alpha_offset  rad     incidence of the chord at theta = 0
V = M a       m/s     free-stream speed
============  ======  ===========================================================

Derivation (thin airfoil, small angles, as the model's own linearisation). A
chord point at ``x`` (from the leading edge, aft positive) of an airfoil plunged
by ``h`` and pitched nose up by ``theta`` about ``x_p = pitch_axis c`` sits at
height ``z(x) = h + (x_p - x) sin(theta) ~ h + (x_p - x) theta`` and moves with

    z_dot(x) = h_dot + (x_p - x) theta_dot.

The air meets it at ``V`` from ahead plus ``-z_dot`` from above, so its local
angle of attack is ``theta + alpha_offset - z_dot(x) / V``. The model's ``alpha``
is that angle at the quarter chord and its ``q`` the nondimensional pitch rate
(Leishman & Nguyen 1990, the definitions under their Eq. 8):

    alpha = theta + alpha_offset - (h_dot + (pitch_axis - 1/4) c theta_dot) / V
    q     = theta_dot c / V

Checks: pitch about c/4 gives ``alpha = theta``, ``q = 2 i k alpha`` harmonically
(``frequency_response(..., 'pitch')``); pure plunge gives ``alpha = -h_dot / V``,
``q = 0`` (``'plunge'``); pitch about mid-chord adds ``-(1/4) c theta_dot / V`` to alpha.
"""

from typing import Tuple, Union

import numpy as np

__all__ = ['joint_inputs']

# A float or an array of them (every quantity here may be either).
FloatOrArray = Union[float, np.ndarray]


def joint_inputs(theta, theta_dot, h_dot, mach, chord, speed_of_sound,
                 pitch_axis=0.25, alpha_offset=0.0) -> Tuple[FloatOrArray, FloatOrArray]:
    """Quarter-chord angle of attack and pitch rate of a pitching and plunging airfoil.

    Parameters
    ----------
    theta : float or ndarray
        Pitch joint position [rad], nose up positive.
    theta_dot : float or ndarray
        Pitch joint velocity [rad/s].
    h_dot : float or ndarray
        Plunge joint velocity [m/s], up positive (0 without a plunge joint).
    mach : float or ndarray
        Free-stream Mach number [-], > 0.
    chord : float
        Chord c [m].
    speed_of_sound : float
        Speed of sound a [m/s].
    pitch_axis : float
        Pitch axis position [fraction of chord from the leading edge].
    alpha_offset : float
        Incidence of the chord at theta = 0 [rad].

    Returns
    -------
    alpha : float or ndarray
        Angle of attack at the quarter chord [rad].
    q : float or ndarray
        Nondimensional pitch rate theta_dot c / V [-].
    """
    speed = mach * speed_of_sound
    alpha = theta + alpha_offset - (h_dot + (pitch_axis - 0.25) * chord * theta_dot) / speed
    return alpha, theta_dot * chord / speed
