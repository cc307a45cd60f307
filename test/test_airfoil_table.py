# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Airfoil tables: the three formats, the derived quantities, bad tables, warnings."""

import math
import warnings

from airfoil_ros.model import ModelInputError
from airfoil_ros.model.airfoil_table import (
    AirfoilTable, Polar, separation_point, TableError, TableWarning,
)
from airfoil_ros.tools.validate.stall_cases import naca0012_table
import numpy as np
import pytest
import yaml

CN_ALPHA, ALPHA0_DEG, CM0, CD0 = 6.2, 1.0, -0.01, 0.008
K = (0.01, 0.12, -0.03)
ALPHA_DEG = np.concatenate([np.arange(-20.0, 8.0, 1.0), np.arange(8.0, 25.5, 0.5)])


def kirchhoff_f(alpha_deg):
    """Return a smooth separation point: 1 within 7 deg of alpha0, falling to 0.02 beyond."""
    d = np.abs(alpha_deg - ALPHA0_DEG)
    return np.where(d < 7.0, 1.0, 0.02 + 0.98 * np.exp(-((d - 7.0) / 4.0) ** 2))


def kirchhoff_polar_columns(cn_alpha=CN_ALPHA):
    """C_L, C_D, C_M of an exact Kirchhoff airfoil with known f, K0-K2, C_m0, C_d0."""
    a = np.radians(ALPHA_DEG)
    f = kirchhoff_f(ALPHA_DEG)
    cn = cn_alpha * (a - math.radians(ALPHA0_DEG)) * ((1 + np.sqrt(f)) / 2) ** 2
    cd_axis = CD0 + 0.5 * (1 - f)                 # any drag: it enters C_N and C_C
    cc = cn * np.tan(a) - cd_axis / np.cos(a)     # so that C_D = cd_axis exactly
    cl = cn * np.cos(a) + cc * np.sin(a)
    cd = cn * np.sin(a) - cc * np.cos(a)
    cm = CM0 - cn * (K[0] + K[1] * (1 - f) + K[2] * np.sin(math.pi * f * f))
    return cl, cd, cm


def kirchhoff_polar(**changes):
    cl, cd, cm = kirchhoff_polar_columns()
    return Polar.from_arrays(ALPHA_DEG, cl, cd, cm, changes.get('mach', 0.3), (-6, 7))


def test_derived_quantities_of_an_exact_kirchhoff_table():
    p = kirchhoff_polar()
    assert p.cn_alpha == pytest.approx(CN_ALPHA, rel=1e-12)
    assert math.degrees(p.alpha0) == pytest.approx(ALPHA0_DEG, abs=1e-10)
    np.testing.assert_allclose(p.f, kirchhoff_f(ALPHA_DEG), atol=1e-9)
    np.testing.assert_allclose((p.k0, p.k1, p.k2), K, atol=1e-9)
    assert p.cm0 == pytest.approx(CM0, abs=1e-12)
    assert p.cd0 == pytest.approx(CD0, abs=1e-12)
    np.testing.assert_allclose(p.dcn, 0.0, atol=1e-9)
    np.testing.assert_allclose(p.dcm, 0.0, atol=1e-9)
    assert p.linear_rms < 1e-12


def test_critical_cn_is_the_static_cn_where_f_falls_to_0_7():
    p = kirchhoff_polar()
    above = p.alpha > p.alpha0
    alpha_1 = np.interp(0.7, p.f[above][::-1], p.alpha[above][::-1])   # f falls monotonically
    # The table interpolates linearly between rows: C_N1 is C_N's interpolation there.
    assert p.cn1 == pytest.approx(float(np.interp(alpha_1, p.alpha, p.cn)), rel=1e-9)
    below = p.alpha < p.alpha0
    assert p.cn2 < 0 < p.cn1
    alpha_2 = np.interp(0.7, p.f[below], p.alpha[below])
    assert p.cn2 == pytest.approx(float(np.interp(alpha_2, p.alpha, p.cn)), rel=1e-9)


