# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Figures of the model layer: accuracy of the holds, cost of the batch step.

``python -m airfoil_ros.model.benchmarks`` prints both tables (about 30 s here):

- ``hold_errors``: ``simulate`` with the first-order and the cubic hold against
  ``solve_ivp`` (DOP853, rtol 1e-13) of the eight lags, for the demo's motion
  (pitch about c/4 at M = 0.4, k = 0.075, 5 deg mean and amplitude plus a 0.5 deg
  third harmonic) at several sample rates; errors in % of each load's amplitude.
- ``batch_step_times``: one ``BatchModel.step`` of N sections against N
  ``Model.step`` calls (least CPU time of repeated runs, microseconds).
"""

import math
import time
from typing import Dict, List, Sequence, Tuple

from airfoil_ros.model.attached import AirfoilParams, matrices, Model, simulate
from airfoil_ros.model.batch import BatchModel
import numpy as np
from scipy.integrate import solve_ivp

__all__ = ['batch_step_times', 'demo_pitch', 'hold_errors', 'pitch_reference']

# The demo's motion (config/demo_motion.yaml): M, k, mean, amplitude, 3rd harmonic [rad].
DEMO_MACH, DEMO_K = 0.4, 0.075
DEMO_MEAN, DEMO_AMPLITUDE, DEMO_THIRD = 0.0873, 0.0873, 0.0087
# v = S u: the driving input of each lag from u = (alpha, q), as in attached.py.
_INPUT_MAP = np.array([[1.0, 0.5], [1.0, 0.5], [1.0, 0.0], [0.0, 1.0],
                       [1.0, 0.0], [1.0, 0.0], [0.0, 1.0], [0.0, 1.0]])


def demo_omega(params: AirfoilParams) -> float:
    """Angular frequency [rad/s] of the demo's motion."""
    return 2.0 * DEMO_K * DEMO_MACH * params.speed_of_sound / params.chord


def demo_pitch(params: AirfoilParams, t) -> Tuple[np.ndarray, ...]:
    """Return (alpha, q, alpha_dot, q_dot) of the demo's pitch about c/4 at times t [s]."""
    omega = demo_omega(params)
    wt = omega * np.asarray(t, dtype=float)
    alpha = DEMO_MEAN + DEMO_AMPLITUDE * np.sin(wt) + DEMO_THIRD * np.sin(3 * wt)
    alpha_dot = omega * (DEMO_AMPLITUDE * np.cos(wt) + 3 * DEMO_THIRD * np.cos(3 * wt))
    alpha_ddot = -omega ** 2 * (DEMO_AMPLITUDE * np.sin(wt) + 9 * DEMO_THIRD * np.sin(3 * wt))
    scale = params.chord / (DEMO_MACH * params.speed_of_sound)
    return alpha, alpha_dot * scale, alpha_dot, alpha_ddot * scale


def pitch_reference(params: AirfoilParams, t) -> Tuple[np.ndarray, np.ndarray]:
    """(C_N, C_M) of the demo's pitch at times t from equilibrium at t[0], by solve_ivp.

    DOP853 at rtol 1e-13 on the eight lags ``z' = lam (z - S u(t))`` of
    ``matrices``, an integration independent of the model's own discretisation.
    """
    a, b, c, d = matrices(params, DEMO_MACH)
    lam = np.diag(a)
    t = np.asarray(t, dtype=float)

    def rhs(time_s, z):
        alpha, q, _, _ = demo_pitch(params, time_s)
        return lam * (z - _INPUT_MAP @ np.array([alpha, q]))

    alpha, q, _, _ = demo_pitch(params, t)
    solution = solve_ivp(rhs, (t[0], t[-1]), _INPUT_MAP @ np.array([alpha[0], q[0]]),
                         method='DOP853', t_eval=t, rtol=1e-13, atol=1e-16)
    y = c @ solution.y + d @ np.vstack([alpha, q])
    return y[0], y[1]


