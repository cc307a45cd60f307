# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Dimensional section loads from the model's coefficients.

No state. The airfoil frame follows REP 103 (x forward, y left, z up) with its
origin at the quarter chord: x points from the trailing edge to the leading edge
along the chord, z is the normal to the chord on the suction side at positive
alpha, y lies along the span. The coefficients keep the paper's conventions
(Leishman 1989: C_N normal to the chord, C_C chord force positive toward the
leading edge, C_M about c/4 positive nose-up).

=========  ==============================  =====================================
quantity   expression                      airfoil frame
=========  ==============================  =====================================
q_dyn      1/2 rho (M a)^2  [Pa]           dynamic pressure, V = M a
N          q_dyn c b C_N    [N]            force.z (normal force)
C          q_dyn c b C_C    [N]            force.x (chord force, toward the LE)
M_c/4      q_dyn c^2 b C_M  [N m]          torque.y = -M_c/4 (nose-up is about -y)
=========  ==============================  =====================================

Nose-up turns the leading edge (+x) toward +z, a rotation about -y in a
right-handed frame (y = z x x), hence the sign of torque.y.
"""

from typing import NamedTuple, Union

import numpy as np


class SectionWrench(NamedTuple):
    """Force [N] and torque [N m] on a span ``b`` of the section, airfoil frame."""

    force_x: float
    force_y: float
    force_z: float
    torque_x: float
    torque_y: float
    torque_z: float


def dynamic_pressure(density, mach, speed_of_sound) -> Union[float, np.ndarray]:
    """Dynamic pressure 1/2 rho V^2 [Pa] with V = M a (rho [kg/m^3], a [m/s])."""
    speed = mach * speed_of_sound
    return 0.5 * density * speed * speed


def section_wrench(cn, cc, cm, mach, speed_of_sound, density, chord, span) -> 'SectionWrench':
    """Dimensional normal force, chord force and quarter-chord moment on ``span``.

    Parameters
    ----------
    cn, cc, cm : float
        Normal-force, chord-force and quarter-chord moment coefficients [-].
    mach : float
        Mach number [-].
    speed_of_sound : float
        a [m/s].
    density : float
        rho [kg/m^3].
    chord, span : float
        c and b [m].

    Returns
    -------
    SectionWrench
        In the airfoil frame (see the module table).
    """
    force = dynamic_pressure(density, mach, speed_of_sound) * chord * span
    return SectionWrench(force * cc, 0.0, force * cn, 0.0, -force * chord * cm, 0.0)
