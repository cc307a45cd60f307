# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Benchmarks of the aeroelastic tools (``airfoil-ros bench --aeroelastic``).

Model figures are medians (and bests) of several runs; the DDS loop is one run of
section_node + airloads_node at 1 kHz (real time, on a shared machine: noisy).
"""

from airfoil_ros.model.aeroelastic import coupled_matrices, eigen_sweep, flutter
from airfoil_ros.tools.bench.model import median_and_best, timed_runs
from airfoil_ros.tools.demo.flutter import run_loop
from airfoil_ros.tools.flutter import load_section, section_airfoil
import numpy as np


def model_figures(repeats=5):
    """Per-speed, sweep and end-to-end costs [s] as (median, best) pairs."""
    section, values = load_section()
    airfoil = section_airfoil(section, values)
    speeds = np.linspace(1.0, 90.0, 400)
    figures = {}
    for label, aero in (('ln', airfoil), ('jones', 'jones')):
        def one_point(aero=aero):
            for speed in speeds[:100]:
                np.linalg.eigvals(coupled_matrices(section, aero, speed)[0])
        _, times = timed_runs(one_point, repeats)
        figures[f'{label}: coupled_matrices + eigvals, one speed'] = [
            1.0 / rate for rate in median_and_best(times, 100)]
        _, times = timed_runs(lambda aero=aero: eigen_sweep(section, aero, speeds), repeats)
        figures[f'{label}: eigen_sweep, 400 speeds'] = [1.0 / r for r in median_and_best(times, 1)]
    for label, aero in (('ln', airfoil), ('jones', 'jones'), ('theodorsen', 'theodorsen')):
        _, times = timed_runs(lambda aero=aero: flutter(section, aero), repeats)
        figures[f'{label}: flutter end to end'] = [1.0 / r for r in median_and_best(times, 1)]
    return figures


def run_aeroelastic_benchmarks(duration_s=20.0, repeats=5, print_line=print):
    """Print the model figures and the 1 kHz loop's timing."""
    print_line('aeroelastic model (median / best):')
    for label, (median, best) in model_figures(repeats).items():
        unit, scale = ('us', 1e6) if median < 1e-3 else ('ms', 1e3)
        print_line(f'  {label:45s} {median * scale:9.1f} {best * scale:9.1f} {unit}')
    print_line(f'section_node + airloads_node loop, 1 kHz, {duration_s:g} s at 0.9 x the loop '
               'flutter speed:')
    result = run_loop(0.9, duration_s, print_line=lambda line: None)
    if result is None:
        print_line('  the loop did not start')
        return
    for name, figures in (('section_node', result['summary']),
                          ('airloads_node', result['airloads_summary'])):
        ticks, missed = figures.get('ticks', 0), figures.get('missed_ticks', 0)
        line = (f'  {name:14s} ticks {ticks:.0f}, missed {missed:.0f} '
                f'({100 * missed / max(ticks + missed, 1):.2f} %), lateness p50 '
                f"{figures.get('lateness_p50_us', float('nan')):.0f} us p99 "
                f"{figures.get('lateness_p99_us', float('nan')):.0f} us")
        if name == 'section_node':
            line += (f', loop latency (joint stamped -> loads received) p50 '
                     f"{figures.get('loop_latency_p50_us', float('nan')):.0f} us p99 "
                     f"{figures.get('loop_latency_p99_us', float('nan')):.0f} us "
                     '(includes the 1 ms input_delay)')
        print_line(line)
    print_line(f"  growth rate measured {result['measured']:+.3f} 1/s, loop model "
               f"{result['predicted']:+.3f} 1/s (1 tick), {result['predicted_effective']:+.3f}"
               f" 1/s ({result['effective_delay_ticks']} ticks, the median latency)")
