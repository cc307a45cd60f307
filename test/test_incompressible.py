# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Jones's approximation to the Wagner function (Eqs. 8-10) against closed forms."""

import math

from airfoil_ros.model import jones_indicial, jones_matrices, theodorsen
import numpy as np
import pytest
from scipy import signal

CASES = ((30.0, 0.3), (100.0, 1.0))


@pytest.mark.parametrize('velocity, chord', CASES, ids=('V30-c0.3', 'V100-c1'))
def test_unit_step_from_rest_is_exactly_two_pi_phi(velocity, chord):
    a, b, c, d = jones_matrices(velocity, chord)
    s = np.linspace(0.0, 60.0, 601)
    t = s * chord / (2 * velocity)
    _, response = signal.step(signal.StateSpace(a, b, c, d), T=t)
    np.testing.assert_allclose(response, jones_indicial(s), rtol=1e-10, atol=0)
    assert response[0] == pytest.approx(math.pi, rel=1e-14)           # phi(0) = 0.5
    assert jones_indicial(np.inf) == pytest.approx(2 * math.pi, rel=1e-15)


def test_eq9_entries_with_the_scan_corrected():
    a, _, c, d = jones_matrices(1.0, 2.0)                             # w = 2V/c = 1
    assert a[1, 0] == pytest.approx(-0.01365, rel=1e-12)              # not -0.01375
    assert a[1, 1] == pytest.approx(-0.3455, rel=1e-12)
    np.testing.assert_allclose(c / (2 * math.pi), [[0.006825, 0.1080075]], rtol=1e-12)
    assert d[0, 0] == pytest.approx(math.pi, rel=1e-15)


def test_frequency_response_is_within_a_few_percent_of_theodorsen():
    velocity, chord = 50.0, 0.5
    a, b, c, d = jones_matrices(velocity, chord)
    k = np.array([0.01, 0.02, 0.05, 0.1, 0.2, 0.3, 0.5, 1.0, 2.0])
    _, response = signal.freqresp(signal.StateSpace(a, b, c, d), w=k * 2 * velocity / chord)
    exact = theodorsen(k)
    error = np.abs(response / (2 * math.pi) - exact) / np.abs(exact)
    assert np.max(error) < 0.03
    assert abs(theodorsen(1e-6) - 1) < 1e-4 and abs(theodorsen(1e3) - 0.5) < 1e-3


@pytest.mark.parametrize('velocity, chord, name', ((0.0, 1.0, 'velocity'),
                                                   (1.0, -1.0, 'chord'),
                                                   (math.nan, 1.0, 'velocity')))
def test_bad_dimensions_are_rejected(velocity, chord, name):
    with pytest.raises(ValueError, match=rf'{name} = .* must be a finite number > 0'):
        jones_matrices(velocity, chord)
