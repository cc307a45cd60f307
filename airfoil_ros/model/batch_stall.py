# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The stall model of N sections (a wing by strip theory): one ``StallModel`` a section.

Pure numpy (no ROS). Each section is ``stall.StallModel`` with its own
``AirfoilParams`` (chord...), the shared ``StallParams`` (the table and the time
constants) and its own Mach; the sections do not interact. States, as
``StallModel``'s for each section:

==========  ======  ================================================
array       shape   meaning
==========  ======  ================================================
z           (N, 8)  the eight attached lags of each section
alpha       (N,)    angle of attack at the last instant [rad]
q           (N,)    nondimensional pitch rate [-]
mach        (N,)    Mach number [-]
cn_prime    (N,)    C_N' (leading-edge pressure lag) [-]
f_lagged    (N,)    f'' (boundary-layer lagged separation point) [-]
cn_vortex   (N,)    C_N^v (vortex lift) [-]
tau_v       (N,)    vortex time since stall onset [semichords]
f_moment    (N,)    f_m (separation point of the moment) [-]
stall_mem.  (N,)    ``stall_memory``: 1 after a stall onset until the section
                    pitches away from alpha0 unstalled, else 0 (S29; None: 0)
==========  ======  ================================================

Not vectorized: the stall model branches on each section's own state at every
step (stalled or not, the vortex fed or not, separating or reattaching: the
time-constant factors of (S18), (S19) of ``doc/dynamic_stall.md``) and reads the
static polar at each section's own f''; one array form would have to reproduce
every branch of ``stall.py`` outside it. So each section is its own
``StallModel``, stepped in turn, and equals it exactly (the same code); the cost
is N ``StallModel.step`` calls (``python -m airfoil_ros.tools.bench.batch``).
"""

from typing import NamedTuple, Optional, Union

from airfoil_ros.model.attached import (
    Airloads, check_initial, check_periods, ModelInputError, ParameterError,
)
from airfoil_ros.model.batch import (
    _as_sections, _first_bad, BatchModel, Sections, state_lags,
)
from airfoil_ros.model.stall import STALL_STATE_NAMES, StallModel, StallParams, StallState
import numpy as np

__all__ = ['BatchStallModel', 'BatchStallState', 'build_batch_model']


class BatchStallState(NamedTuple):
    """What ``BatchStallModel`` carries between steps (arrays as in the module's table)."""

    z: np.ndarray
    alpha: np.ndarray
    q: np.ndarray
    mach: np.ndarray
    cn_prime: np.ndarray
    f_lagged: np.ndarray
    cn_vortex: np.ndarray
    tau_v: np.ndarray
    f_moment: np.ndarray
    stall_memory: Optional[np.ndarray] = None


def build_batch_model(params, dt, initial='steady', stall=None, chords=None,
                      pitch_axes=None):
    """Return the model of N sections: ``BatchModel``, or ``BatchStallModel`` with ``stall``.

    The one place a wing's model is built (as ``stall.build_model`` for one
    section), so a wing run replays with the model it ran.
    """
    if stall is None:
        return BatchModel(params, dt, initial, chords=chords, pitch_axes=pitch_axes)
    return BatchStallModel(params, stall, dt, initial, chords=chords, pitch_axes=pitch_axes)


class BatchStallModel(Sections):
    """The stall model of N independent sections, with ``BatchModel``'s interface.

    Parameters
    ----------
    params : AirfoilParams or sequence of N AirfoilParams
        Shared, or one a section (``batch.section_params``).
    stall : StallParams
        Shared by every section.
    dt : float
        Step [s], > 0.
    initial : {'steady', 'rest'}
        As ``StallModel``'s, for every section.
    count, chords, pitch_axes
        As ``BatchModel``'s.

    Examples
    --------
    >>> from pathlib import Path
    >>> import airfoil_ros
    >>> from airfoil_ros.model import AirfoilParams
    >>> from airfoil_ros.model.stall import load_stall_params
    >>> table = Path(airfoil_ros.__file__).parents[1] / 'config/airfoils/naca0012.yaml'
    >>> wing = BatchStallModel(AirfoilParams(), load_stall_params(table), 0.001,
    ...                        chords=[0.4, 0.3, 0.2])
    >>> loads = wing.step([0.05, 0.1, 0.3], 0.0, 0.3)
    >>> bool(loads.cn[2] < 2 * np.pi * 0.3)         # separated at 17 deg
    True
    >>> wing.extra_values.shape                     # f'', C_N^v of each section
    (2, 3)
    """

    def __init__(self, params, stall, dt: float, initial: str = 'steady',
                 count: Optional[int] = None, chords=None, pitch_axes=None):
        if not isinstance(stall, StallParams):
            raise ParameterError(f'stall = {stall!r}: expected a StallParams')
        check_initial(initial)
        super().__init__(params, count, chords, pitch_axes)
        self.stall = stall
        self.initial = initial
        self.models = [StallModel(section, stall, dt, initial) for section in self.sections]
        self._mach_given = self._mach_list = None

    @property
    def dt(self) -> float:
        """Step [s] of every section."""
        return self.models[0].dt

    @dt.setter
    def dt(self, value):
        for model in self.models:
            model.dt = value

    @property
    def onsets(self) -> int:
        """Stall onsets so far, summed over the sections (``StallModel.onsets``)."""
        return sum(model.onsets for model in self.models)

    @property
    def stalled(self) -> np.ndarray:
        """Whether each section's C_N' is beyond its critical C_N now, (N,) bool."""
        return np.array([model.stalled for model in self.models])

    @property
    def extra_values(self) -> np.ndarray:
        """(2, N): f'' and C_N^v of each section now (``stall.STALL_FIELDS``)."""
        return np.array([model.extra_values for model in self.models]).T

    def reset(self) -> None:
        """Forget the state: the next ``step`` sets it again from ``initial``."""
        for model in self.models:
            model.reset()

    @property
    def state(self) -> Optional[BatchStallState]:
        """State (a BatchStallState of new arrays), or None before the first step."""
        states = [model.state for model in self.models]
        if states[0] is None:
            return None
        columns = np.array([state[1:] for state in states]).T
        return BatchStallState(np.array([state.z for state in states]), *columns)

    @state.setter
    def state(self, value):
        if value is None:
            self.reset()
            return
        n = self.count
        z = state_lags(value, n)
        columns = [_as_sections(name, getattr(value, name), n)
                   for name in ('alpha', 'q', 'mach') + STALL_STATE_NAMES]
        names = ('alpha', 'q', 'mach') + STALL_STATE_NAMES
        if value.stall_memory is not None:                     # (S29); None: StallState's 0
            names += ('stall_memory',)
            columns.append(_as_sections('stall_memory', value.stall_memory, n))
        before = [model.state for model in self.models]
        index = 0
        try:
            for index, model in enumerate(self.models):
                model.state = StallState(tuple(z[index]), **{
                    name: float(c[index]) for name, c in zip(names, columns)})
        except ModelInputError as error:
            for model, state in zip(self.models, before):
                model.state = state
            raise ModelInputError(f'section {index}: {error}') from None

    def _checked_mach(self, mach):
        """Return the Mach of each section as floats; ModelInputError naming the first bad."""
        if isinstance(mach, float) and mach == self._mach_given:
            return self._mach_list
        values = _as_sections('mach', mach, self.count)
        for index, (section, value) in enumerate(zip(self.sections, values.tolist())):
            reason = self.stall.mach_error(section, value)
            if reason is not None:
                raise ModelInputError(f'section {index}: {reason}')
        self._mach_list = values.tolist()
        self._mach_given = mach if isinstance(mach, float) else None
        return self._mach_list

    def step(self, alpha, q, mach, periods: Union[int, float] = 1) -> Airloads:
        """Advance every section ``periods * dt`` to the new inputs; return their loads.

        Parameters
        ----------
        alpha, q, mach : (N,) array_like or float
            As ``BatchModel.step``'s.
        periods : int or float
            As ``StallModel.step``'s.

        Returns
        -------
        Airloads of (N,) arrays. The first call only sets the state.

        Raises
        ------
        ModelInputError
            A non-finite input or a Mach out of a section's range (named by
            index), checked for every section before any steps: the state is
            unchanged.
        """
        n = self.count
        alpha = _as_sections('alpha', alpha, n)
        q = _as_sections('q', q, n)
        for name, values in (('alpha', alpha), ('q', q)):
            if not np.isfinite(values).all():
                raise _first_bad(name, values)
        machs = self._checked_mach(mach)
        check_periods(periods)
        loads = [model.step(a, b, m, periods) for model, a, b, m in
                 zip(self.models, alpha.tolist(), q.tolist(), machs)]
        return Airloads(*np.array(loads).T)