def hold_errors(samples_per_cycle: Sequence[int] = (23, 46, 92, 184, 368),
                cycles: int = 2) -> List[Dict[str, object]]:
    """Errors of ``simulate`` for each hold at each rate, against ``pitch_reference``.

    Each sample rate must divide the reference's (the largest times 2, so the
    rates share instants). Returns one row a rate: ``samples_per_cycle`` and,
    for 'linear', 'cubic (rates from samples)', 'cubic (given rates)', the
    (rms, max) of C_N and C_M in % of each load's amplitude (half its range).
    """
    params = AirfoilParams()
    finest = 2 * max(samples_per_cycle)
    if any(finest % n for n in samples_per_cycle):
        raise ValueError(f'samples_per_cycle {tuple(samples_per_cycle)}: each must divide '
                         f'{finest}')
    period = 2 * math.pi / demo_omega(params)
    t_ref = np.linspace(0.0, cycles * period, cycles * finest + 1)
    cn_ref, cm_ref = pitch_reference(params, t_ref)
    rows = []
    for n in samples_per_cycle:
        every = finest // n
        t = t_ref[::every]
        alpha, q, alpha_dot, q_dot = demo_pitch(params, t)
        row = {'samples_per_cycle': n}
        for name, hold, rates in (
                ('linear', 'linear', {}), ('cubic (rates from samples)', 'cubic', {}),
                ('cubic (given rates)', 'cubic', {'alpha_dot': alpha_dot, 'q_dot': q_dot})):
            loads = simulate(params, t, alpha, q, DEMO_MACH, hold=hold, **rates)
            row[name] = {}
            for load, got, want in (('cn', loads.cn, cn_ref), ('cm', loads.cm, cm_ref)):
                error = (got - want[::every]) / (0.5 * np.ptp(want)) * 100.0
                row[name][load] = (math.sqrt(np.mean(error ** 2)), np.abs(error).max())
        rows.append(row)
    return rows


def _least_time(function, repeats):
    # The least CPU time of this process over the repeats: on a shared machine the
    # time it waits for a core, or its caches spent on others, is not the step's cost.
    times = []
    for _ in range(repeats):
        start = time.process_time()
        function()
        times.append(time.process_time() - start)
    return min(times)


def batch_step_times(sections: Sequence[int] = (1, 10, 50, 200, 1000),
                     steps: int = 200, repeats: int = 7) -> List[Dict[str, float]]:
    """CPU time [us] of one step of N sections: ``BatchModel.step`` and N ``Model.step``.

    Unequal chords (0.2 to 0.4 m) and Mach numbers (0.3 to 0.5) held constant, so
    the weights stay cached as in a node's steady run; inputs change every step.
    """
    rows = []
    for n in sections:
        chords = np.linspace(0.2, 0.4, n)
        machs = np.linspace(0.3, 0.5, n)
        params = [AirfoilParams(chord=float(c)) for c in chords]
        batch = BatchModel(params, 0.001)
        models = [Model(p, 0.001) for p in params]
        alpha = 0.05 * np.sin(np.arange(steps)[:, None] * 0.07 + np.linspace(0, 1, n))
        q = 0.01 * np.cos(np.arange(steps)[:, None] * 0.07 + np.linspace(0, 1, n))
        machs_list = machs.tolist()

        def run_batch():
            for i in range(steps):
                batch.step(alpha[i], q[i], machs)

        def run_models():
            for i in range(steps):
                for model, a, b, m in zip(models, alpha[i].tolist(), q[i].tolist(),
                                          machs_list):
                    model.step(a, b, m)

        batch_us = _least_time(run_batch, repeats) / steps * 1e6
        models_us = _least_time(run_models, max(2, repeats // 2)) / steps * 1e6
        rows.append({'sections': n, 'batch_us': batch_us, 'models_us': models_us})
    return rows


def main() -> None:
    """Print ``hold_errors`` and ``batch_step_times``."""
    print('simulate against solve_ivp, demo motion (M 0.4, k 0.075): % of amplitude')
    names = ('linear', 'cubic (rates from samples)', 'cubic (given rates)')
    print(f'{"samples/cycle":>13}  ' + '  '.join(f'{name:>36}' for name in names))
    print(f'{"":>13}  ' + '  '.join(f'{"C_N rms / max   C_M rms / max":>36}' for _ in names))
    for row in hold_errors():
        cells = []
        for name in names:
            (cn_rms, cn_max), (cm_rms, cm_max) = row[name]['cn'], row[name]['cm']
            cells.append(f'{cn_rms:8.1e} {cn_max:8.1e}  {cm_rms:8.1e} {cm_max:8.1e}')
        print(f'{row["samples_per_cycle"]:>13}  ' + '  '.join(f'{c:>36}' for c in cells))
    print()
    print('one step of N sections [us]: BatchModel.step against N Model.step calls')
    print(f'{"N":>6} {"batch":>10} {"N x Model":>12} {"speed-up":>9}')
    for row in batch_step_times():
        print(f'{row["sections"]:>6} {row["batch_us"]:>10.1f} {row["models_us"]:>12.1f} '
              f'{row["models_us"] / row["batch_us"]:>9.1f}')


if __name__ == '__main__':
    main()
