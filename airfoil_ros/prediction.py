# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Linear prediction of uniformly stamped samples past the newest one.

When a tick needs the inputs at an instant no received sample covers yet, the
cubic Hermite of the last interval can continue past it, but its error grows
as tau^4 in the position and tau^3 in the rate, tau the distance past the
newest sample, and it multiplies the samples' noise by ~(tau / h)^3 (h: the
sample interval). A rig's motion is smooth and mostly periodic. A linear
predictor (an autoregressive model with intercept),

    x_k = c + sum_{i=1}^{p} a_i x_{k-i},                                 (P1)

fitted by least squares over the last ``WINDOW`` samples, continues any sum of
n sinusoids plus a constant exactly when p >= 2n + 1 (each sinusoid of
frequency w is a root pair exp(+-i w h) of the characteristic polynomial, the
constant the intercept), a ramp or a polynomial of degree < p exactly, and
averages the noise over the window. One set of coefficients a_i serves every
channel of a sample (positions and their rates have the same frequencies);
each channel has its own intercept c and is scaled by its own spread.

The prediction from the newest sample n, j steps ahead, is (P1) iterated:
``x_{n+j} = P_j . (x_{n-p+1}, ..., x_n) + g_j c``, with the rows P_j and
factors g_j computed once per fit from (P1)'s impulse response (P2).

Coefficients are fitted at *anchors*, every ``REFIT`` samples of the ring, on
the ``WINDOW`` samples ending ``steps`` before the anchor, and tested on the
``steps`` samples after those (out of sample): they predict those from the
window's end, and so does the cubic Hermite (``inputs.hermite``) of the
window's last interval; the prediction is used only where it did better (in the
squared errors of the positions, each relative to its spread). A sample's
prediction uses the newest anchor at or before it, so which coefficients predict
from a given sample is a function of the samples alone, not of when a tick
asked (a replay asks differently and gets the same).

