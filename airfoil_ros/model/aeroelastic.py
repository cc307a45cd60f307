# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Aeroelastic typical section: coupled matrices, flutter, divergence, the DDS loop model.

Pure numpy/scipy (no ROS). Conventions of Hodges & Pierce, *Introduction to
Structural Dynamics and Aeroelasticity* (2nd ed., 2011), Ch. 5 (H&P below):

============  ========  ===============================================================
symbol        unit      meaning
============  ========  ===============================================================
b             m         semichord (the chord is c = 2b)
a             -         elastic axis a b aft of mid-chord (at (1 + a)/2 of the chord
                        from the leading edge)
e             -         mass centre e b aft of mid-chord; x_theta = e - a
mu            -         mass ratio m / (pi rho b^2)
r2            -         I_theta / (m b^2), about the elastic axis
sigma         -         omega_h / omega_theta
h             m         plunge of the elastic axis, positive DOWN (H&P)
theta         rad       pitch, nose up
L             N/m       lift, up; M: moment about the elastic axis [N m/m], nose up
============  ========  ===============================================================

States of the coupled system ``y' = A y`` (``coupled_matrices``):

============  ========  ===============================================================
state         unit      meaning
============  ========  ===============================================================
h, theta      m, rad    structural displacements
h_dot,        m/s,      their rates
theta_dot     rad/s
aero states   rad, -    Leishman-Nguyen: the eight lagged angles of ``STATE_NAMES``
                        (``matrices``); Jones: the two states of ``jones_matrices``
============  ========  ===============================================================

Structure (H&P Ch. 5, with modal viscous damping on the uncoupled modes)::

    m h''     + S theta'' + c_h h'         + k_h h         = -L
    S h''     + I theta'' + c_theta theta' + k_theta theta = M
    S = m b x_theta,  I = m b^2 r2,  k_h = m omega_h^2,  k_theta = I omega_theta^2
    c_h = 2 zeta_h m omega_h,  c_theta = 2 zeta_theta I omega_theta

