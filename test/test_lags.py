# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""``lags.py``'s vectorized kernels against their plain definitions.

``linear_recurrence`` against the sample-by-sample loop it replaces, over decays from
nearly 1 to below its floor; ``hold_weights_array`` against ``hold_weights`` element by
element in each of its branches (the steppers use the scalar one, ``simulate`` the array
one, and the two must agree).
"""

import math

from airfoil_ros.model.lags import hold_weights, hold_weights_array, linear_recurrence
import numpy as np
import pytest


def plain_recurrence(a, b, z0):
    """``z[n+1] = a[n] z[n] + b[n]`` one sample at a time; return z[1:]."""
    z = np.empty(b.shape)
    carry = np.array(z0, dtype=float)
    for n in range(a.shape[0]):
        carry = a[n] * carry + b[n]
        z[n] = carry
    return z


# |lam h| per sample: a slow lag, the attached lags at 10 kHz, at 1 kHz, stiff lags
# (blocks of a few samples), and decays below the floor e^-75 (counted as it).
DECAY_SCALES = {'1e-6': 1e-6, '1e-3': 1e-3, '0.05': 0.05, '0.5': 0.5, '5': 5.0,
                '80': 80.0, '800': 800.0}


@pytest.mark.parametrize('scale', DECAY_SCALES.values(), ids=DECAY_SCALES.keys())
@pytest.mark.parametrize('n', (1, 2, 9, 1000, 5000), ids=lambda n: f'n={n}')
@pytest.mark.parametrize('block', (None, 16), ids=('one block', 'blocks of 16'))
def test_linear_recurrence_is_the_plain_loop(scale, n, block):
    rng = np.random.default_rng(n)
    a = np.exp(-rng.random((n, 3)) * scale)
    # a lag's forcing (1 - a) v of a wandering input v
    b = (1.0 - a) * (1.0 + 0.01 * np.cumsum(rng.normal(size=(n, 3)), axis=0))
    z0 = rng.normal(size=3)
    expected = plain_recurrence(a, b, z0)
    np.testing.assert_allclose(linear_recurrence(a, b, z0, block), expected,
                               rtol=1e-13, atol=1e-15)
    # one lane (a 1-D array and a float start) is the same lane
    np.testing.assert_allclose(linear_recurrence(a[:, 1].copy(), b[:, 1].copy(),
                                                 float(z0[1]), block),
                               expected[:, 1], rtol=1e-13, atol=1e-15)


def test_linear_recurrence_of_nothing_is_empty():
    assert linear_recurrence(np.empty(0), np.empty(0), 1.0).shape == (0,)
    assert linear_recurrence(np.empty((0, 8)), np.empty((0, 8)), np.zeros(8)).shape == (0, 8)


# r = lam h across the three branches of the weights: the series (|r| < 1e-2), expm1
# (1e-2 <= |r| < 1) and exp (|r| >= 1), each alone and mixed in one array.
R_RANGES = {'series': (-8.0, -2.01), 'expm1': (-1.99, -0.01), 'exp': (0.01, 3.0),
            'all three': (-8.0, 3.0)}


@pytest.mark.parametrize('exponents', R_RANGES.values(), ids=R_RANGES.keys())
def test_hold_weights_array_equals_the_scalar_weights(exponents):
    r = -np.logspace(*exponents, 401)
    weights = hold_weights_array(r / 1e-3, 1e-3 + 0.0 * r)
    scalar = np.array([hold_weights(float(x) / 1e-3, 1e-3) for x in r]).T
    # the same formulas: equal but for numpy's exp, expm1 against math's (an ulp at most)
    for array, expected in zip(weights, scalar):
        np.testing.assert_allclose(array, expected, rtol=1e-15, atol=0.0)


@pytest.mark.parametrize('exponents', R_RANGES.values(), ids=R_RANGES.keys())
def test_hold_weights_are_the_closed_form(exponents):
    for r in -np.logspace(*exponents, 41):
        decay, hold, ramp = hold_weights(float(r), 1.0)
        assert decay == pytest.approx(math.exp(r), rel=4e-16, abs=0.0)
        if r > -2.0:        # where e^r - 1 - r cancels: against its series, summed exactly
            series = math.fsum(r ** k / math.factorial(k + 1) for k in range(1, 60))
            assert -ramp == pytest.approx(series, rel=1e-13, abs=0.0)
        assert decay + hold + ramp == pytest.approx(1.0, abs=2e-16)
