# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Incompressible verification model: Jones's approximation to the Wagner function.

Eqs. 8-10 of Leishman & Nguyen (1990), with the scan's Eq. 9 corrected
(doc/model.md): ``phi(S) = 1 - A1 exp(-b1 S) - A2 exp(-b2 S)`` with A1 = 0.165,
b1 = 0.0455, A2 = 0.335, b2 = 0.3. Its two-state companion form driven by the
three-quarter-chord angle returns exactly ``2 pi phi(S)`` for a unit step, and its
frequency response approximates Theodorsen's C(k). Pure numpy/scipy.
"""

import math
from typing import Tuple, Union

import numpy as np
from scipy.special import hankel2

JONES = (0.165, 0.0455, 0.335, 0.3)  # A1, b1, A2, b2


def jones_matrices(velocity, chord) -> Tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Companion-form state space of Jones's Wagner approximation (Eqs. 9-10).

    ``x' = A x + B alpha_34``, ``C_N = C x + D alpha_34`` with w = 2V/c:
    ``A = [[0, 1], [-b1 b2 w^2, -(b1 + b2) w]]``, ``B = [0, 1]^T``,
    ``C = 2 pi [(A1 + A2) b1 b2 w^2, (A1 b1 + A2 b2) w]``, ``D = 2 pi (1 - A1 - A2)``.
    The transfer function is ``2 pi (phi(0) + sum A_i b_i w / (p + b_i w))``
    over ``p``, the Laplace transform of the derivative of ``2 pi phi``. (The
    paper rounds A1 b1 + A2 b2 = 0.1080075 to 0.10805, and its scan misprints
    b1 b2 = 0.01365 as 0.01375.)

    Parameters
    ----------
    velocity : float
        Free-stream speed V [m/s], > 0.
    chord : float
        Chord c [m], > 0.

    Returns
    -------
    A (2, 2), B (2, 1), C (1, 2), D (1, 1) ndarrays
    """
    for name, value in (('velocity', velocity), ('chord', chord)):
        if not (math.isfinite(value) and value > 0):
            raise ValueError(f'{name} = {value} must be a finite number > 0')
    a1, b1, a2, b2 = JONES
    w = 2.0 * velocity / chord
    a = np.array([[0.0, 1.0], [-b1 * b2 * w * w, -(b1 + b2) * w]])
    b = np.array([[0.0], [1.0]])
    c = 2.0 * math.pi * np.array([[(a1 + a2) * b1 * b2 * w * w, (a1 * b1 + a2 * b2) * w]])
    d = np.array([[2.0 * math.pi * (1.0 - a1 - a2)]])
    return a, b, c, d


def jones_indicial(s) -> Union[float, np.ndarray]:
    """``2 pi phi(S)``: the indicial lift of Jones's approximation [per rad]."""
    a1, b1, a2, b2 = JONES
    s = np.asarray(s, dtype=float)
    return 2.0 * math.pi * (1.0 - a1 * np.exp(-b1 * s) - a2 * np.exp(-b2 * s))


def theodorsen(k) -> Union[complex, np.ndarray]:
    """Theodorsen's lift deficiency ``C(k) = H1(k) / (H1(k) + i H0(k))``, k > 0."""
    k = np.asarray(k, dtype=float)
    h1 = hankel2(1, k)
    return h1 / (h1 + 1j * hankel2(0, k))
