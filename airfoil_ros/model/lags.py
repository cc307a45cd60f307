# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Exact discretisation of first-order lags, shared by the attached and stall models.

Every state of both models is a first-order lag of a driving input ``v``,

    z' = lam (z - v),        lam < 0 [1/s],

so over a step ``h`` with ``r = lam h`` the exact solution is

    z(h) = e^r z(0) - lam int_0^h e^{lam (h - s)} v(s) ds.            (L1)

The inputs are known only at the samples; between them this module holds them
either linearly (first-order hold: the models' default) or as a cubic
(``cubic_hold_weights``). Both are exact for their hold: the error left is only
that of the hold itself, O(h^2) for the linear one, O(h^4) for the cubic.

The phi-functions of exponential integrators, ``phi_0(r) = e^r`` and

    phi_k(r) = int_0^1 e^{(1 - theta) r} theta^{k-1} / (k-1)! dtheta
             = (phi_{k-1}(r) - 1/(k-1)!) / r   = sum_j r^j / (j + k)!,     (L2)

give the moments ``int_0^h e^{lam (h - s)} s^k ds = k! h^{k+1} phi_{k+1}(r)``, so
for ``v(s) = sum_k c_k s^k`` (L1) reads

    z(h) = e^r z(0) - r sum_k k! (c_k h^k) phi_{k+1}(r).               (L3)

First-order hold (``hold_weights``): ``c_0 h^0 = v0``, ``c_1 h = v1 - v0``, so
``z1 = e^r z0 - r phi_1 v0 - r phi_2 (v1 - v0) = E z0 + P v0 + Q v1``.

Cubic hold (``cubic_hold_weights``): the Hermite cubic of the end values v0, v1
and the end slopes ``s0 = h v'(0)``, ``s1 = h v'(h)`` (rates times the step, so
every weight is dimensionless) has ``c_0 = v0``, ``c_1 h = s0``,
``c_2 h^2 = 3 (v1 - v0) - 2 s0 - s1``, ``c_3 h^3 = -2 (v1 - v0) + s0 + s1``.
With phi_1..phi_4 in (L3) and the terms collected by end value and slope:

    z1 = E z0 + W0 v0 + W1 v1 + S0 s0 + S1 s1,                          (L4)
    E  = e^r,
    W0 = -r (phi_1 - 6 phi_3 + 12 phi_4),   W1 = -r (6 phi_3 - 12 phi_4),
    S0 = -r (phi_2 - 4 phi_3 + 6 phi_4),    S1 = -r (6 phi_4 - 2 phi_3).

Checks: ``E + W0 + W1 = e^r - r phi_1 = 1`` (a constant input is an equilibrium);
``s0 = s1 = v1 - v0`` (a straight line) gives back the first-order hold; as
``r -> 0`` the increment is ``-r ((v0 + v1)/2 + (s0 - s1)/12)``, the exact
integral of a cubic (trapezoid plus its end correction); as ``r -> -inf``,
``z1 -> v1``.

Numerics: for ``|r| < 1`` phi_4 comes from its series (L2) and the lower phi's
from ``phi_{k-1} = 1/(k-1)! + r phi_k``, both without cancellation; for
``|r| >= 1`` the recurrence upward from ``expm1`` loses nothing (each step
divides by ``|r| >= 1``). Every function serves floats (the steppers) and
arrays (``simulate`` and the batch model).

Rates between samples that carry none come from ``neighbour_slopes``: the slopes
at both ends of each interval of the cubic through the four samples around it
(two at the first and last interval), exact for a cubic input, so the cubic hold
keeps its fourth order on samples alone.
"""

import math
from typing import Tuple

import numpy as np
from scipy.signal import lfilter

__all__ = ['cubic_hold_weights', 'cubic_hold_weights_array', 'filter_lag', 'forced_lag',
           'hold_weights',
           'hold_weights_array', 'linear_recurrence', 'neighbour_slopes', 'phi_functions']

# Below this |lam h| the first-order-hold weight uses its Taylor series.
_SERIES_LIMIT = 1e-2
# Below this |lam h| phi_4 uses its series (L2), 17 terms: the first left out,
# 1/21!, is 1e-18 of phi_4 = 1/24 at |r| = 1.
_PHI_SERIES_LIMIT = 1.0
_PHI_SERIES_TERMS = 17
# linear_recurrence: the smallest running product a block may reach is e^-_PRODUCT_LOG
# (b / P stays far from overflow); decays below _DECAY_FLOOR count as it, so a block
# holds at least 600 / 75 = 8 samples.
_PRODUCT_LOG = 600.0
_DECAY_FLOOR = math.exp(-75.0)


def _ramp_weight_series(r):
    # (e^r - 1 - r) / r = r/2 + r^2/6 + r^3/24 + ...; truncation error < 1e-16 relative
    # for |r| < 1e-2. Arithmetic only: serves floats and arrays.
    return r * (1 / 2 + r * (1 / 6 + r * (1 / 24 + r * (1 / 120 + r * (1 / 720 + r / 5040)))))


def hold_weights(rate: float, h: float) -> Tuple[float, float, float]:
    """First-order-hold weights ``(E, P, Q)`` of ``z' = rate (z - v)`` over a step h.

    Exact solution for v linear from v0 to v1 across the step, with r = rate h:
    ``z1 = e^r z0 + (1 - e^r) v0 - (v1 - v0) (e^r - 1 - r)/r``
    ``   = E z0 + P v0 + Q v1`` with ``E = e^r``, ``Q = -(e^r - 1 - r)/r``, ``P = 1 - E - Q``.
    One transcendental: ``P = -Q - expm1(r)``; for |r| < 1e-2 Q from its series and
    ``expm1(r) = r (1 - Q)``, ``E = 1 + expm1(r)``; up to |r| = 1 ``expm1`` and
    ``E = 1 + expm1(r)``; beyond, ``E = exp(r)`` and ``expm1(r) = E - 1`` (no
    cancellation there, and E keeps its relative precision).

    Parameters
    ----------
    rate : float
        The lag's eigenvalue lam [1/s], < 0.
    h : float
        Step [s], > 0.

    Returns
    -------
    (E, P, Q) : tuple of float
        Weights of z0, v0 and v1.

    Examples
    --------
    >>> decay, hold, ramp = hold_weights(-100.0, 0.01)
    >>> round(decay, 6), round(decay + hold + ramp, 12)
    (0.367879, 1.0)
    """
    r = rate * h
    if abs(r) < _SERIES_LIMIT:
        ramp = _ramp_weight_series(r)
        expm1_r = r * (1.0 + ramp)
        decay = 1.0 + expm1_r
    elif abs(r) < 1.0:
        expm1_r = math.expm1(r)
        decay = 1.0 + expm1_r
        ramp = (expm1_r - r) / r
    else:
        decay = math.exp(r)
        expm1_r = decay - 1.0
        ramp = (expm1_r - r) / r
    return decay, ramp - expm1_r, -ramp


def hold_weights_array(rates, h):
    """Vectorized ``hold_weights`` for arrays of rates [1/s] and steps [s].

    The same formulas element by element, so the weights equal the stepper's to
    rounding (numpy's exp and expm1 against math's); an array whose every |r| falls
    in one of the three ranges takes its branch without masks (a lag's column in
    ``simulate``).

    Returns
    -------
    (E, P, Q) : tuple of ndarray
    """
    r = rates * h
    if not r.size:
        return r, r.copy(), r.copy()
    lowest, highest = r.min(), r.max()
    if highest <= -1.0 or lowest >= 1.0:                  # every |r| >= 1
        decay = np.exp(r)
        expm1_r = decay - 1.0
        ramp = (expm1_r - r) / r
    elif -1.0 < lowest and highest < 1.0 and (highest <= -_SERIES_LIMIT
                                              or lowest >= _SERIES_LIMIT):
        expm1_r = np.expm1(r)                             # every |r| in [1e-2, 1)
        decay = 1.0 + expm1_r
        ramp = (expm1_r - r) / r
    elif -_SERIES_LIMIT < lowest and highest < _SERIES_LIMIT:   # every |r| < 1e-2
        ramp = _ramp_weight_series(r)
        expm1_r = r * (1.0 + ramp)
        decay = 1.0 + expm1_r
    else:                               # each branch where it applies
        magnitude = np.abs(r)
        small = magnitude < _SERIES_LIMIT
        some_small = small.any()
        r_safe = np.where(small, 1.0, r) if some_small else r
        expm1_r = np.expm1(r_safe)
        some_large = lowest <= -1.0 or highest >= 1.0
        if some_large:
            large = magnitude >= 1.0
            exp_r = np.exp(r)
            expm1_r = np.where(large, exp_r - 1.0, expm1_r)
        ramp = (expm1_r - r_safe) / r_safe
        if some_small:
            r_small = r[small]
            ramp[small] = ramp_small = _ramp_weight_series(r_small)
            expm1_r[small] = r_small * (1.0 + ramp_small)
        decay = 1.0 + expm1_r
        if some_large:
            decay = np.where(large, exp_r, decay)
    return decay, ramp - expm1_r, -ramp


def _phi_series(r):
    # (L2) for |r| < 1: phi_4 by Horner, then phi_{k-1} = 1/(k-1)! + r phi_k.
    phi4 = 0.0
    for j in range(_PHI_SERIES_TERMS - 1, -1, -1):
        phi4 = phi4 * r + 1.0 / math.factorial(j + 4)
    phi3 = 1.0 / 6.0 + r * phi4
    phi2 = 0.5 + r * phi3
    return 1.0 + r * phi2, phi2, phi3, phi4


def _phi_recurrence(r, expm1_r):
    # (L2) upward from phi_1 = expm1(r) / r, for |r| >= 1.
    phi1 = expm1_r / r
    phi2 = (phi1 - 1.0) / r
    phi3 = (phi2 - 0.5) / r
    return phi1, phi2, phi3, (phi3 - 1.0 / 6.0) / r


def phi_functions(r):
    """phi_1..phi_4 of (L2) at ``r`` (float or ndarray), each accurate to rounding.

    Examples
    --------
    >>> [round(value, 12) for value in phi_functions(0.0)]
    [1.0, 0.5, 0.166666666667, 0.041666666667]
    >>> abs(phi_functions(-2.0)[0] - (math.exp(-2.0) - 1.0) / -2.0) < 1e-16
    True
    """
    if isinstance(r, float):
        if abs(r) < _PHI_SERIES_LIMIT:
            return _phi_series(r)
        return _phi_recurrence(r, math.expm1(r))
    r = np.asarray(r, dtype=float)
    small = np.abs(r) < _PHI_SERIES_LIMIT
    r_safe = np.where(small, 1.0, r)
    return tuple(np.where(small, series, recurrence) for series, recurrence in
                 zip(_phi_series(np.where(small, r, 0.0)),
                     _phi_recurrence(r_safe, np.expm1(r_safe))))


def _cubic_weights(r, decay, phi):
    # (L4) from phi_1..phi_4; arithmetic only (floats or arrays).
    phi1, phi2, phi3, phi4 = phi
    return (decay,
            -r * (phi1 - 6.0 * phi3 + 12.0 * phi4), -r * (6.0 * phi3 - 12.0 * phi4),
            -r * (phi2 - 4.0 * phi3 + 6.0 * phi4), -r * (6.0 * phi4 - 2.0 * phi3))


def cubic_hold_weights(rate: float, h: float) -> Tuple[float, float, float, float, float]:
    """Cubic-hold weights ``(E, W0, W1, S0, S1)`` of ``z' = rate (z - v)`` over a step h.

    ``z1 = E z0 + W0 v0 + W1 v1 + S0 s0 + S1 s1`` (L4) is exact when v is the
    cubic with end values v0, v1 and end slopes ``s0 = h v'(0)``, ``s1 = h v'(h)``.

    Parameters
    ----------
    rate : float
        The lag's eigenvalue lam [1/s], < 0.
    h : float
        Step [s], > 0.

    Returns
    -------
    (E, W0, W1, S0, S1) : tuple of float

    Examples
    --------
    A straight line (both slopes ``v1 - v0``) gets the first-order hold's answer:

    >>> e, w0, w1, s0, s1 = cubic_hold_weights(-300.0, 0.002)
    >>> cubic = e * 0.1 + w0 * 1.0 + w1 * 2.0 + (s0 + s1) * (2.0 - 1.0)
    >>> decay, hold, ramp = hold_weights(-300.0, 0.002)
    >>> abs(cubic - (decay * 0.1 + hold * 1.0 + ramp * 2.0)) < 1e-15
    True
    """
    r = rate * h
    return _cubic_weights(r, math.exp(r), phi_functions(r))


def cubic_hold_weights_array(rates, h):
    """Vectorized ``cubic_hold_weights`` for arrays of rates [1/s] and steps [s].

    Returns
    -------
    (E, W0, W1, S0, S1) : tuple of ndarray
    """
    r = np.asarray(rates * h, dtype=float)
    return _cubic_weights(r, np.exp(r), phi_functions(r))


def filter_lag(weights, drive, z0):
    """Run a lag with constant first-order-hold weights over samples; return z[1:].

    ``z[n] = E z[n-1] + P v[n-1] + Q v[n]`` is the IIR filter ``b = [Q, P]``,
    ``a = [1, -E]`` on ``v[1:]``, with initial condition ``P v[0] + E z[0]``.

    Parameters
    ----------
    weights : (E, P, Q)
        From ``hold_weights``.
    drive : (n + 1,) ndarray
        The input v at the previous sample and the n new ones.
    z0 : float
        The lag at the previous sample.
    """
    decay, hold, ramp = weights
    zi = np.array([hold * drive[0] + decay * z0])
    out, _ = lfilter([ramp, hold], [1.0, -decay], drive[1:], zi=zi)
    return out


def forced_lag(decay, forcing, z0):
    """Solve ``z[n] = decay[n] z[n-1] + forcing[n]`` from z0 along axis 0; return z[1:].

    A scalar ``decay`` (constant weights) runs as an IIR filter, an array one as
    ``linear_recurrence``.
    """
    if np.ndim(decay) == 0:
        out, _ = lfilter([1.0], [1.0, -decay], forcing, zi=np.array([decay * z0]))
        return out
    return linear_recurrence(decay, forcing, z0)


def linear_recurrence(a, b, z0, block=None):
    """Solve ``z[n+1] = a[n] z[n] + b[n]`` for n = 0..N-1 along axis 0; return z[1:].

    The decays ``a`` lie in (0, 1]. In blocks of samples, with the running product
    ``P_j = a_0 ... a_j`` of a block and its start state c,
    ``z_{j+1} = P_j (c + sum_{k <= j} b_k / P_k)``: one cumulative product and one
    cumulative sum a block (numpy's, in C), then a short sweep in floats carries each
    block's end state into the next. The blocks are as long as ``block`` (all N when
    None), and short enough that P stays above e^-600 (so b / P cannot overflow):
    decays below e^-75 count as e^-75, which changes z by less than 1e-32 of its
    previous value. Same values as the plain loop up to rounding: the rounding of the
    sums grows as the plain loop's does, ``eps max|z| / (1 - a)``.

    Examples
    --------
    >>> linear_recurrence(np.full(3, 0.5), np.ones(3), 0.0).tolist()
    [1.0, 1.5, 1.75]
    """
    n = a.shape[0]
    tail = b.shape[1:]
    out = np.empty((n,) + tail)
    if not out.size:
        return out
    smallest = float(a.min())
    if smallest < _DECAY_FLOOR:
        a, smallest = np.maximum(a, _DECAY_FLOOR), _DECAY_FLOOR
    length = n if smallest >= 1.0 else max(int(_PRODUCT_LOG / -math.log(smallest)), 1)
    length = min(length, n, block or n)
    whole = n // length
    groups = [(0, whole, length)] + ([(whole * length, 1, n - whole * length)]
                                     if whole * length < n else [])
    blocks = []
    for first, count, size in groups:
        span, shape = slice(first, first + count * size), (count, size) + tail
        product = np.cumprod(a[span].reshape(shape), axis=1)
        total = np.divide(b[span].reshape(shape), product)
        np.cumsum(total, axis=1, out=total)
        blocks.append((span, shape, product, total))
    # The start state of every block, lane by lane: c' = P_end (c + S_end).
    ends = [np.concatenate([x[:, -1].reshape(x.shape[0], -1) for x in parts]).T.tolist()
            for parts in zip(*((product, total) for _, _, product, total in blocks))]
    starts = []
    for products, totals, carry in zip(*ends, np.broadcast_to(z0, tail).ravel().tolist()):
        lane = []
        for product_end, total_end in zip(products, totals):
            lane.append(carry)
            carry = product_end * (carry + total_end)
        starts.append(lane)
    starts = np.array(starts).T.reshape((-1,) + tail)
    first_block = 0
    for span, shape, product, total in blocks:
        total += starts[first_block:first_block + shape[0], None]
        np.multiply(product, total, out=out[span].reshape(shape))
        first_block += shape[0]
    return out


def neighbour_slopes(t, v):
    """Slopes ``(s0, s1)`` (rate x step) at both ends of each interval, from samples.

    Interval i (``t[i]`` to ``t[i+1]``) takes the slopes of the cubic through
    ``t[i-1] .. t[i+2]`` (the first and last interval: the first and last four
    samples; with three samples, the parabola; with two, the chord), so a cubic
    input gets its own slopes back and the cubic hold stays fourth order. The
    derivative of the Lagrange cubic at a node ``x_j`` is ``sum_k v_k l_k'(x_j)``
    with ``l_k'(x_j) = (w_k / w_j) / (x_j - x_k)`` (k != j) and
    ``l_j'(x_j) = -sum_{k != j} l_k'(x_j)``, ``w_k = 1 / prod_{m != k} (x_k - x_m)``
    (barycentric form; any spacing).

    Parameters
    ----------
    t : (n,) ndarray
        Strictly increasing sample times [s], n >= 2.
    v : (n,) ndarray
        Samples.

    Returns
    -------
    s0, s1 : (n - 1,) ndarrays
        ``h_i v'(t_i)`` and ``h_i v'(t_{i+1})`` with ``h_i = t[i+1] - t[i]``.

    Examples
    --------
    >>> t = np.array([0.0, 0.1, 0.3, 0.4, 0.7])
    >>> s0, s1 = neighbour_slopes(t, t ** 3)
    >>> bool(np.allclose(s0, np.diff(t) * 3 * t[:-1] ** 2, rtol=1e-12, atol=1e-15))
    True
    """
    n = t.size
    width = min(n, 4)
    # First node of each interval's stencil: i - 1, clipped so the stencil fits.
    first = np.clip(np.arange(n - 1) - 1, 0, n - width)
    x = [t[first + k] for k in range(width)]                 # (n - 1,) each
    values = [v[first + k] for k in range(width)]
    # w_k prod_{m != k} (x_k - x_m) = 1; only ratios w_k / w_j enter, so keep the products
    products = []
    for k in range(width):
        product = np.ones(n - 1)
        for m in range(width):
            if m != k:
                product = product * (x[k] - x[m])
        products.append(product)
    h = t[1:] - t[:-1]
    local = np.arange(n - 1) - first                         # stencil index of t[i]
    slopes = []
    for end in (0, 1):
        # p'(x_j) = sum_{k != j} (w_k / w_j) (v_k - v_j) / (x_j - x_k), j = node of t[i + end]
        j = local + end
        derivative = np.zeros(n - 1)
        for node in range(width):
            at = j == node
            if not at.any():
                continue
            total = np.zeros(np.count_nonzero(at))
            for k in range(width):
                if k != node:
                    total += (products[node][at] / products[k][at]
                              * (values[k][at] - values[node][at])
                              / (x[node][at] - x[k][at]))
            derivative[at] = total
        slopes.append(h * derivative)
    return slopes[0], slopes[1]