def test_separation_point_inversion_and_clipping():
    f = separation_point([0.0, 1.0, 1.2, 0.2, -0.3, 0.5625], [0.0, 1.0, 1.0, 1.0, 1.0, 1.0])
    # alpha0 -> 1; ratio 1 -> 1; above 1 clipped to 1; ratio below 1/4 or negative -> 0;
    # ratio 0.5625 -> (2 * 0.75 - 1)^2 = 0.25.
    np.testing.assert_allclose(f, [1.0, 1.0, 1.0, 0.0, 0.0, 0.25], atol=1e-15)


def write_formats(directory):
    """Write the Kirchhoff table as YAML, CSV and AeroDyn; return {format: path}."""
    cl, cd, cm = kirchhoff_polar_columns()
    rows = [tuple(float(x) for x in row) for row in zip(ALPHA_DEG, cl, cd, cm)]
    paths = {}
    paths['yaml'] = directory / 'table.yaml'
    paths['yaml'].write_text(yaml.safe_dump({
        'name': 'kirchhoff', 'linear_range_deg': [-6, 7], 'polars': [{
            'mach': 0.3, 'alpha_deg': ALPHA_DEG.tolist(), 'cl': cl.tolist(),
            'cd': cd.tolist(), 'cm': cm.tolist()}]}))
    paths['csv'] = directory / 'table.csv'
    paths['csv'].write_text('# a comment\n# linear_range_deg: -6 7\nalpha_deg,cl,cd,cm\n'
                            + ''.join(f'{a!r},{lift!r},{d!r},{m!r}\n' for a, lift, d, m in rows))
    paths['dat'] = directory / 'table.dat'
    header = ('! ------------ AirfoilInfo v1.01.x Input File ----------------------------------\n'
              'test airfoil\n'
              '       "DEFAULT"     InterpOrd         ! Interpolation order\n'
              '          1          NonDimArea        ! The non-dimensional area\n'
              '          0          NumCoords         ! The number of coordinates\n'
              '          1          NumTabs           ! Number of airfoil tables\n'
              '          0.75       Re                ! Reynolds number in millions\n'
              '          0          UserProp          ! User property (control) setting\n'
              '          False      InclUAdata        ! Is unsteady aerodynamics data included?\n'
              f'        {len(rows)}    NumAlf            ! Number of data lines\n'
              '!    Alpha      Cl      Cd        Cm\n'
              '!    (deg)      (-)     (-)       (-)\n')
    paths['dat'].write_text(header + ''.join(f'  {a!r}  {lift!r}  {d!r}  {m!r}\n'
                                             for a, lift, d, m in rows))
    return paths


@pytest.mark.parametrize('fmt', ('yaml', 'csv', 'dat'), ids=('yaml', 'csv', 'aerodyn'))
def test_every_format_gives_the_same_derived_quantities(tmp_path, fmt):
    path = write_formats(tmp_path)[fmt]
    with warnings.catch_warnings():
        warnings.simplefilter('ignore', TableWarning)
        table = AirfoilTable.load(path)
    p = table.polars[0]
    if fmt == 'dat':    # AeroDyn's linear range is the default: +-6 deg about C_L = 0
        p = Polar.from_arrays(np.degrees(p.alpha), p.cl, p.cd, p.cm, None, (-6, 7))
    reference = kirchhoff_polar()
    for name in ('cn_alpha', 'alpha0', 'cn1', 'cn2', 'cd0', 'cm0', 'k0', 'k1', 'k2'):
        assert getattr(p, name) == pytest.approx(getattr(reference, name), rel=1e-12,
                                                 abs=1e-12), name
    np.testing.assert_allclose(p.f, reference.f, atol=1e-12)