The mass matrix ``m [[1, b x], [b x, b^2 r2]]`` is positive definite only for
``r2 > x_theta^2``, checked.
"""

from dataclasses import dataclass, fields, replace
import math
from typing import NamedTuple, Optional, Tuple, Union

from airfoil_ros.model.attached import AirfoilParams, matrices, ParameterError, STATE_NAMES
from airfoil_ros.model.incompressible import JONES, jones_matrices, theodorsen
import numpy as np
from scipy.linalg import expm
from scipy.optimize import brentq, linear_sum_assignment

__all__ = [
    'Divergence', 'EigenSweep', 'Flutter', 'LoopModel', 'SectionError', 'TypicalSection',
    'coupled_matrices', 'divergence', 'eigen_sweep', 'flutter', 'jones_lift_deficiency',
    'k_method_branches', 'peak_growth_rate',
    'loop_flutter_speed', 'loop_matrices', 'theodorsen_flutter',
    'quasi_steady_divergence_speed', 'simulate_section', 'structure_step',
]

STRUCTURE_STATES = ('h', 'theta', 'h_dot', 'theta_dot')
_JONES_STATES = ('jones_1', 'jones_2')
# Flutter and divergence are refined to this relative speed tolerance.
_RTOL = 1e-9
# A mode with |Im lambda| below this fraction of omega_theta counts as non-oscillatory.
_OSCILLATORY = 1e-6


class SectionError(ParameterError):
    """A typical-section parameter (or its pairing with an airfoil) is invalid."""


@dataclass(frozen=True)
class TypicalSection:
    """Two-degree-of-freedom typical section (H&P conventions, module docstring).

    Parameters
    ----------
    semichord : float
        b [m], > 0.
    a : float
        Elastic axis a b aft of mid-chord [-], inside (-1, 1).
    e : float
        Mass centre e b aft of mid-chord [-], inside (-1, 1).
    mu : float
        Mass ratio m / (pi rho b^2) [-], > 0.
    r2 : float
        Squared radius of gyration about the elastic axis, I_theta / (m b^2) [-],
        > x_theta^2 = (e - a)^2 (positive-definite mass matrix).
    sigma : float
        omega_h / omega_theta [-], > 0.
    omega_theta : float
        Uncoupled pitch frequency [rad/s], > 0.
    density : float
        Air density rho [kg/m^3], > 0.
    zeta_h, zeta_theta : float
        Viscous damping ratios of the uncoupled modes [-], in [0, 1).
    """

    semichord: float
    a: float
    e: float
    mu: float
    r2: float
    sigma: float
    omega_theta: float
    density: float
    zeta_h: float = 0.0
    zeta_theta: float = 0.0

    def __post_init__(self):
        for item in fields(self):
            value = getattr(self, item.name)
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise SectionError(f'{item.name} = {value!r}: expected a number')
            if not math.isfinite(value):
                raise SectionError(f'{item.name} = {value} is not finite')
            object.__setattr__(self, item.name, float(value))
        for name in ('semichord', 'mu', 'sigma', 'omega_theta', 'density'):
            if not getattr(self, name) > 0.0:
                raise SectionError(f'{name} = {getattr(self, name)} must be > 0')
        for name in ('a', 'e'):
            if not -1.0 < getattr(self, name) < 1.0:
                raise SectionError(f'{name} = {getattr(self, name)} is outside (-1, 1): '
                                   'the point must lie on the chord')
        for name in ('zeta_h', 'zeta_theta'):
            if not 0.0 <= getattr(self, name) < 1.0:
                raise SectionError(f'{name} = {getattr(self, name)} is outside [0, 1)')
        if not self.r2 > self.x_theta ** 2:
            raise SectionError(
                f'r2 = {self.r2} must be > x_theta^2 = (e - a)^2 = {self.x_theta ** 2:g}: '
                'otherwise the mass matrix is not positive definite')

    @property
    def x_theta(self) -> float:
        """Mass-centre offset behind the elastic axis, e - a [semichords]."""
        return self.e - self.a

    @property
    def mass(self) -> float:
        """Mass per unit span m = mu pi rho b^2 [kg/m]."""
        return self.mu * math.pi * self.density * self.semichord ** 2

    @property
    def pitch_axis(self) -> float:
        """Elastic axis as a fraction of the chord from the leading edge, (1 + a)/2."""
        return 0.5 * (1.0 + self.a)

    @property
    def reference_speed(self) -> float:
        """Speed unit of H&P's nondimensional results, b omega_theta [m/s]."""
        return self.semichord * self.omega_theta

    def structural_matrices(self) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Mass, damping and stiffness matrices of ``[h, theta]`` (module docstring).

        Returns
        -------
        M, C, K : (2, 2) ndarrays [kg/m, kg m/m; kg/(m s), ...; N/m^2, ...]
        """
        m, b = self.mass, self.semichord
        inertia = m * b * b * self.r2
        omega_h = self.sigma * self.omega_theta
        mass = np.array([[m, m * b * self.x_theta], [m * b * self.x_theta, inertia]])
        damping = np.diag([2.0 * self.zeta_h * m * omega_h,
                           2.0 * self.zeta_theta * inertia * self.omega_theta])
        stiffness = np.diag([m * omega_h ** 2, inertia * self.omega_theta ** 2])
        return mass, damping, stiffness

    @classmethod
    def from_dict(cls, values) -> 'TypicalSection':
        """Build from a mapping holding (at least) every field; other keys are ignored."""
        names = {item.name for item in fields(cls)}
        missing = sorted(names - set(values))
        if missing:
            raise SectionError(f"section parameters missing: {', '.join(missing)}")
        return cls(**{name: values[name] for name in names})


def _check_aero(section, aero):
    if isinstance(aero, AirfoilParams):
        if not math.isclose(aero.chord, 2.0 * section.semichord, rel_tol=1e-12):
            raise SectionError(
                f'airfoil chord = {aero.chord} m must equal 2 b = '
                f'{2.0 * section.semichord} m (semichord b = {section.semichord} m)')
    elif aero not in ('jones', 'theodorsen'):
        raise SectionError(f"aero = {aero!r}: expected an AirfoilParams, 'jones' or "
                           "'theodorsen'")


def _check_speed(speed):
    if not (math.isfinite(speed) and speed > 0.0):
        raise SectionError(f'speed = {speed} m/s must be a finite number > 0')


def flow_mach(aero, speed, mach=None) -> float:
    """Mach number of the analysis: ``mach`` when given (held), else V / a (matched)."""
    return float(mach) if mach is not None else speed / aero.speed_of_sound


def airfoil_at(aero, speed, mach=None) -> Tuple[AirfoilParams, float]:
    """Return the airfoil as the flow (V, M) sees it: a = V / M when the Mach number is held.

    ``matrices(params, M)`` takes the speed as ``M a``; at a held Mach number the
    speed of sound follows V (the usual fixed-Mach analysis: temperature varies).
    """
    if mach is None:
        return aero, speed / aero.speed_of_sound
    return replace(aero, speed_of_sound=speed / float(mach)), float(mach)


def kinematic_inputs(section, speed) -> np.ndarray:
    """Leishman-Nguyen inputs ``u = [alpha, q] = T [h, theta, h_dot, theta_dot]``.

    A chord point x b aft of mid-chord moves down at ``h_dot + (x - a) b theta_dot``
    (h down, theta nose up); the air meets it at the angle
    ``theta + (h_dot + (x - a) b theta_dot) / V``. At the quarter chord, x = -1/2::

        alpha = theta + h_dot / V - (a + 1/2) b theta_dot / V
        q     = theta_dot c / V = 2 b theta_dot / V

    so ``alpha + q/2`` is the three-quarter-chord angle
    ``theta + (h_dot + (1/2 - a) b theta_dot) / V`` of Theodorsen's theory.
    """
    b, a = section.semichord, section.a
    return np.array([[0.0, 1.0, 1.0 / speed, -(a + 0.5) * b / speed],
                     [0.0, 0.0, 0.0, 2.0 * b / speed]])


def load_map(section, speed) -> np.ndarray:
    """Generalized forces ``[-L, M_ea] = Q [C_N, C_M]`` at speed V [m/s].

    ``L = q_inf c C_N`` (normal force ~ lift, small angles) and the moment
    transfer from c/4 to the elastic axis, ``(a + 1/2) b`` behind it:
    ``M_ea = q_inf c^2 C_M + (a + 1/2) b L``, with ``q_inf = rho V^2 / 2``, c = 2b.
    """
    b = section.semichord
    dynamic_pressure = 0.5 * section.density * speed * speed
    return dynamic_pressure * np.array([[-2.0 * b, 0.0],
                                        [2.0 * b * b * (section.a + 0.5), 4.0 * b * b]])


def _structure_first_order(section, mass):
    """Return (A, B) of ``[h, theta, h_dot, theta_dot]' = A x + B f`` with mass ``mass``."""
    _, damping, stiffness = section.structural_matrices()
    inverse = np.linalg.inv(mass)
    a = np.zeros((4, 4))
    a[:2, 2:] = np.eye(2)
    a[2:, :2] = -inverse @ stiffness
    a[2:, 2:] = -inverse @ damping
    b = np.zeros((4, 2))
    b[2:, :] = inverse
    return a, b


