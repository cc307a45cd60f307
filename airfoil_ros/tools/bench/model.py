# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Benchmarks of the model (figures printed by ``airfoil-ros bench``).

Every figure is measured several times in one run and reported as the median
and the best, since the machine is shared and noisy; ratios compare cases
measured side by side.
"""

import math
import resource
import statistics
import time
import tracemalloc

from airfoil_ros.model import AirfoilParams, decay_rates, Model, simulate
from airfoil_ros.model.stall import simulate_stall, StallModel, StallParams
import numpy as np
from scipy.integrate import solve_ivp


def timed_runs(function, repeats, cpu_times=None):
    """Run ``function`` ``repeats`` times; return its last result and the times [s].

    Wall-clock times; with a list ``cpu_times``, the process's CPU time of each run
    is appended to it as well (on a shared machine the CPU time moves less with
    the others' load).
    """
    times = []
    for _ in range(repeats):
        start, start_cpu = time.perf_counter(), time.process_time()
        result = function()
        times.append(time.perf_counter() - start)
        if cpu_times is not None:
            cpu_times.append(time.process_time() - start_cpu)
    return result, times


def median_and_best(times, per):
    """(median, best) of ``per / time`` for a list of times."""
    return per / statistics.median(times), per / min(times)


def step_cost(params, varying_mach, steps=200_000, repeats=5):
    """Microseconds per ``Model.step`` (median, best), constant or varying Mach."""
    dt = 1e-3
    model = Model(params, dt)
    phase = np.arange(steps) * dt * 2 * math.pi * 5.0
    alpha = (0.05 * np.sin(phase)).tolist()
    q = (0.01 * np.cos(phase)).tolist()
    mach = (0.5 + 0.2 * np.sin(phase / 5) if varying_mach else np.full(steps, 0.5)).tolist()

    def run():
        step = model.step
        model.reset()
        for a, b, m in zip(alpha, q, mach):
            step(a, b, m)

    _, times = timed_runs(run, repeats)
    return tuple(1e6 / rate for rate in median_and_best(times, steps))


def pitch_case(params, mach, k, cycles, samples_per_cycle):
    """Harmonic pitch about c/4 (1 deg amplitude) sampled uniformly."""
    omega = 2.0 * k * mach * params.speed_of_sound / params.chord
    n = cycles * samples_per_cycle + 1
    t = np.arange(n) * (2 * math.pi / omega / samples_per_cycle)
    amplitude = math.radians(1.0)
    alpha = amplitude * np.sin(omega * t)
    q = amplitude * 2.0 * k * np.cos(omega * t)
    return t, alpha, q, omega, amplitude


def simulate_rate(params, varying_mach, samples=1_000_000, repeats=5):
    """``simulate`` samples per second (median, best)."""
    t, alpha, q, _, _ = pitch_case(params, 0.5, 0.1, samples // 100, 100)
    mach = 0.5 + 0.2 * np.sin(2 * math.pi * t / t[-1] * 50) if varying_mach else 0.5
    _, times = timed_runs(lambda: simulate(params, t, alpha, q, mach), repeats)
    return median_and_best(times, t.size)


def solve_ivp_ratio(params, repeats=3):
    """Speed of ``simulate`` against LSODA at matched error (ours no larger).

    Case: harmonic pitch at M = 0.5, k = 0.1, 100 samples a cycle for 200
    cycles, from equilibrium; error = max |C_N - reference| / max |reference|,
    reference LSODA at rtol = atol = 1e-12 on the same instants. For each
    LSODA tolerance, ``simulate`` is refined (2, 4, ... times the samples, the
    output taken at the same instants) until its error is no larger than
    LSODA's; both are timed. Returns one dict a tolerance.
    """
    mach, k = 0.5, 0.1
    t, alpha, q, omega, amplitude = pitch_case(params, mach, k, 200, 100)
    lam = np.array(decay_rates(params, mach))
    driver = np.array([0, 0, 1, 2, 1, 1, 2, 2])

    def drive(time_s):
        a = amplitude * np.sin(omega * time_s)
        rate = amplitude * 2.0 * k * np.cos(omega * time_s)
        return np.array([a + 0.5 * rate, a, rate])[driver]

    def rhs(time_s, z):
        return lam * (z - drive(time_s))

    def lsoda(tol):
        solution = solve_ivp(rhs, (t[0], t[-1]), drive(t[0]), method='LSODA', t_eval=t,
                             rtol=tol, atol=tol * 1e-2)
        z = solution.y
        cn_alpha = params.lift_slope(mach)
        return (cn_alpha * (params.a1 * z[0] + params.a2 * z[1])
                + 4.0 / mach * (alpha - z[2]) + (q - z[3]) / mach)

    def ours(refine):
        fine = np.linspace(t[0], t[-1], (t.size - 1) * refine + 1)
        return simulate(params, fine, amplitude * np.sin(omega * fine),
                        amplitude * 2.0 * k * np.cos(omega * fine), mach).cn[::refine]

    reference = lsoda(1e-12)
    scale = np.max(np.abs(reference))
    rows = []
    for tol in (1e-3, 1e-5, 1e-7):
        theirs, their_times = timed_runs(lambda: lsoda(tol), repeats)
        their_error = np.max(np.abs(theirs - reference)) / scale
        refine = 1
        while True:
            cn, our_times = timed_runs(lambda: ours(refine), repeats)
            our_error = np.max(np.abs(cn - reference)) / scale
            if our_error <= their_error or refine >= 1024:
                break
            refine *= 2
        rows.append({
            'samples': t.size, 'lsoda_rtol': tol, 'lsoda_error': their_error,
            'lsoda_s': min(their_times), 'refine': refine, 'our_error': our_error,
            'our_s': min(our_times), 'ratio': min(their_times) / min(our_times),
        })
    return rows


def simulate_memory(params, samples=10_000_000):
    """Peak memory of ``simulate`` over ``samples`` varying-Mach samples [bytes].

    Returns (inputs, peak during the call above the inputs, process max RSS).
    """
    tracemalloc.start()
    t, alpha, q, _, _ = pitch_case(params, 0.5, 0.1, samples // 100, 100)
    mach = 0.5 + 0.2 * np.sin(2 * math.pi * t / t[-1] * 50)
    inputs, _ = tracemalloc.get_traced_memory()
    tracemalloc.reset_peak()
    loads = simulate(params, t, alpha, q, mach)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    del loads
    max_rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    return inputs, peak - inputs, max_rss


def run_model_benchmarks(print_line=print, repeats=5):
    """Print the model's figures against the targets of issue 2."""
    params = AirfoilParams()
    print_line('airfoil_ros model benchmark (median and best of '
               f'{repeats} runs; chord {params.chord} m, a {params.speed_of_sound} m/s)')
    for varying, target in ((False, 5.0), (True, 10.0)):
        median, best = step_cost(params, varying, repeats=repeats)
        label = 'varying Mach' if varying else 'constant Mach'
        print_line(f'  Model.step, {label:13s}: {median:6.2f} us median, {best:6.2f} us best'
                   f'   (target <= {target:.0f} us)')
    for varying, target in ((False, 5.0), (True, 1.0)):
        median, best = simulate_rate(params, varying, repeats=repeats)
        label = 'varying Mach' if varying else 'constant Mach'
        print_line(f'  simulate 1e6,  {label:13s}: {median / 1e6:6.2f} M samples/s median, '
                   f'{best / 1e6:6.2f} best   (target >= {target:.0f} M/s)')
    rows = solve_ivp_ratio(params, repeats=max(1, repeats // 2))
    print_line(f"  vs solve_ivp LSODA ({rows[0]['samples']} instants, pitch M 0.5 k 0.1), "
               'at matched error (simulate refined until its error is no larger):')
    for row in rows:
        print_line(f"    LSODA rtol {row['lsoda_rtol']:.0e}: error {row['lsoda_error']:.1e}, "
                   f"{row['lsoda_s'] * 1e3:7.1f} ms; simulate x{row['refine']:<3d} samples: "
                   f"error {row['our_error']:.1e}, {row['our_s'] * 1e3:6.2f} ms: "
                   f"{row['ratio']:5.0f}x faster")
    print_line(f"    slowest ratio {min(row['ratio'] for row in rows):.0f}x (target >= 100x)")
    inputs, peak, max_rss = simulate_memory(params)
    print_line(f'  simulate 1e7 varying Mach: inputs {inputs / 2**20:.0f} MiB, peak during '
               f'the call {peak / 2**20:.0f} MiB (result and working set), total '
               f'{(inputs + peak) / 2**20:.0f} MiB, process max RSS {max_rss / 2**20:.0f} MiB '
               '(target < 1024 MiB)')
    run_stall_benchmarks(print_line, repeats)


def stall_step_cost(stall, steps=100_000, repeats=5):
    """Microseconds per ``StallModel.step`` through deep stall, M 0.3.

    Returns (median, best) wall time and the best CPU time.
    """
    params = AirfoilParams(chord=0.61, speed_of_sound=340.0)
    dt = 1e-4
    model = StallModel(params, stall, dt)
    omega = 2 * 0.1 * 0.3 * 340.0 / 0.61
    t = np.arange(steps) * dt
    alpha = np.radians(12 + 10 * np.sin(omega * t)).tolist()
    q = (math.radians(10) * omega * np.cos(omega * t) * 0.61 / (0.3 * 340.0)).tolist()

    def run():
        step = model.step
        model.reset()
        for a, b in zip(alpha, q):
            step(a, b, 0.3)

    cpu = []
    _, times = timed_runs(run, repeats, cpu)
    return tuple(1e6 / rate for rate in median_and_best(times, steps)) + (
        1e6 * min(cpu) / steps,)


def stall_simulate_rate(stall, varying_mach, samples=1_000_000, repeats=5):
    """Return samples per second of ``simulate_stall`` through deep stall.

    (median, best) of the wall time and the best of the CPU time.
    """
    params = AirfoilParams(chord=0.61, speed_of_sound=340.0)
    omega = 2 * 0.1 * 0.3 * 340.0 / 0.61
    t = np.arange(samples) * 1e-4
    alpha = np.radians(12 + 10 * np.sin(omega * t))
    mach = 0.3 + 0.04 * np.sin(omega * t / 7) if varying_mach else 0.3
    q = math.radians(10) * omega * np.cos(omega * t) * 0.61 / (mach * 340.0)
    cpu = []
    _, times = timed_runs(lambda: simulate_stall(params, stall, t, alpha, q, mach), repeats,
                          cpu)
    return median_and_best(times, samples) + (samples / min(cpu),)


def run_stall_benchmarks(print_line=print, repeats=5):
    """Print the stall model's figures against the targets of issue 9."""
    from airfoil_ros.tools.validate.stall_cases import naca0012_table
    stall = StallParams(naca0012_table())
    median, best, cpu = stall_step_cost(stall, repeats=repeats)
    print_line(f'  StallModel.step, deep stall:  {median:6.2f} us median, {best:6.2f} us best '
               f'({cpu:6.2f} us CPU)   (target <= 10 us)')
    for varying in (False, True):
        median, best, cpu = stall_simulate_rate(stall, varying, repeats=repeats)
        label = 'varying Mach' if varying else 'constant Mach'
        print_line(f'  simulate_stall 1e6, {label:13s}: {median / 1e6:6.2f} M samples/s '
                   f'median, {best / 1e6:6.2f} best ({cpu / 1e6:5.2f} CPU)   (target >= 1 M/s)')


def _cpu_and_wall(function, repeats):
    """Per-run CPU and wall times [s] of ``function`` (lists of ``repeats``)."""
    cpu = []
    _, wall = timed_runs(function, repeats, cpu)
    return cpu, wall


def stepper_costs(steps=20_000, repeats=10):
    """Microseconds per call of the three steppers through deep stall (M 0.3, 10 kHz).

    Returns {name: (CPU best, CPU median, wall median)} for ``AttachedLags.advance``,
    ``Model.step`` and ``StallModel.step``, first-order hold.
    """
    from airfoil_ros.model.attached import AttachedLags
    from airfoil_ros.tools.validate.stall_cases import naca0012_table
    params = AirfoilParams(chord=0.61, speed_of_sound=340.0)
    dt = 1e-4
    omega = 2 * 0.1 * 0.3 * 340.0 / 0.61
    t = np.arange(steps) * dt
    alpha = np.radians(12 + 10 * np.sin(omega * t)).tolist()
    q = (math.radians(10) * omega * np.cos(omega * t) * 0.61 / (0.3 * 340.0)).tolist()
    steppers = {'AttachedLags.advance': AttachedLags(params, dt),
                'Model.step': Model(params, dt),
                'StallModel.step': StallModel(params, StallParams(naca0012_table()), dt)}
    figures = {}
    for name, stepper in steppers.items():
        call = stepper.advance if name.startswith('Attached') else stepper.step

        def run(stepper=stepper, call=call):
            stepper.reset()
            for a, b in zip(alpha, q):
                call(a, b, 0.3)

        cpu, wall = _cpu_and_wall(run, repeats)
        per_step = (min(cpu), statistics.median(cpu), statistics.median(wall))
        figures[name] = tuple(1e6 * x / steps for x in per_step)
    return figures


def correction_costs(counts=(5, 20, 50), corrections=2000):
    """Microseconds of a correction's model part: K instants re-stepped from a checkpoint.

    The node's case (issue 15): 1 kHz, constant Mach 0.5, rates at every instant (cubic
    hold). Returns {K: {way: (CPU mean, wall mean)}}, ways: restore the state then K calls
    of ``lags.advance``, the same with ``Model.step`` (loads too), one ``lags.advance_run``.
    """
    params, dt = AirfoilParams(), 1e-3
    figures = {}
    for count in counts:
        t = np.arange(count + 1) * dt
        alpha = (0.05 * np.sin(30 * t)).tolist()
        q = (0.01 * np.cos(30 * t)).tolist()
        rates = [(1.5 * math.cos(30 * x), -0.3 * math.sin(30 * x)) for x in t]
        model = Model(params, dt)
        model.step(alpha[0], q[0], 0.5)
        checkpoint = model.state
        arrays = (np.array(alpha[1:]), np.array(q[1:]), np.full(count, 0.5), 1,
                  np.array(rates))

        def stepwise(call):
            model.state = checkpoint
            for k in range(1, count + 1):
                call(alpha[k], q[k], 0.5, 1, rates[k - 1], rates[k])

        def run():
            model.state = checkpoint
            model.lags.advance_run(*arrays)

        ways = {f'{count} x lags.advance': lambda: stepwise(model.lags.advance),
                f'{count} x Model.step': lambda: stepwise(model.step),
                'one lags.advance_run': run}
        figures[count] = {}
        for way, function in ways.items():
            function()
            cpu, wall = _cpu_and_wall(function, corrections)
            figures[count][way] = (1e6 * sum(cpu) / corrections,
                                   1e6 * sum(wall) / corrections)
    return figures


def run_stepper_benchmarks(print_line=print):
    """Print the steppers' and a correction's costs, CPU and wall (``doc/model.md``)."""
    print_line('steppers, deep stall M 0.3 at 10 kHz, first-order hold '
               '(CPU best / CPU median / wall median, 10 x 20000 steps):')
    for name, (best, median, wall) in stepper_costs().items():
        print_line(f'  {name:21s} {best:6.2f} / {median:6.2f} / {wall:6.2f} us')
    print_line("a correction's model part at 1 kHz, cubic hold, from a restored state "
               '(CPU mean / wall mean of 2000):')
    for count, ways in correction_costs().items():
        for way, (cpu, wall) in ways.items():
            print_line(f'  K = {count:2d}: {way:22s} {cpu:7.1f} / {wall:7.1f} us')


if __name__ == '__main__':
    run_stepper_benchmarks()
    run_stall_benchmarks(repeats=3)