def test_several_polars_interpolate_in_mach(tmp_path):
    cl, cd, cm = kirchhoff_polar_columns()
    cl2, cd2, cm2 = kirchhoff_polar_columns(cn_alpha=7.2)
    lines = ['mach,alpha_deg,cl,cd,cm', '# linear_range_deg: -6 7']
    for mach, columns in ((0.2, (cl, cd, cm)), (0.4, (cl2, cd2, cm2))):
        lines += [f'{mach},{float(a)!r},{float(lift)!r},{float(d)!r},{float(m)!r}'
                  for a, lift, d, m in zip(ALPHA_DEG, *columns)]
    path = tmp_path / 'two.csv'
    path.write_text('\n'.join(lines) + '\n')
    table = AirfoilTable.load(path)
    assert table.mach_range == (0.2, 0.4)
    polar = table.at_mach(0.3)
    assert polar.cn_alpha == pytest.approx(6.7, rel=1e-12)
    f_low, f_high = table.polars[0].f, table.polars[1].f
    np.testing.assert_allclose(polar.f, 0.5 * (f_low + f_high), atol=1e-12)
    f, dcn, dcm = table.static(np.radians([10.0, 15.0]), np.array([0.2, 0.35]))
    expected = [np.interp(math.radians(10.0), table.polars[0].alpha, f_low),
                0.25 * np.interp(math.radians(15.0), table.polars[0].alpha, f_low)
                + 0.75 * np.interp(math.radians(15.0), table.polars[1].alpha, f_high)]
    np.testing.assert_allclose(f, expected, atol=1e-12)
    with pytest.raises(ModelInputError, match=r'mach = 0\.5 is outside the airfoil '
                                              r"table's Mach range \[0\.2, 0\.4\]"):
        table.at_mach(0.5)


# --- bad tables --------------------------------------------------------------------------

def columns_with(**changes):
    cl, cd, cm = kirchhoff_polar_columns()
    columns = {'alpha_deg': ALPHA_DEG.copy(), 'cl': cl, 'cd': cd, 'cm': cm}
    for name, (index, value) in changes.items():
        columns[name][index] = value
    return columns


@pytest.mark.parametrize('columns, message', [
    (columns_with(alpha_deg=(3, 1.0)),
     r'alpha must be strictly increasing, but alpha = -16\.0 deg \(row 4\) follows 1\.0 deg'),
    (columns_with(cl=(22, float('nan'))), r'cl = nan at alpha = 2\.0 deg is not finite'),
    (columns_with(cm=(0, float('inf'))), r'cm = inf at alpha = -20\.0 deg is not finite'),
    ({'alpha_deg': [0, 1, 2, 3], 'cl': [0, .1, .2, .3], 'cd': [0] * 4, 'cm': [0] * 4},
     r'has 4 points: at least 5 are needed'),
    ({'alpha_deg': [0, 1, 2, 3, 4], 'cl': [0, .1, .2], 'cd': [0] * 5, 'cm': [0] * 5},
     r'cl has 3 values but alpha_deg has 5'),
], ids=('non-monotonic', 'nan', 'inf', 'too-few', 'lengths'))
def test_bad_polar_is_rejected_naming_value_and_limit(columns, message):
    with pytest.raises(TableError, match=message):
        Polar.from_arrays(columns['alpha_deg'], columns['cl'], columns['cd'], columns['cm'])


def test_bad_table_structure_is_rejected(tmp_path):
    polar = kirchhoff_polar()
    with pytest.raises(TableError, match=r'strictly increasing: 0\.3 follows 0\.3'):
        AirfoilTable([polar, kirchhoff_polar()])
    with pytest.raises(TableError, match=r'mach_range = \[0\.5, 0\.4\]'):
        AirfoilTable([polar], mach_range=(0.5, 0.4))
    path = write_formats(tmp_path)['dat']
    path.write_text(path.read_text().replace('1          NumTabs', '2          NumTabs'))
    with pytest.raises(TableError, match=r'NumTabs = 2: only one table is supported'):
        AirfoilTable.load(path)
    path = tmp_path / 'table.json'
    path.write_text('{}')
    with pytest.raises(TableError, match=r"unknown table format '\.json'"):
        AirfoilTable.load(path)
    with pytest.raises(TableError, match=r'linear range \[30\.0, 40\.0\] deg holds 0 points'):
        Polar.from_arrays(ALPHA_DEG, *kirchhoff_polar_columns(), None, (30, 40))