def coupled_matrices(section, aero, speed, mach=None) -> Tuple[np.ndarray, Tuple[str, ...]]:
    """First-order system ``y' = A y`` of the section and its airloads at speed V.

    Parameters
    ----------
    section : TypicalSection
    aero : AirfoilParams or 'jones'
        Leishman-Nguyen (chord must equal 2b), or the incompressible Jones
        approximation of Wagner's function with Theodorsen's apparent-mass terms.
    speed : float
        Flow speed V [m/s], > 0.
    mach : None or float
        Leishman-Nguyen only. None: matched, M = V / a; a number: held while V varies.

    Returns
    -------
    A : (n, n) ndarray [1/s]
    state_names : tuple of str
        ``STRUCTURE_STATES`` followed by the aerodynamic states.
    """
    _check_aero(section, aero)
    _check_speed(speed)
    mass, _, _ = section.structural_matrices()
    kinematics = kinematic_inputs(section, speed)
    forces = load_map(section, speed)
    if isinstance(aero, AirfoilParams):
        # z' = Aa z + Ba u, [C_N, C_M] = Ca z + Da u, u = T x (no acceleration terms:
        # the noncirculatory loads are lagged states of the model).
        aa, ba, ca, da = matrices(*airfoil_at(aero, speed, mach))
        names = STRUCTURE_STATES + STATE_NAMES
        s_a, s_b = _structure_first_order(section, mass)
        n = 4 + aa.shape[0]
        system = np.zeros((n, n))
        system[:4, :4] = s_a + s_b @ forces @ da @ kinematics
        system[:4, 4:] = s_b @ forces @ ca
        system[4:, :4] = ba @ kinematics
        system[4:, 4:] = aa
        return system, names
    if aero == 'theodorsen':
        raise SectionError("aero = 'theodorsen' has no state space: it is solved in the "
                           'frequency domain (flutter only)')
    return _jones_matrices(section, speed, mass, forces), STRUCTURE_STATES + _JONES_STATES


def _jones_matrices(section, speed, mass, forces):
    # Theodorsen's loads (H&P Ch. 5), the circulatory part through Jones:
    #   L = q c C_Nc + pi rho b^2 (h'' + V theta' - b a theta'')
    #   M = (a + 1/2) b q c C_Nc
    #       + pi rho b^2 (b a h'' - V b (1/2 - a) theta' - b^2 (1/8 + a^2) theta'')
    # C_Nc = Jones(alpha_34), alpha_34 = theta + (h' + (1/2 - a) b theta') / V.
    # The apparent mass joins the structural mass, the V theta' terms its damping.
    b, a, rho = section.semichord, section.a, section.density
    apparent = math.pi * rho * b * b
    added_mass = apparent * np.array([[1.0, -b * a], [-b * a, b * b * (0.125 + a * a)]])
    added_damping = apparent * speed * np.array([[0.0, 1.0], [0.0, b * (0.5 - a)]])
    aj, bj, cj, dj = jones_matrices(speed, 2.0 * b)
    three_quarter = np.array([[0.0, 1.0, 1.0 / speed, (0.5 - a) * b / speed]])
    s_a, s_b = _structure_first_order(section, mass + added_mass)
    s_a[2:, 2:] -= s_b[2:, :] @ added_damping
    lift_column = forces[:, :1]                  # C_Nc acts at c/4: the C_N column of Q
    system = np.zeros((6, 6))
    system[:4, :4] = s_a + s_b @ lift_column @ dj @ three_quarter
    system[:4, 4:] = s_b @ lift_column @ cj
    system[4:, :4] = bj @ three_quarter
    system[4:, 4:] = aj
    return system


def _wind_off_modes(section):
    """Eigenvalues of the structure alone (upper half plane), plunge-like first."""
    mass, _, _ = section.structural_matrices()
    s_a, _ = _structure_first_order(section, mass)
    values = np.linalg.eigvals(s_a)
    values = values[values.imag >= 0]
    return values[np.argsort(values.imag)]


