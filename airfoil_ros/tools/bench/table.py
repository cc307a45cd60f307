# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Load time and memory of a large airfoil table (``airfoil-ros bench --table``).

Issue 17 #11: a 10^6-row table took 3.7 s and ~500 MB to load. The table written
here is a smooth polar over -180..180 deg (17 significant digits a value, as a
tool exporting a table would write it), loaded as the node loads ``stall_table``
(``AirfoilTable.load``, then ``at_mach`` for the stepper).
"""

import math
import os
import tempfile
import time
import tracemalloc
import warnings

from airfoil_ros.model.airfoil_table import AirfoilTable, TableWarning
from airfoil_ros.tools.bench.model import median_and_best, timed_runs
import numpy as np


def write_table(path, rows):
    """Write a ``rows``-row CSV polar (C_L = pi sin 2a, C_D = 0.01 + sin^2 a) to ``path``."""
    alpha_deg = np.linspace(-180.0, 180.0, rows)
    a = np.radians(alpha_deg)
    with open(path, 'w') as stream:
        stream.write('# linear_range_deg: -5 5\nalpha_deg,cl,cd,cm\n')
        np.savetxt(stream, np.column_stack([alpha_deg, math.pi * np.sin(2 * a),
                                            0.01 + np.sin(a) ** 2, -0.1 * np.sin(a)]),
                   delimiter=',', fmt='%.17g')


def _load(path):
    with warnings.catch_warnings():
        warnings.simplefilter('ignore', TableWarning)
        table = AirfoilTable.load(path)
    table.at_mach(0.3)
    return table


def run_table_benchmarks(rows=1_000_000, repeats=3, print_line=print):
    """Print the load time (median, best) and the peak traced memory of a ``rows``-row CSV."""
    with tempfile.TemporaryDirectory() as folder:
        path = os.path.join(folder, 'large.csv')
        write_table(path, rows)
        size = os.path.getsize(path)
        cpu_start = time.process_time()
        _, times = timed_runs(lambda: _load(path), repeats)
        cpu_s = (time.process_time() - cpu_start) / repeats
        tracemalloc.start()
        start = time.perf_counter()
        _load(path)
        traced_s = time.perf_counter() - start
        peak = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
    median, best = (1.0 / rate for rate in median_and_best(times, 1))
    print_line(f'airfoil table, {rows:,} rows of CSV ({size / 2**20:.0f} MiB): '
               f'AirfoilTable.load + at_mach {median:.2f} s median, {best:.2f} s best '
               f'({repeats} runs, {cpu_s:.2f} s CPU a run); peak traced memory '
               f'{peak / 2**20:.0f} MiB '
               f'({peak / rows:.0f} bytes a row, a run of {traced_s:.2f} s under tracemalloc)')
