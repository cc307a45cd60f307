# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""``airfoil-ros flutter``: flutter and divergence of a typical section, V-g/V-omega plot."""

import sys

from airfoil_ros.model import AirfoilParams
from airfoil_ros.model.aeroelastic import (
    default_speeds, divergence, eigen_sweep, flutter, k_method_branches,
    quasi_steady_divergence_speed,
)
from airfoil_ros.tools.processes import config_file
import numpy as np

DEFAULT_SECTION = 'sections/hodges_pierce.yaml'
AERO_CHOICES = ('ln', 'jones', 'theodorsen')


def load_section(path=None):
    """Read a section YAML (``/**: ros__parameters:`` or a plain mapping) as section_node does.

    Numbers are read as YAML 1.2 and rcl read them (``1e-3`` is a float, not PyYAML's
    string), and the values are checked by section_node's own parameter table over
    its defaults, so that the tool and the node accept the same files.

    Returns
    -------
    section : TypicalSection
    values : dict
        Every key of the file (``speed_of_sound``, ``speed``, ...).

    Raises
    ------
    ValueError
        The file is not YAML, not a mapping, or a value is out of its range (the
        message names the file and the value).
    """
    import yaml
    from airfoil_ros.nodes.section_parameters import section_config, section_defaults
    path = path or config_file(DEFAULT_SECTION)
    try:
        with open(path) as stream:
            values = yaml.load(stream, Loader=_yaml12_loader()) or {}
    except yaml.YAMLError as error:
        raise ValueError(f'{path}: not valid YAML: {" ".join(str(error).split())}') from error
    except UnicodeDecodeError as error:
        raise ValueError(f'{path}: not a text file ({error.reason})') from error
    if isinstance(values, dict) and '/**' in values:
        values = (values['/**'] or {}).get('ros__parameters', {})
    if not isinstance(values, dict):
        raise ValueError(f'{path}: expected a mapping of section parameters '
                         "(or '/**: ros__parameters:'), got {type(values).__name__}")
    try:
        section = section_config({**section_defaults(), **values}).section
    except ValueError as error:
        raise ValueError(f'{path}: {error}') from error
    return section, values


def _yaml12_loader():
    """Return a SafeLoader that also reads YAML 1.2 floats (``1e-3``, ``-2E+5``), as rcl does."""
    import re
    import yaml

    class Loader(yaml.SafeLoader):
        pass

    Loader.add_implicit_resolver(
        'tag:yaml.org,2002:float',
        re.compile(r'^[-+]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)[eE][-+]?[0-9]+$'),
        list('-+0123456789.'))
    return Loader


def section_airfoil(section, values):
    """Return the Leishman-Nguyen airfoil of a section file: chord 2b, its speed of sound."""
    return AirfoilParams(chord=2.0 * section.semichord,
                         speed_of_sound=float(values.get('speed_of_sound', 340.3)),
                         mach_min=0.0, mach_max=0.95)


def _aero(name, section, values):
    return section_airfoil(section, values) if name == 'ln' else name


def flutter_report(section, values, aero_name, mach=None, print_line=print):
    """Print the flutter and divergence figures; return (Flutter, Divergence or None)."""
    aero = _aero(aero_name, section, values)
    reference = section.reference_speed
    condition = ('matched Mach (M = V/a)' if aero_name == 'ln' and mach is None
                 else f'M = {mach} held' if aero_name == 'ln' else 'incompressible')
    print_line(f'section: a = {section.a:g}, e = {section.e:g}, mu = {section.mu:g}, '
               f'r2 = {section.r2:g}, sigma = {section.sigma:g}, b = {section.semichord:g} m, '
               f'omega_theta = {section.omega_theta:g} rad/s, rho = {section.density:g} kg/m^3')
    print_line(f'aero: {aero_name} ({condition}); b omega_theta = {reference:.4g} m/s')
    found = flutter(section, aero, mach=mach if aero_name == 'ln' else None)
    if found.speed is None:
        print_line(f'flutter: none up to {found.highest_speed:.4g} m/s')
    else:
        mach_text = f', M = {found.mach:.4f}' if found.mach is not None else ''
        print_line(f'flutter: U_F = {found.speed:.6g} m/s (U_F/(b omega_theta) = '
                   f'{found.speed / reference:.5f}), omega_F = {found.frequency:.6g} rad/s '
                   f'(omega_F/omega_theta = {found.frequency / section.omega_theta:.5f}), '
                   f'k = {found.reduced_frequency:.4f}{mach_text}, {found.mode} branch')
    if found.stable_from is not None and found.stable_from > default_speeds(
            section, aero, mach)[0] * (1 + 1e-9):
        print_line(f'note: unstable below {found.stable_from:.4g} m/s (Leishman-Nguyen at '
                   'low Mach and high k: its lagged pitch-rate moment loses pitch damping)')
    diverged = None
    if aero_name != 'theodorsen':
        diverged = divergence(section, aero, mach=mach if aero_name == 'ln' else None)
        if diverged.speed is None:
            print_line(f'divergence: none up to {diverged.highest_speed:.4g} m/s')
        else:
            print_line(f'divergence: U_D = {diverged.speed:.6g} m/s (U_D/(b omega_theta) = '
                       f'{diverged.speed / reference:.5f})')
    if section.a > -0.5:
        closed = quasi_steady_divergence_speed(section)
        print_line(f'quasi-steady closed form (C_La = 2 pi): U_D = {closed:.6g} m/s '
                   f'({closed / reference:.5f} b omega_theta)')
    return found, diverged