class EigenSweep(NamedTuple):
    """Structural modes against speed (``eigen_sweep``).

    Attributes
    ----------
    speed : (n,) ndarray [m/s]
    eigenvalue : (n, 2) complex ndarray [1/s]; column 0 starts as the plunge mode
    frequency : (n, 2) ndarray, Im(lambda) [rad/s]
    damping : (n, 2) ndarray, damping ratio -Re(lambda)/|lambda| [-]
    mach : (n,) ndarray, or None for the incompressible models
    """

    speed: np.ndarray
    eigenvalue: np.ndarray
    frequency: np.ndarray
    damping: np.ndarray
    mach: Optional[np.ndarray]


MODE_NAMES = ('plunge', 'pitch')


def eigen_sweep(section, aero, speeds, mach=None) -> 'EigenSweep':
    """Frequencies and damping of the two structural modes against speed.

    Modes are tracked across the sweep: at each speed the upper-half-plane
    eigenvalues nearest (in total distance) to the modes of the previous speed,
    starting from the wind-off structure. Keep the speed steps small near
    coalescences. ``speeds`` must increase.
    """
    speeds = np.asarray(speeds, dtype=float)
    if speeds.ndim != 1 or speeds.size < 1 or np.any(np.diff(speeds) <= 0):
        raise SectionError('speeds must be a strictly increasing 1-D array')
    previous = _wind_off_modes(section)
    tracked = np.empty((speeds.size, 2), dtype=complex)
    for i, speed in enumerate(speeds):
        system, _ = coupled_matrices(section, aero, speed, mach)
        values = np.linalg.eigvals(system)
        candidates = values[values.imag >= 0]
        cost = np.abs(previous[:, None] - candidates[None, :])
        rows, columns = linear_sum_assignment(cost)
        tracked[i, rows] = candidates[columns]
        previous = tracked[i]
    machs = None
    if isinstance(aero, AirfoilParams):
        machs = np.array([flow_mach(aero, v, mach) for v in speeds])
    return EigenSweep(speeds, tracked, tracked.imag, -tracked.real / np.abs(tracked), machs)


class Flutter(NamedTuple):
    """A flutter point, or none found up to ``highest_speed`` (then speed is None).

    Attributes
    ----------
    speed : float or None, U_F [m/s]
    frequency : float or None, omega_F [rad/s]
    mach : float or None, M at flutter (None: incompressible)
    reduced_frequency : float or None, k = omega_F b / U_F
    mode : str or None, the structural mode that goes unstable ('plunge' or 'pitch')
    highest_speed : float, the top of the speeds searched [m/s]
    stable_from : float, the lowest speed searched where every mode is damped [m/s]:
        above the first speed searched when the section is unstable at low speed
        (Leishman-Nguyen at low Mach and k above about 0.7: its lagged pitch-rate
        moment loses the pitch damping that Theodorsen's theory has)
    """

    speed: Optional[float]
    frequency: Optional[float]
    mach: Optional[float]
    reduced_frequency: Optional[float]
    mode: Optional[str]
    highest_speed: float
    stable_from: Optional[float] = None


class Divergence(NamedTuple):
    """A divergence speed (a real eigenvalue through zero), or None up to highest_speed."""

    speed: Optional[float]
    mach: Optional[float]
    highest_speed: float


def default_speeds(section, aero, mach=None, points=240) -> np.ndarray:
    """Search grid: 0.05 to 6 b omega_theta, capped inside the airfoil's Mach range."""
    low, high = 0.05 * section.reference_speed, 6.0 * section.reference_speed
    if isinstance(aero, AirfoilParams) and mach is None:
        mach_low, mach_high = aero.mach_range
        low = max(low, max(mach_low, 1e-3) * aero.speed_of_sound * 1.000001)
        high = min(high, min(mach_high, 0.95) * aero.speed_of_sound * 0.999999)
    if not high > low:
        raise SectionError(f'no speed to search: {low:g} to {high:g} m/s')
    return np.linspace(low, high, points)


def _growth(section, aero, speed, mach):
    """Largest real part of the oscillatory eigenvalues [1/s]."""
    system, _ = coupled_matrices(section, aero, speed, mach)
    values = np.linalg.eigvals(system)
    oscillatory = values[np.abs(values.imag) > _OSCILLATORY * section.omega_theta]
    return float(np.max(oscillatory.real))