def test_single_polar_mach_range_is_enforced():
    table = AirfoilTable([kirchhoff_polar()], mach_range=(0.25, 0.35))
    assert table.mach_error(0.3) is None
    with pytest.raises(ModelInputError, match=r'mach = 0\.4 is outside the airfoil '
                                              r"table's Mach range \[0\.25, 0\.35\]"):
        table.at_mach(0.4)


# --- consistency warnings -----------------------------------------------------------------

def test_warnings_for_a_table_that_never_attaches_and_never_stalls():
    a = np.radians(ALPHA_DEG)
    curved = 6.0 * a - 8.0 * a ** 3          # bends everywhere: f < 1 except at alpha0
    with pytest.warns(TableWarning) as record:
        table = AirfoilTable([Polar.from_arrays(ALPHA_DEG, curved, 0 * a, 0 * a, None,
                                                (-20, 20))])
    messages = ' '.join(str(w.message) for w in record)
    assert 'the linear range is not linear' in messages
    assert table.warnings
    linear = 6.0 * a
    with pytest.warns(TableWarning, match='no critical C_N1'):
        AirfoilTable([Polar.from_arrays(ALPHA_DEG, linear * np.cos(a), linear * np.sin(a),
                                        0 * a, None, (-20, 20))])


def test_a_sound_table_has_no_warnings():
    with warnings.catch_warnings():
        warnings.simplefilter('error', TableWarning)
        table = AirfoilTable([kirchhoff_polar()])
    assert table.warnings == []


def test_shipped_naca0012_table():
    table = naca0012_table()
    p = table.polars[0]
    assert table.mach_range == (0.25, 0.35)
    assert math.degrees(table.alpha_range[0]) == pytest.approx(-30.0)
    assert math.degrees(table.alpha_range[1]) == pytest.approx(30.0)
    # Quasi-static frame 12102: lift slope 0.1168 /deg over -5..8 deg, stall near 13.5 deg.
    assert p.cn_alpha == pytest.approx(math.degrees(0.1168), rel=0.03)
    assert abs(math.degrees(p.alpha0)) < 0.05
    assert 1.25 < p.cn1 < 1.40 and p.cn2 == pytest.approx(-p.cn1, rel=1e-12)
    assert 'McAlister' in table.source
    assert 'NACA 0012' in table.report()


# --- issue 17: large, malformed and implausible tables --------------------------------------

def test_defect17_11_large_table_loads_without_a_python_object_per_value(tmp_path):
    """Load a 10^5-row CSV table at < 250 bytes a row at peak.

    One float64 per value is 32 bytes a row; a list of Python floats per row, as
    before, peaked at ~440.
    """
    import tracemalloc
    rows = 100_000
    alpha_deg = np.linspace(-180.0, 180.0, rows)
    a = np.radians(alpha_deg)
    columns = np.column_stack([alpha_deg, np.pi * np.sin(2 * a), 0.01 + np.sin(a) ** 2,
                               -0.1 * np.sin(a)])
    path = tmp_path / 'large.csv'
    with open(path, 'w') as out:
        out.write('# linear_range_deg: -5 5\nalpha_deg,cl,cd,cm\n')
        np.savetxt(out, columns, delimiter=',', fmt='%.17g')
    tracemalloc.start()
    try:
        with warnings.catch_warnings():
            warnings.simplefilter('ignore', TableWarning)
            table = AirfoilTable.load(path)
        polar = table.at_mach(0.3)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 250 * rows, f'peak {peak / rows:.0f} bytes a row'
    assert len(polar.alpha) == rows and polar.alpha.itemsize == 8
    # The fast reader reads the numbers written (17 digits: exactly) and the option comment.
    for name, column in zip(('alpha_deg', 'cl', 'cd', 'cm'), columns.T):
        np.testing.assert_array_equal(getattr(table.polars[0], name), column, err_msg=name)
    assert table.polars[0].linear_range_deg == (-5.0, 5.0)


def test_csv_reader_names_the_bad_line(tmp_path):
    path = tmp_path / 'bad.csv'
    body = ''.join(f'{a},{0.1 * a},0.01,0\n' for a in range(-6, 7))
    path.write_text('alpha_deg,cl,cd,cm\n' + body + '7,0.7,x,0\n')
    with pytest.raises(TableError, match=r"bad\.csv: line 15: 'x' is not a number"):
        AirfoilTable.load(path)
    path.write_text('alpha_deg,cl,cd,cm\n' + body + '7,0.7,0.01\n')
    with pytest.raises(TableError, match=r'bad\.csv: line 15 has 3 cells: expected 4'):
        AirfoilTable.load(path)


