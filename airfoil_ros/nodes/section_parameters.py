# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The section node's parameters: one table for declarations, validation and docs.

No ROS import. The same ``ParameterSpec`` rows as ``parameters.PARAMETERS``; the
defaults are Hodges & Pierce's section (``config/sections/hodges_pierce.yaml``)
at 0.15 m semichord, omega_theta = 100 rad/s, sea-level air, 30 m/s (0.9 of its
Leishman-Nguyen flutter speed at 1 kHz).
"""

from dataclasses import dataclass
import math
from typing import Tuple

from airfoil_ros.model.aeroelastic import TypicalSection
from airfoil_ros.nodes.parameter_spec import (
    check_values, defaults, markdown_table, ParameterSpec,
)
from airfoil_ros.nodes.parameters import MAX_CATCH_UP

SECTION_PARAMETERS = (
    ParameterSpec('rate_hz', 1000.0, 'structure step and publication rate [Hz]', 1.0, 10000.0),
    ParameterSpec('semichord', 0.15, 'semichord b [m] (airloads_node chord = 2 b)', 1e-3, 50.0),
    ParameterSpec('a', -0.2, 'elastic axis a b aft of mid-chord [-] (airloads_node '
                  'pitch_axis = (1 + a)/2)', -0.99, 0.99),
    ParameterSpec('e', -0.1, 'mass centre e b aft of mid-chord [-]', -0.99, 0.99),
    ParameterSpec('mu', 20.0, 'mass ratio m / (pi rho b^2) [-]', 1e-3, 1e5),
    ParameterSpec('r2', 0.24, 'I_theta / (m b^2) about the elastic axis [-], > (e - a)^2',
                  1e-6, 100.0),
    ParameterSpec('sigma', 0.4, 'omega_h / omega_theta [-]', 1e-3, 100.0),
    ParameterSpec('omega_theta', 100.0, 'uncoupled pitch frequency [rad/s]', 1e-2, 1e4),
    ParameterSpec('density', 1.225, 'air density rho [kg/m^3]', 1e-4, 100.0),
    ParameterSpec('zeta_h', 0.0, 'plunge damping ratio [-]', 0.0, 0.99),
    ParameterSpec('zeta_theta', 0.0, 'pitch damping ratio [-]', 0.0, 0.99),
    ParameterSpec('speed', 30.0, 'flow speed V [m/s]: dynamic pressure rho V^2 / 2 and the '
                  'published Mach number V / speed_of_sound', 1e-2, 2000.0),
    ParameterSpec('speed_of_sound', 340.3, "speed of sound [m/s] (as airloads_node's)",
                  1.0, 2000.0),
    ParameterSpec('perturb_pitch', math.radians(1.0), '~/perturb adds this pitch [rad]',
                  -1.0, 1.0),
    ParameterSpec('perturb_plunge', 0.0, '~/perturb adds this plunge h [m], down positive '
                  '(the joint shows -h)', -10.0, 10.0),
    ParameterSpec('perturb_pitch_rate', 0.0, '~/perturb adds this pitch rate [rad/s]',
                  -100.0, 100.0),
    ParameterSpec('perturb_plunge_rate', 0.0, '~/perturb adds this plunge rate [m/s], down '
                  'positive', -100.0, 100.0),
    ParameterSpec('pitch_limit', 0.35, 'above this |pitch| the section stops at its last '
                  'state until ~/perturb restarts it from rest [rad]', 1e-3, 1.5),
    ParameterSpec('qos', 'reliable', 'input and output QoS: reliable (depth qos_depth) or '
                  'sensor_data (best effort)', choices=('reliable', 'sensor_data'),
                  read_only=True),
    ParameterSpec('qos_depth', 10, 'history depth of the reliable QoS', 1, 1000,
                  read_only=True),
    ParameterSpec('tick_source', 'thread', 'thread: a dedicated thread sleeping to absolute '
                  'deadlines; timer: a ROS timer (always used with use_sim_time)',
                  choices=('thread', 'timer'), read_only=True),
    ParameterSpec('wake_early_us', 100, 'tick thread wakes this early and spins to the '
                  'deadline [us]', 0, 5000),
    ParameterSpec('max_catch_up', MAX_CATCH_UP, 'a tick later than this (a stall, a /clock '
                  'jump forward) steps one period from the state, the skipped instants are '
                  'counted and reported (ERROR); a /clock going back restarts the tick grid '
                  'there [s]', 1e-3, 3600.0),
    ParameterSpec('diagnostics_period', 1.0, 'period of /diagnostics [s]', 0.05, 60.0,
                  read_only=True),
)

_SECTION_FIELDS = ('semichord', 'a', 'e', 'mu', 'r2', 'sigma', 'omega_theta', 'density',
                   'zeta_h', 'zeta_theta')


@dataclass(frozen=True)
class SectionConfig:
    """A validated set of section node parameter values."""

    section: TypicalSection
    rate_hz: float
    speed: float
    speed_of_sound: float
    perturbation: Tuple[float, float, float, float]
    pitch_limit: float
    wake_early_us: int
    max_catch_up: float

    @property
    def period_ns(self):
        """Tick period [ns]."""
        return round(1e9 / self.rate_hz)

    @property
    def mach(self):
        """Mach number published, V / a [-]."""
        return self.speed / self.speed_of_sound


def section_config(values):
    """Validate a mapping of every section parameter name to its value.

    Raises
    ------
    ParameterError
        (``SectionError`` for the section) naming the first bad value and its limit.
    """
    check_values(values, SECTION_PARAMETERS)
    section = TypicalSection(**{name: values[name] for name in _SECTION_FIELDS})
    return SectionConfig(
        section=section, rate_hz=float(values['rate_hz']), speed=float(values['speed']),
        speed_of_sound=float(values['speed_of_sound']),
        perturbation=(float(values['perturb_plunge']), float(values['perturb_pitch']),
                      float(values['perturb_plunge_rate']),
                      float(values['perturb_pitch_rate'])),
        pitch_limit=float(values['pitch_limit']), wake_early_us=int(values['wake_early_us']),
        max_catch_up=float(values['max_catch_up']))


def section_defaults():
    """Every section parameter's default value."""
    return defaults(SECTION_PARAMETERS)


def section_markdown_table():
    """Write the README's section_node parameter list from ``SECTION_PARAMETERS``."""
    return markdown_table(SECTION_PARAMETERS)