def flutter(section, aero, mach=None, speeds=None) -> 'Flutter':
    """Lowest speed where a structural mode's damping crosses zero (damped to growing).

    Searched from the lowest speed where every mode is damped. Bracketed on
    ``eigen_sweep`` of ``speeds`` (default ``default_speeds``), then refined by
    Brent's method on the largest real part of the oscillatory eigenvalues to a
    relative tolerance of 1e-9. ``aero='theodorsen'`` solves
    the same problem in the frequency domain (``theodorsen_flutter``).

    Parameters
    ----------
    section : TypicalSection
    aero : AirfoilParams, 'jones' or 'theodorsen'
        The airloads: the Leishman-Nguyen model (its chord must be 2 b),
        Jones's incompressible state space, or Theodorsen's exact C(k).
    mach : float, optional
        Hold the Mach number (default: M = V / a at each speed).
    speeds : array_like, optional
        Speeds to search [m/s] (default ``default_speeds``).

    Returns
    -------
    Flutter

    Examples
    --------
    Hodges & Pierce's section (a = -1/5, e = -1/10, mu = 20, r^2 = 6/25,
    sigma = 2/5), whose flutter speed they quote near 2.17 b omega_theta:

    >>> section = TypicalSection(semichord=0.15, a=-0.2, e=-0.1, mu=20.0, r2=0.24,
    ...                          sigma=0.4, omega_theta=100.0, density=1.225)
    >>> for aero in ('theodorsen', 'jones', AirfoilParams(chord=0.3)):
    ...     point = flutter(section, aero)
    ...     print(round(point.speed / section.reference_speed, 4), point.mode,
    ...           round(point.reduced_frequency, 4))
    2.1839 pitch 0.2972
    2.1704 pitch 0.2969
    2.2213 pitch 0.2893
    """
    _check_aero(section, aero)
    if aero == 'theodorsen':
        return theodorsen_flutter(section)
    speeds = default_speeds(section, aero, mach) if speeds is None else np.asarray(speeds)
    sweep = eigen_sweep(section, aero, speeds, mach)
    unstable = (sweep.eigenvalue.real > 0).any(axis=1)
    stable = np.nonzero(~unstable)[0]
    if stable.size == 0:
        raise SectionError(f'no speed searched ({speeds[0]:g} to {speeds[-1]:g} m/s) is stable')
    start = stable[0]
    crossings = start + np.nonzero(unstable[start:])[0]
    if crossings.size == 0:
        return Flutter(None, None, None, None, None, float(speeds[-1]), float(speeds[start]))
    i = crossings[0]
    mode = MODE_NAMES[int(np.argmax(sweep.eigenvalue[i].real))]
    speed = brentq(lambda v: _growth(section, aero, v, mach), speeds[i - 1], speeds[i],
                   xtol=1e-12, rtol=_RTOL)
    system, _ = coupled_matrices(section, aero, speed, mach)
    values = np.linalg.eigvals(system)
    values = values[values.imag > _OSCILLATORY * section.omega_theta]
    frequency = float(values[np.argmax(values.real)].imag)
    flutter_mach = flow_mach(aero, speed, mach) if isinstance(aero, AirfoilParams) else None
    return Flutter(float(speed), frequency, flutter_mach,
                   frequency * section.semichord / speed, mode, float(speeds[-1]),
                   float(speeds[start]))


def divergence(section, aero, mach=None, speeds=None) -> 'Divergence':
    """Lowest speed where a real eigenvalue crosses zero (static divergence).

    A real eigenvalue through zero changes the sign of det(A); the crossing is
    bracketed on ``speeds`` and refined to 1e-9 relative.
    """
    _check_aero(section, aero)
    if aero == 'theodorsen':
        raise SectionError("aero = 'theodorsen': divergence is static, use 'jones' or "
                           'quasi_steady_divergence_speed')
    speeds = default_speeds(section, aero, mach) if speeds is None else np.asarray(speeds)

    scale = np.linalg.slogdet(coupled_matrices(section, aero, speeds[0], mach)[0])[1]

    def determinant(speed):
        # det(A) scaled by its magnitude at the first speed (it spans many decades).
        sign, log = np.linalg.slogdet(coupled_matrices(section, aero, speed, mach)[0])
        return sign * math.exp(log - scale)

    signs = np.array([np.sign(determinant(v)) for v in speeds])
    changes = np.nonzero(signs[1:] != signs[0])[0]
    if changes.size == 0:
        return Divergence(None, None, float(speeds[-1]))
    i = changes[0] + 1
    speed = brentq(determinant, speeds[i - 1], speeds[i], xtol=1e-12, rtol=_RTOL)
    return Divergence(float(speed), flow_mach(aero, speed, mach)
                      if isinstance(aero, AirfoilParams) else None, float(speeds[-1]))


def quasi_steady_divergence_speed(section, lift_slope=2.0 * math.pi) -> float:
    """Return the closed-form U_D for a quasi-steady lift ``L = q c C_La theta`` at c/4.

    The typical section's static divergence (H&P Ch. 5): torsion balances the
    lift's moment about the elastic axis, (a + 1/2) b behind c/4:
    ``k_theta = q_D c C_La (a + 1/2) b``, so
    ``U_D / (b omega_theta) = sqrt(2 pi mu r2 / (C_La (1 + 2a)))``; only for a > -1/2.
    """
    if not section.a > -0.5:
        raise SectionError(f'a = {section.a} must be > -1/2 (elastic axis behind c/4) '
                           'for divergence')
    return section.reference_speed * math.sqrt(
        2.0 * math.pi * section.mu * section.r2 / (lift_slope * (1.0 + 2.0 * section.a)))