def plot_flutter(path, section, values, aero_name, mach=None):
    """Write the V-g and V-omega plot (damping and frequency of both modes against speed)."""
    import matplotlib
    matplotlib.use('Agg')
    from matplotlib import pyplot
    reference = section.reference_speed
    figure, (top, bottom) = pyplot.subplots(2, 1, figsize=(8, 8), sharex=True)
    if aero_name == 'theodorsen':
        speed, g, omega = k_method_branches(section, np.geomspace(4.0, 0.05, 400))
        for j, name in enumerate(('plunge', 'pitch')):
            top.plot(speed[:, j] / reference, g[:, j], label=f'{name} branch (k method g)')
            bottom.plot(speed[:, j] / reference, omega[:, j] / section.omega_theta)
        top.set_ylabel('required structural damping g [-]')
    else:
        aero = _aero(aero_name, section, values)
        speeds = np.linspace(default_speeds(section, aero, mach)[0], 4.0 * reference, 400)
        sweep = eigen_sweep(section, aero, speeds, mach=mach if aero_name == 'ln' else None)
        for j, name in enumerate(('plunge', 'pitch')):
            top.plot(speeds / reference, -2.0 * sweep.damping[:, j],
                     label=f'{name} mode (g = -2 zeta)')
            bottom.plot(speeds / reference, sweep.frequency[:, j] / section.omega_theta)
        top.set_ylabel('g = -2 x damping ratio [-]')
    found = flutter(section, _aero(aero_name, section, values),
                    mach=mach if aero_name == 'ln' else None)
    for axis in (top, bottom):
        axis.grid(True)
        if found.speed is not None:
            axis.axvline(found.speed / reference, color='k', linestyle=':')
    top.axhline(0.0, color='k', linewidth=0.8)
    top.set_ylim(-0.6, 0.3)
    top.legend()
    bottom.set_ylabel('omega / omega_theta [-]')
    bottom.set_xlabel('U / (b omega_theta) [-]')
    top.set_title(f'typical section, {aero_name}'
                  + (f': U_F / (b omega_theta) = {found.speed / reference:.4f}'
                     if found.speed else ''))
    figure.tight_layout()
    figure.savefig(path, dpi=100)
    pyplot.close(figure)


def run_flutter(section_path, aero_name, mach, plot_path, print_line=print):
    """Run the ``flutter`` command; return the exit status."""
    if aero_name not in AERO_CHOICES:
        raise ValueError(f'aero = {aero_name!r} is not one of {AERO_CHOICES}')
    section, values = load_section(section_path)
    if mach is not None and not 0.0 < mach < 1.0:
        raise ValueError(f'mach = {mach} is outside (0, 1)')
    flutter_report(section, values, aero_name, mach, print_line)
    if plot_path:
        try:
            plot_flutter(plot_path, section, values, aero_name, mach)
        except ImportError:
            print('matplotlib is not installed: no plot written', file=sys.stderr)
            return 0
        print_line(f'plot: {plot_path}')
    return 0


def command(args):
    """Print a typical section's flutter and divergence speeds; plot V-g and V-omega."""
    return run_flutter(args.section, args.aero, None if args.matched else args.mach, args.plot)