def aerodyn_with(tmp_path, old, new):
    path = write_formats(tmp_path)['dat']
    path.write_text(path.read_text().replace(old, new))
    return path


@pytest.mark.parametrize('make, message', [
    (lambda d: aerodyn_with(d, f'{len(ALPHA_DEG)}    NumAlf', '0    NumAlf'),
     r'table\.dat: NumAlf = 0: at least 5 table rows are needed'),
    (lambda d: aerodyn_with(d, '0          NumCoords',
                            '0          NumCoords\n         -1          InCol_Cl'),
     r'table\.dat: InCol_Cl = -1: expected a column number >= 1'),
    (lambda d: (d / 'binary.csv').write_bytes(bytes(range(256))) and d / 'binary.csv',
     r'binary\.csv: not a text table'),
    (lambda d: (d / 'nul.dat').write_bytes(b'1 NumTabs\0\n') and d / 'nul.dat',
     r'nul\.dat: not a text table: it holds NUL bytes'),
    (lambda d: (d / 'one.yaml').write_text(yaml.safe_dump({
        'mach_range': [0.3], 'polars': [{'alpha_deg': ALPHA_DEG.tolist(),
                                         'cl': kirchhoff_polar_columns()[0].tolist(),
                                         'cd': [0.0] * ALPHA_DEG.size,
                                         'cm': [0.0] * ALPHA_DEG.size}]})) and d / 'one.yaml',
     r'one\.yaml: mach_range = \[0\.3\]: expected \[low, high\] with 0 <= low < high <= 1'),
    (lambda d: (d / 'mach.yaml').write_text(yaml.safe_dump({
        'polars': [{'mach': 'fast', 'alpha_deg': [0, 1, 2, 3, 4], 'cl': [0] * 5,
                    'cd': [0] * 5, 'cm': [0] * 5}]})) and d / 'mach.yaml',
     r"mach\.yaml: polar mach = 'fast' is not a number"),
], ids=('numalf-0', 'incol-negative', 'binary', 'nul-bytes', 'mach-range-one-value',
        'mach-not-a-number'))
def test_defect17_14_table_messages_name_the_file_and_the_value(tmp_path, make, message):
    path = make(tmp_path)
    with pytest.raises(TableError, match=message):
        AirfoilTable.load(path)


@pytest.mark.parametrize('changes, message', [
    ({'cl': (30, 1e308)}, r'cl = 1e\+308 at alpha = 9\.0 deg is implausible: '
                          r'\|cl\| must be <= 10'),
    ({'cd': (0, -11.0)}, r'cd = -11 at alpha = -20\.0 deg is implausible'),
    ({'cm': (5, 50.0)}, r'cm = 50 at alpha = -15\.0 deg is implausible'),
    ({'alpha_deg': (-1, 400.0)}, r'alpha = 400\.0 deg \(row 62\) is outside \[-180, 180\] deg'),
], ids=('cl-1e308', 'cd', 'cm', 'alpha'))
def test_defect17_15_implausible_coefficients_are_refused(changes, message):
    columns = columns_with(**changes)
    with pytest.raises(TableError, match=message):
        Polar.from_arrays(columns['alpha_deg'], columns['cl'], columns['cd'], columns['cm'])


def test_defect17_15_a_slope_past_the_cn_alpha_limit_is_refused():
    alpha_deg = np.linspace(-0.05, 0.05, 11)        # C_L = 200 /rad over 0.1 deg
    cl = 200.0 * np.radians(alpha_deg)
    with pytest.raises(TableError, match=r'fitted C_N_alpha = 200 /rad over the linear range '
                                         r'must be > 0 and <= 100'):
        Polar.from_arrays(alpha_deg, cl, 0 * cl, 0 * cl, None, (-0.05, 0.05))