No prediction (the caller's cubic continues instead) while fewer than
``WINDOW + steps + ORDER`` samples were received since the ring started, where
the stamps are not uniform to ``SPACING_TOLERANCE``, where a value is NaN (no
rates), or past ``MAX_STEPS`` sample intervals.
"""

import math

import numpy as np
from numpy.lib.stride_tricks import sliding_window_view

ORDER = 8              # p of (P1): exact for a constant plus up to 3 harmonics
WINDOW = 128           # samples (P1) is fitted on
REFIT = 32             # samples between anchors
MAX_STEPS = 128        # sample intervals a prediction reaches
SPACING_TOLERANCE = 0.01    # of the interval: stamps farther from the grid are not uniform
CONSTANT_SPREAD = 1e-12     # a channel whose spread is below this (relative) is held


class LinearPrediction:
    """Coefficients of (P1) fitted at one anchor, and the rows predicting ``steps`` ahead.

    Parameters
    ----------
    window : ndarray, shape (WINDOW + steps, channels)
        The samples ending at the anchor, oldest first: the fit's window, then
        the test's ``steps`` samples.
    steps : int
        Sample intervals to predict (1 .. MAX_STEPS).
    positions : sequence of (int, int, int or None, float)
        (position, rate, factor, scale): channels of a position and of its rate,
        the rate [position per s] being ``value[rate] * value[factor] * scale``
        (factor None: 1). The test compares the prediction with the cubic
        Hermite on the positions.
    interval_s : float
        The sample interval h [s].
    """

    def __init__(self, window, steps, positions, interval_s):
        fit, test = window[:WINDOW], window[WINDOW:]
        self.steps = steps
        self.mean = fit.mean(axis=0)
        spread = fit.std(axis=0)
        self.varying = spread > CONSTANT_SPREAD * (np.abs(self.mean) + 1.0)
        self.scale = np.where(self.varying, spread, 1.0)
        scaled = (fit - self.mean) / self.scale
        self.lags, self.intercepts = self._fit(scaled[:, self.varying])
        self.rows, gains = self._prediction_rows(self.lags, steps)
        # In the samples' own units: x_{n+j} = P_j . (x_{n-p+1} .. x_n) + offset_j, with
        # offset_j = (1 - sum_i P_ji) mean + g_j c scale (the scaling undone); a
        # channel constant over the window keeps its newest value (``held``).
        intercepts = np.zeros(len(self.mean))
        intercepts[self.varying] = self.intercepts
        self.offsets = (np.outer(1.0 - self.rows.sum(axis=1), self.mean)
                        + np.outer(gains, intercepts * self.scale))
        self.held = np.flatnonzero(~self.varying)
        self.better = self._test(fit, test, positions, interval_s)

    @staticmethod
    def _fit(scaled):
        """Least-squares a_i (oldest lag first) and each channel's c of (P1).

        The intercepts are eliminated in closed form (Frisch-Waugh): with each
        channel's rows centred on their means (lags and target), the a_i solve
        the least squares of the channels together, and c = mean(x_k) - a .
        mean(lags) for each.
        """
        count, channels = scaled.shape
        if channels == 0:
            return np.zeros(ORDER), np.zeros(0)
        # Rows k = ORDER .. count - 1 of every channel: [x_{k-p} .. x_{k-1}] -> x_k
        lagged = sliding_window_view(scaled, ORDER + 1, axis=0)   # (rows, channels, p + 1)
        means = lagged.mean(axis=0)                                 # (channels, p + 1)
        centred = (lagged - means).reshape(-1, ORDER + 1)
        lags = np.linalg.lstsq(centred[:, :ORDER], centred[:, ORDER], rcond=None)[0]
        return lags, means[:, ORDER] - means[:, :ORDER] @ lags

    @staticmethod
    def _prediction_rows(lags, steps):
        """(P2): rows P_j over the last p samples and intercept factors g_j, j = 1..steps.

        The state (x_{n-p+1} .. x_n, 1) maps to x_{n+j} = P_j . state + g_j c:
        appending each prediction to the state, row p + j - 1 of ``history`` is
        a . (rows j - 1 .. j + p - 2) + (0, .., 0, 1), P_1 = a and g_1 = 1.
        """
        history = np.zeros((ORDER + steps, ORDER + 1))
        history[:ORDER, :ORDER] = np.eye(ORDER)     # x_{n-p+1} .. x_n themselves
        for j in range(steps):
            history[ORDER + j] = lags @ history[j:j + ORDER]
            history[ORDER + j, ORDER] += 1.0
        return history[ORDER:, :ORDER].copy(), history[ORDER:, ORDER].copy()

    def predict(self, last):
        """Return the samples 1 .. steps past the newest, shape (steps, channels).

        ``last``: the newest ORDER samples, oldest first, shape (ORDER, channels).
        A channel held constant over the fit's window keeps its newest value.
        """
        out = self.rows @ last + self.offsets
        if self.held.size:
            out[:, self.held] = last[-1, self.held]
        return out

    def _test(self, fit, test, positions, interval_s):
        """Whether (P1) predicted ``test`` from the end of ``fit`` better than the cubic.

        Better: a smaller sum of squared errors over the positions, each relative
        to its spread over the fit's window.
        """
        position = [channel for channel, _, _, _ in positions]
        ends = fit[-2:].tolist()
        rates = np.array([[row[rate] * (1.0 if factor is None else row[factor]) * scale
                           * interval_s for _, rate, factor, scale in positions]
                          for row in ends])                    # h d at the last two samples
        ends = fit[-2:, position]
        s = np.arange(2.0, self.steps + 2.0)[:, None]   # the cubic of the last interval, s > 1
        s2, s3 = s * s, s * s * s
        cubic = ((2.0 * s3 - 3.0 * s2 + 1.0) * ends[0] + (s3 - 2.0 * s2 + s) * rates[0]
                 + (3.0 * s2 - 2.0 * s3) * ends[1] + (s3 - s2) * rates[1])
        truth, spread = test[:, position], self.scale[position]
        predicted = self.predict(fit[-ORDER:])[:, position]
        return bool(np.sum(((predicted - truth) / spread) ** 2)
                    <= np.sum(((cubic - truth) / spread) ** 2))


class Predictor:
    """Linear predictions of a sample ring, fitted at anchors and memoised.

    Parameters
    ----------
    positions : sequence of (int, int, int or None, float)
        The (position, rate, factor, scale) channels of a sample (see
        ``LinearPrediction``).
    """

    def __init__(self, positions):
        self.positions = tuple(positions)
        self._fit_key = None
        self._fit = None
        self.fits = 0               # anchors fitted
        self.rejected = 0           # of them, worse than the cubic or not uniform

    def samples_past(self, samples, newest, limit_ns):
        """Return (interval [ns], predicted samples) past ``newest`` out to ``limit_ns``.

        ``predicted`` is an array (steps + 1, channels) whose row 0 is the newest
        sample itself, row j the prediction j intervals past it; None where no
        prediction applies (see the module's docstring).

        Parameters
        ----------
        samples : inputs.SampleBuffer
        newest : int
            The index of the newest sample a tick has received.
        limit_ns : int
            How far past it the predictions must reach [ns].
        """
        stamps, start = samples.stamps, samples.start
        if newest - start < 1:
            return None
        interval_ns = stamps[newest] - stamps[newest - 1]
        if interval_ns <= 0:
            return None
        steps = max(1, math.ceil(limit_ns / interval_ns))
        if steps > MAX_STEPS:
            return None
        absolute = samples.dropped + newest
        anchor = absolute - absolute % REFIT - samples.dropped
        first = anchor - (WINDOW + steps) + 1
        if first - ORDER < start:
            return None
        key = (samples.generation, anchor + samples.dropped, steps)
        if key != self._fit_key:
            self._fit_key, self._fit = key, self._fitted(samples, first, anchor, steps)
        fit = self._fit
        if fit is None or not fit.on_grid(samples, newest):
            return None
        values = samples.values
        last = np.array(values[newest - ORDER + 1:newest + 1], dtype=float)
        return fit.interval_ns, [values[newest], *fit.prediction.predict(last).tolist()]

    def _fitted(self, samples, first, anchor, steps):
        """Return the ``_Fit`` at ``anchor``, or None where the prediction does not apply."""
        self.fits += 1
        stamps = samples.stamps
        interval_ns = (stamps[anchor] - stamps[first - ORDER]) / (anchor - first + ORDER)
        window = np.array(samples.values[first:anchor + 1], dtype=float)
        if not (_uniform(stamps, first - ORDER, anchor, interval_ns)
                and np.isfinite(window).all()):
            self.rejected += 1
            return None
        prediction = LinearPrediction(window, steps, self.positions, interval_ns * 1e-9)
        if not prediction.better:
            self.rejected += 1
            return None
        return _Fit(prediction, interval_ns, anchor + samples.dropped, stamps[anchor])


class _Fit:
    """A prediction fitted at an anchor, and how far past it the stamps stay on its grid.

    Indices are absolute (counted since the ring started: ``SampleBuffer.dropped``
    plus the list index), so that a fit outlives the ring's compaction.
    """

    def __init__(self, prediction, interval_ns, anchor, origin_ns):
        self.prediction, self.interval_ns = prediction, interval_ns
        self.anchor, self.origin_ns = anchor, origin_ns     # absolute index, its stamp
        self.checked = anchor       # stamps up to here are on the grid
        self.off_grid = None        # the first that is not

    def on_grid(self, samples, newest):
        """Whether the stamps from the anchor to ``newest`` (list index) lie on the grid.

        Each stamp is checked once.
        """
        dropped, stamps = samples.dropped, samples.stamps
        newest += dropped
        if self.off_grid is not None and newest >= self.off_grid:
            return False
        origin, interval, tolerance = self.origin_ns, self.interval_ns, SPACING_TOLERANCE
        for index in range(self.checked + 1, newest + 1):
            if abs(stamps[index - dropped] - origin - (index - self.anchor) * interval) > (
                    tolerance * interval):
                self.off_grid = index
                return False
            self.checked = index
        return True


def _uniform(stamps, first, last, interval_ns):
    """Whether ``stamps[first..last]`` lie on a grid of ``interval_ns`` (to the tolerance)."""
    if last <= first:
        return True
    grid = np.array(stamps[first:last + 1], dtype=np.int64) - stamps[first]    # exact
    offsets = grid - interval_ns * np.arange(last - first + 1)
    return bool(np.max(np.abs(offsets)) <= SPACING_TOLERANCE * interval_ns)