def theodorsen_flutter(section, reduced_frequencies=None, lift_deficiency=theodorsen) -> 'Flutter':
    """Flutter by the k method with Theodorsen's exact C(k) (H&P Ch. 5).

    For harmonic motion ``[h, theta] e^{i omega t}`` at reduced frequency
    ``k = omega b / V`` the loads of Theodorsen's theory are ``omega^2 A(k) x``
    (every term scales as omega^2 once V = omega b / k). With an artificial
    structural damping g on the stiffness, ``(1 + i g) K x = omega^2 (M + A(k)) x``:
    an eigenproblem in ``lambda = (1 + i g) / omega^2``. Flutter is the lowest
    speed where a branch's g crosses zero from below; the crossing is refined in
    k by Brent's method to 1e-9 relative. Only valid without viscous damping.

    ``lift_deficiency`` is C(k): Theodorsen's exact function by default; Jones's
    approximation in its place must reproduce ``flutter(section, 'jones')``.
    """
    if section.zeta_h or section.zeta_theta:
        raise SectionError(f'the k method solves the undamped section: zeta_h = '
                           f'{section.zeta_h}, zeta_theta = {section.zeta_theta} must be 0')
    k = (np.geomspace(4.0, 0.01, 600) if reduced_frequencies is None
         else np.asarray(reduced_frequencies, dtype=float))
    speed, damping, _ = k_method_branches(section, k, lift_deficiency)
    for i in range(1, k.size):
        for j in range(2):
            if damping[i - 1, j] < 0.0 <= damping[i, j]:
                k_f = brentq(lambda kk: _k_method_roots(section, kk, lift_deficiency)[j][1],
                             k[i], k[i - 1], xtol=1e-14, rtol=_RTOL)
                v_f, _, omega_f = _k_method_roots(section, k_f, lift_deficiency)[j]
                return Flutter(float(v_f), float(omega_f), None, float(k_f),
                               MODE_NAMES[j], float(speed[-1].max()))
    return Flutter(None, None, None, None, None, float(speed[-1].max()))


def k_method_branches(section, reduced_frequencies, lift_deficiency=theodorsen
                      ) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Both k-method branches at each k: speed [m/s], required g [-], omega [rad/s].

    Returns
    -------
    speed, g, omega : (n, 2) ndarrays, the branches ordered by frequency at each k
    """
    roots = np.array([_k_method_roots(section, k, lift_deficiency)
                      for k in np.asarray(reduced_frequencies, dtype=float)])
    return roots[..., 0], roots[..., 1], roots[..., 2]


def jones_lift_deficiency(k) -> Union[complex, np.ndarray]:
    """C(k) of Jones's approximation: ``1 - A1 k / (k - i b1) - A2 k / (k - i b2)``.

    The Laplace transform of ``phi(s) = 1 - sum A_i exp(-b_i s)`` at ``p = i k``,
    times p: ``phi(0) + sum A_i b_i / (b_i + i k)``.
    """
    a1, b1, a2, b2 = JONES
    k = np.asarray(k, dtype=float)
    return 1.0 - a1 * k / (k - 1j * b1) - a2 * k / (k - 1j * b2)


def _theodorsen_matrix(section, k, lift_deficiency):
    """Return A(k), Theodorsen's loads [-L, M] per omega^2 at V = omega b / k (H&P Ch. 5)."""
    b, a, rho = section.semichord, section.a, section.density
    c_k = complex(lift_deficiency(k))
    apparent = math.pi * rho * b * b
    # Circulatory lift 2 pi rho V b C (s h + V theta + (1/2 - a) b s theta), s = i omega:
    circ_h = 2.0 * apparent * c_k * 1j / k
    circ_theta = 2.0 * apparent * c_k * (b / k) * (1.0 / k + 1j * (0.5 - a))
    # Apparent mass pi rho b^2 (s^2 h + V s theta - b a s^2 theta), over omega^2:
    lift_h = circ_h - apparent
    lift_theta = circ_theta + apparent * (1j * b / k + b * a)
    moment_h = (a + 0.5) * b * circ_h - apparent * b * a
    moment_theta = ((a + 0.5) * b * circ_theta
                    + apparent * (-1j * b * b * (0.5 - a) / k + b * b * (0.125 + a * a)))
    return np.array([[-lift_h, -lift_theta], [moment_h, moment_theta]])


def _k_method_roots(section, k, lift_deficiency):
    """Both branches at k as (V [m/s], g [-], omega [rad/s]), ordered by frequency."""
    mass, _, stiffness = section.structural_matrices()
    loads = _theodorsen_matrix(section, k, lift_deficiency)
    values = np.linalg.eigvals(np.linalg.solve(stiffness, mass + loads))
    roots = []
    for value in values:
        omega = 1.0 / math.sqrt(value.real) if value.real > 0 else math.nan
        roots.append((omega * section.semichord / k, value.imag / value.real, omega))
    return sorted(roots, key=lambda root: root[2])


def simulate_section(section, aero, speed, t, y0, mach=None) -> Tuple[np.ndarray, Tuple[str, ...]]:
    """Exact free response ``y(t) = expm(A t) y0`` of the coupled system.

    Parameters
    ----------
    t : array_like
        Times [s] from the initial state, increasing, t[0] >= 0.
    y0 : array_like
        Initial state: the full state, or the 4 structural states (aero states zero).

    Returns
    -------
    y : (len(t), n) ndarray
    state_names : tuple of str
    """
    system, names = coupled_matrices(section, aero, speed, mach)
    t = np.asarray(t, dtype=float)
    y0 = np.asarray(y0, dtype=float)
    if y0.size == 4:
        y0 = np.concatenate([y0, np.zeros(system.shape[0] - 4)])
    if y0.shape != (system.shape[0],):
        raise SectionError(f'y0 has {y0.size} values: expected 4 or {system.shape[0]}')
    steps = np.diff(t)
    if np.any(steps < 0) or t[0] < 0:
        raise SectionError('t must be increasing from t[0] >= 0')
    out = np.empty((t.size, y0.size))
    state = expm(system * t[0]) @ y0
    out[0] = state
    uniform = steps.size and np.allclose(steps, steps[0], rtol=1e-12, atol=0)
    transition = expm(system * steps[0]) if uniform else None
    for i, step in enumerate(steps, start=1):
        state = (transition if uniform else expm(system * step)) @ state
        out[i] = state
    return out, names


def peak_growth_rate(t, signal, after=-math.inf) -> float:
    """Exponential growth rate [1/s] of an oscillation: a line through log(peak) vs time.

    Uses the positive local maxima of ``signal`` at times after ``after`` [s].
    Returns NaN with fewer than two such peaks.
    """
    t, signal = np.asarray(t, dtype=float), np.asarray(signal, dtype=float)
    inner = signal[1:-1]
    peaks = np.nonzero((inner > signal[:-2]) & (inner >= signal[2:]) & (inner > 0))[0] + 1
    peaks = peaks[t[peaks] > after]
    if peaks.size < 2:
        return math.nan
    slope, _ = np.polyfit(t[peaks], np.log(signal[peaks]), 1)
    return float(slope)


def _zero_order_hold(a, b, h):
    """Exact (Phi, Gamma) of ``x' = A x + B u`` over h with u held: expm of [[A, B], [0, 0]]."""
    n, m = b.shape
    block = np.zeros((n + m, n + m))
    block[:n, :n], block[:n, n:] = a * h, b * h
    exponential = expm(block)
    return exponential[:n, :n], exponential[:n, n:]


def _first_order_hold(a, b, h):
    """Exact (Phi, P, R) of ``z' = A z + B u`` with u linear from u0 to u1 over h.

    ``z1 = Phi z0 + P u0 + R u1`` from the exponential of
    ``[[A h, B h, 0], [0, 0, I], [0, 0, 0]]`` (the ramp's integral).
    """
    n, m = b.shape
    block = np.zeros((n + 2 * m, n + 2 * m))
    block[:n, :n], block[:n, n:n + m] = a * h, b * h
    block[n:n + m, n + m:] = np.eye(m)
    exponential = expm(block)
    phi, gamma1, gamma2 = (exponential[:n, :n], exponential[:n, n:n + m],
                           exponential[:n, n + m:])
    return phi, gamma1 - gamma2, gamma2


def structure_step(section, speed, rate_hz) -> Tuple[np.ndarray, np.ndarray]:
    """Exact step of the structure with the load coefficients held over 1/rate_hz.

    ``x_{n+1} = Phi x_n + Gamma [C_N, C_M]`` for ``x = [h, theta, h_dot, theta_dot]``,
    the loads ``[-L, M_ea] = load_map [C_N, C_M]`` constant across the step (zero-order
    hold: the section_node's integration).

    Returns
    -------
    Phi : (4, 4) ndarray, Gamma : (4, 2) ndarray
    """
    _check_speed(speed)
    if not (math.isfinite(rate_hz) and rate_hz > 0):
        raise SectionError(f'rate_hz = {rate_hz} must be a finite number > 0')
    mass, _, _ = section.structural_matrices()
    s_a, s_b = _structure_first_order(section, mass)
    return _zero_order_hold(s_a, s_b @ load_map(section, speed), 1.0 / rate_hz)


class LoopModel(NamedTuple):
    """The DDS loop as it runs, ``X_{n+1} = Phi X_n`` (``loop_matrices``).

    Attributes
    ----------
    transition : (N, N) ndarray, Phi
    state_names : tuple of str; X = [x_n, z_{n-d}, x_{n-1}, ..., x_{n-d}]
    rate_hz : float
    delay_ticks : int
    """

    transition: np.ndarray
    state_names: tuple
    rate_hz: float
    delay_ticks: int

    def growth_rates(self) -> np.ndarray:
        """Continuous-equivalent growth rates ln|mu| * rate_hz [1/s] of the nonzero eigenvalues."""
        magnitudes = np.abs(np.linalg.eigvals(self.transition))
        return np.log(magnitudes[magnitudes > 0]) * self.rate_hz

    def growth_rate(self) -> float:
        """Return the largest continuous-equivalent growth rate [1/s]."""
        return float(np.max(self.growth_rates()))


def loop_matrices(section, aero, speed, rate_hz, delay_ticks, mach=None) -> 'LoopModel':
    """Discrete model of section_node + airloads_node as they run, one tick a step.

    Tick n of ``section_node`` advances the structure over [t_{n-1}, t_n] with the
    newest loads held (``structure_step``) and publishes ``x_n`` stamped t_n.
    ``airloads_node`` (joint_states input, ``input_delay = d / rate_hz``) evaluates
    the joints at t_n - d T: it steps the Leishman-Nguyen lags exactly with the
    inputs linear between samples (first-order hold, ``Model.step``) and
    publishes ``L_{n-d} = C z_{n-d} + D u_{n-d}``, which the section uses at tick
    n + 1. So, with d = ``delay_ticks``::

        x_{n+1}     = Phi_s x_n + Gamma_s (C z_{n-d} + D T x_{n-d})
        z_{n+1-d}   = E z_{n-d} + P T x_{n-d} + R T x_{n+1-d}

    and the state ``X_n = [x_n, z_{n-d}, x_{n-1}, ..., x_{n-d}]``. d = 0 means
    the airloads tick sees the joint state of the same tick (loop delay one tick).

    Parameters
    ----------
    aero : AirfoilParams
        The airloads node's model (its chord must equal 2b).
    rate_hz : float
        Both nodes' tick rate [Hz].
    delay_ticks : int
        d >= 0.
    mach : None or float
        The Mach number airloads_node runs at: None = the section's V / a (what
        section_node publishes on ``mach``); a number = airloads_node's ``mach``
        parameter (its model then takes the speed as M a).
    """
    _check_aero(section, aero)
    if not isinstance(aero, AirfoilParams):
        raise SectionError(f'aero = {aero!r}: the loop runs the Leishman-Nguyen model, '
                           'expected an AirfoilParams')
    if isinstance(delay_ticks, bool) or not isinstance(delay_ticks, int) or delay_ticks < 0:
        raise SectionError(f'delay_ticks = {delay_ticks!r} must be an integer >= 0')
    phi_s, gamma_s = structure_step(section, speed, rate_hz)
    aa, ba, ca, da = matrices(aero, flow_mach(aero, speed, mach))
    kinematics = kinematic_inputs(section, speed)
    phi_a, p_a, r_a = _first_order_hold(aa, ba, 1.0 / rate_hz)
    d, na = delay_ticks, aa.shape[0]
    size = 4 + na + 4 * d
    x_new = np.zeros((4, size))                 # x_{n+1} as a row block over X_n
    x_delayed = np.zeros((4, size))             # x_{n-d}
    x_delayed[:, _x_slice(d, na, d) if d else slice(0, 4)] = np.eye(4)
    x_new[:, :4] = phi_s
    x_new[:, 4:4 + na] = gamma_s @ ca
    x_new += gamma_s @ da @ kinematics @ x_delayed
    # x_{n+1-d}: the newest state for d = 0, otherwise x_{n-d+1} from the history.
    x_next_input = x_new if d == 0 else np.zeros((4, size))
    if d == 1:
        x_next_input[:, :4] = np.eye(4)
    elif d > 1:
        x_next_input[:, _x_slice(d - 1, na, d)] = np.eye(4)
    transition = np.zeros((size, size))
    transition[:4] = x_new
    transition[4:4 + na, 4:4 + na] = phi_a
    transition[4:4 + na] += p_a @ kinematics @ x_delayed + r_a @ kinematics @ x_next_input
    if d:
        transition[4 + na:8 + na, :4] = np.eye(4)           # x_n becomes x_{(n+1)-1}
        for lag in range(2, d + 1):                         # shift the older states
            transition[_x_slice(lag, na, d), _x_slice(lag - 1, na, d)] = np.eye(4)
    names = (STRUCTURE_STATES + STATE_NAMES
             + tuple(f'{name}[-{lag}]' for lag in range(1, d + 1) for name in STRUCTURE_STATES))
    return LoopModel(transition, names, float(rate_hz), d)


def _x_slice(lag, na, d):
    """Columns of x_{n-lag} (1 <= lag <= d) in X_n."""
    start = 4 + na + 4 * (lag - 1)
    return slice(start, start + 4)


def loop_flutter_speed(section, aero, rate_hz, delay_ticks, mach=None,
                       speeds=None) -> Optional[float]:
    """Lowest speed where the loop's largest growth rate crosses zero [m/s], or None.

    Bracketed on ``speeds`` (default ``default_speeds``), refined to 1e-9 relative.
    """
    speeds = default_speeds(section, aero, mach) if speeds is None else np.asarray(speeds)

    def growth(speed):
        return loop_matrices(section, aero, speed, rate_hz, delay_ticks, mach).growth_rate()

    previous = growth(speeds[0])
    if previous > 0:
        raise SectionError(f'the loop is already unstable at {speeds[0]} m/s')
    for low, high in zip(speeds, speeds[1:]):
        current = growth(high)
        if current > 0:
            return float(brentq(growth, low, high, xtol=1e-12, rtol=_RTOL))
    return None
