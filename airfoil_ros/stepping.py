# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""One tick of the airloads node, without ROS: the node and ``replay`` both run it.

A tick (``Stepper.tick``) takes, in this order:

1. a new configuration (``RunConfig``): the model is rebuilt with the lags carried
   over; the tick's own steps still span the periods of the old rate, the new
   period applies from the next tick on;
2. a reset: the model returns to its initial condition;
3. a correction (``extrapolate``): when samples received since cover instants
   that were stepped on extrapolated inputs, the model goes back to the
   checkpoint (the state at the last instant whose inputs came from samples) and
   re-steps those instants with the true inputs. The loads published for them
   stay published; the state is the model's state of the motion again;
4. the tick's instants (``AlignedInputs.due``, or the logged instants in a
   replay), each stepped from the previous instant (a late tick steps each missed
   period at its own instant), or with topics one step of the elapsed periods.

A step whose inputs the model refuses is skipped (counted, with the reason); a
step whose state would become non-finite is undone (counted).
"""

from contextlib import nullcontext
from dataclasses import dataclass
from typing import NamedTuple, Optional

from airfoil_ros.inputs import AlignedInputs, InputConfig
from airfoil_ros.model import AirfoilParams, Model, ModelInputError, ModelState
from airfoil_ros.model.batch_stall import build_batch_model
from airfoil_ros.model.stall import build_model, StallParams
from airfoil_ros.wing import SectionInputs, WingConfig
import numpy as np

# Instants a correction re-steps at most: 1 s at 1 kHz, as long as the tick's own
# max_catch_up (1 s by default): after a longer stall the state is held anyway. An
# underrun longer than that keeps its extrapolated state (counted). Measured: 20
# instants ~0.26 ms of CPU, 100 ~1.9 ms, 300 ~3.3 ms, 1000 ~9 ms (under load 4-5).
CORRECTION_CAPACITY = 1000
# A correction longer than this re-steps in one vectorized ``advance_run``, a shorter
# one instant by instant: in the tick loop numpy's calls run cold (about 5 us each on
# the 2-core VM, 2 hot), so 20 instants cost about the same either way (doc/logging.md).
RUN_STEPS = 32
# The rates of an instant without them (first-order hold), for ``advance_run``.
_NO_RATES = (float('nan'), float('nan'))


def step_periods(interval_ns, period_ns):
    """Return the model's ``periods`` for a step of ``interval_ns`` (an int when whole).

    The instants of the stamped modes are on the tick grid, so a step spans whole
    periods, except across a rate change (old grid to new).
    """
    whole, rest = divmod(interval_ns, period_ns)
    return whole if rest == 0 and whole >= 1 else interval_ns / period_ns


@dataclass(frozen=True)
class RunConfig:
    """What a tick needs: model parameters, rate, initial condition, stall, input path.

    ``wing``: the sections stepped together (``model.batch_stall.build_batch_model``; each
    section's chord and pitch axis, the other airfoil parameters shared), or None.
    """

    airfoil: AirfoilParams
    rate_hz: float
    initial: str
    inputs: InputConfig
    stall: Optional[StallParams]
    wing: Optional[WingConfig] = None

    @property
    def period_ns(self):
        """Tick period [ns]."""
        return round(1e9 / self.rate_hz)


def build_run_model(run, dt):
    """Return the model of ``run``: ``build_model``'s, or a wing's ``build_batch_model``'s."""
    if run.wing is None:
        return build_model(run.airfoil, dt, run.initial, run.stall)
    return build_batch_model(run.airfoil, dt, run.initial, run.stall, chords=run.wing.chords,
                             pitch_axes=run.wing.pitch_axes)


def _section_inputs(run):
    """Return the wing part of the input alignment (``wing.SectionInputs``), or None."""
    if run.wing is None:
        return None
    return SectionInputs(run.wing, run.airfoil.speed_of_sound, run.inputs,
                         run.airfoil.mach_range)


class Step(NamedTuple):
    """One stepped instant: its stamp, its values and input age.

    ``values``: (alpha, q, mach, cn, cm, cc, cd, ...) floats, or for a wing the
    (fields, N) array of them, one column a section.
    """

    instant_ns: int
    values: tuple
    beyond_ns: int          # how far past the newest received sample (0: covered)


class Stepper:
    """The model and the input alignment of one run, ticked by the node or by replay.

    Parameters
    ----------
    run : RunConfig
    lock : context manager, optional
        Held while the stamped samples are read (the node's receive callbacks
        take it to push them).

    Attributes
    ----------
    counts : dict
        ``extrapolated`` instants (``extrapolated_held``: further than the limit),
        ``corrections`` and ``corrected_instants``, ``corrections_abandoned``
        (underruns longer than ``CORRECTION_CAPACITY``), ``inputs_clipped``,
        ``step_errors``, ``states_restored``.
    """

    def __init__(self, run, lock=None):
        self.run = run
        self.model = build_run_model(run, 1.0 / run.rate_hz)
        self.aligned = AlignedInputs(run.inputs, run.airfoil, _section_inputs(run)) if (
            run.inputs.stamped) else None
        self.lock = lock if lock is not None else nullcontext()
        self.period_ns = run.period_ns
        self.last_instant = None
        self.last_rates = None      # (alpha_dot, q_dot) at the last instant, or None
        self.last_step_error = None
        self.extrapolation_max_ns = 0
        self.last_beyond_ns = 0     # the last step's distance past the newest sample
        self.counts = dict.fromkeys((
            'extrapolated', 'extrapolated_held', 'corrections', 'corrected_instants',
            'corrections_abandoned', 'inputs_clipped', 'step_errors', 'states_restored'), 0)
        self._checkpoint = None     # (state, last instant, last rates) before provisional steps
        self._provisional = []      # [(instant, periods)] stepped on extrapolated inputs

    def tick(self, tick_ns, periods=1, run=None, reset=False, instants=None,
             topic_inputs=None, jumped=False):
        """Take one tick; return its steps ([Step], possibly empty).

        Parameters
        ----------
        tick_ns : int
            The tick's time on the node's clock [ns].
        periods : int
            Periods of the old rate the tick spans (1 on time).
        run : RunConfig, optional
            A new configuration taking effect at this tick.
        reset : bool
            Return the model to its initial condition first.
        jumped : bool
            The clock jumped beyond ``max_catch_up`` before this tick: the state is
            held, and the next step spans one period from it.
        instants : list of int, optional
            Stamped modes: the instants to step (replay: the logged ones); default
            ``AlignedInputs.due``.
        topic_inputs : (alpha, q, mach), optional
            ``topics`` mode: the tick's latest inputs (None: nothing to step).
        """
        elapsed_ns = self.period_ns
        new_rate = self._configure(run) if run is not None else None
        if reset or jumped:
            self.last_instant = self.last_rates = None
            self._drop_checkpoint()
        if reset:
            self.model.reset()
            if self.aligned is not None:    # a locked-out ring restarts at the next sample
                self.aligned.samples.restart_next = True
        if self.aligned is None:
            plan = [] if topic_inputs is None else [(tick_ns, (*topic_inputs, 0, False, None))]
            correction = None
        else:
            with self.lock:
                correction = self._correction_inputs(tick_ns)
                if instants is None:
                    instants = self.aligned.due(tick_ns, periods, elapsed_ns)
                inputs = self.aligned.inputs_over(instants, tick_ns) if instants else []
            plan = [(instant, given) for instant, given in zip(instants, inputs)
                    if given is not None]
        if correction is not None:
            self._correct(correction)
        steps = [step for step in (self._step(instant, given, elapsed_ns)
                                   for instant, given in plan) if step is not None]
        if new_rate is not None:
            self.model.dt = 1.0 / new_rate
        return steps

    def _configure(self, run):
        """Take ``run``; return the new rate when it changed, else None."""
        old, self.run = self.run, run
        if (run.airfoil, run.rate_hz, run.initial, run.stall, run.wing) != (
                old.airfoil, old.rate_hz, old.initial, old.stall, old.wing):
            state = self.model.state
            self.model = build_run_model(run, self.model.dt)
            try:
                self.model.state = state
            except ModelInputError:      # last Mach outside the new range: start over
                self.model.reset()
            self._drop_checkpoint()
        if self.aligned is not None:
            self.aligned.configure(run.inputs, run.airfoil, _section_inputs(run))
        self.period_ns = run.period_ns
        return run.rate_hz if run.rate_hz != old.rate_hz else None

    def _drop_checkpoint(self):
        self._checkpoint, self._provisional = None, []

    def _correction_inputs(self, tick_ns):
        """Return the true inputs of the provisional instants once a sample covers the oldest."""
        if not self._provisional:
            return None
        newest = self.aligned.newest_stamp(tick_ns)
        if newest is None or newest < self._provisional[0][0]:
            return None
        return self.aligned.inputs_over([instant for instant, _ in self._provisional], tick_ns)

    def _correct(self, inputs):
        """Re-step the provisional instants from the checkpoint with ``inputs``.

        Instants still beyond the newest sample stay provisional, with a new
        checkpoint before the first of them. The attached model re-steps only its
        lags (the loads of these instants are not published again): a long
        correction in one vectorized ``advance_run``, a short one instant by
        instant (numpy's fixed cost exceeds that of the steps there).
        """
        if any(given is None for given in inputs):
            # The samples no longer give an instant (the ring restarted after a clock
            # step, or no Mach yet): keep the extrapolated state, as a long underrun does.
            self.counts['corrections_abandoned'] += 1
            self._drop_checkpoint()
            return
        model = self.model
        published = model.state, self.last_instant, self.last_rates
        try:
            model.state = self._checkpoint[0]
            restep = (self._restep_run if isinstance(model, Model)
                      and len(inputs) > RUN_STEPS else self._restep_stepwise)
            checkpoint, provisional, last_rates = restep(inputs)
        except ModelInputError:             # the true inputs left the valid range
            model.state, self.last_instant, self.last_rates = published
            self.counts['corrections_abandoned'] += 1
            self._drop_checkpoint()
            return
        self.last_rates = last_rates
        self.counts['corrections'] += 1
        self.counts['corrected_instants'] += len(inputs) - len(provisional)
        self._checkpoint, self._provisional = checkpoint, provisional

    def _restep_stepwise(self, inputs):
        """Re-step instant by instant; return (checkpoint, provisional, last rates)."""
        _, last, last_rates = self._checkpoint
        checkpoint, provisional = None, []
        advance = self.model.lags.advance if isinstance(self.model, Model) else None
        for (instant, periods), (alpha, q, mach, beyond, _, rates) in zip(
                self._provisional, inputs):
            if beyond and checkpoint is None:
                checkpoint = (self.model.state, last, last_rates)
            if advance is None:
                self._advance(alpha, q, mach, periods, last_rates, rates)
            elif last_rates is None or rates is None:
                advance(alpha, q, mach, periods)
            else:
                advance(alpha, q, mach, periods, last_rates, rates)
            last, last_rates = instant, rates
            if beyond:
                provisional.append((instant, periods))
        return checkpoint, provisional, last_rates

    def _restep_run(self, inputs):
        """Re-step in one ``advance_run``; return (checkpoint, provisional, last rates)."""
        start, _, last_rates = self._checkpoint
        # (alpha, q, mach, periods, alpha_dot, q_dot) of each instant, NaN rates: none
        rows = np.array([(given[0], given[1], given[2], periods) + (
            given[5] if given[5] is not None else _NO_RATES)
            for (_, periods), given in zip(self._provisional, inputs)])
        rates = np.empty((len(rows) + 1, 2))
        rates[0] = last_rates if last_rates is not None and start is not None else _NO_RATES
        rates[1:] = rows[:, 4:]
        z = self.model.lags.advance_run(rows[:, 0], rows[:, 1], rows[:, 2], rows[:, 3], rates)
        covered = next((k for k, given in enumerate(inputs) if given[3]), len(inputs))
        provisional = self._provisional[covered:]
        if not provisional:
            checkpoint = None
        elif covered == 0:
            checkpoint = self._checkpoint
        else:
            before = covered - 1
            checkpoint = (ModelState(tuple(z[before].tolist()), *rows[before, :3].tolist()),
                          self._provisional[before][0], inputs[before][5])
        return checkpoint, provisional, inputs[-1][5]

    def _step(self, instant, given, elapsed_ns):
        """Step the model to ``instant``; return its Step, or None when it was refused."""
        alpha, q, mach, beyond, clipped, rates = given
        counts, model = self.counts, self.model
        last = self.last_instant
        if self.aligned is None:
            periods = 1 if last is None else max(1, round((instant - last) / elapsed_ns))
        else:
            periods = 1 if last is None else step_periods(instant - last, elapsed_ns)
        provisional = beyond > 0 and self.run.inputs.underrun_policy == 'extrapolate'
        good_state, good_rates = model.state, self.last_rates
        try:
            loads = self._advance(alpha, q, mach, periods, good_rates if last is not None
                                  else None, rates)
        except ModelInputError as error:    # held inputs left a changed valid range
            counts['step_errors'] += 1
            self.last_step_error = f'step rejected: {error}'
            return None
        self.last_step_error = None         # stepping again: the reason is gone
        # A wing: every lag enters C_N or C_M with a weight that is not zero (batch.py's
        # output rows), so finite loads are a finite state.
        if not (all(map(_finite, (*loads, *model.state.z))) if self.run.wing is None
                else np.isfinite(loads).all()):
            model.state = good_state        # never publish nor keep a poisoned state
            counts['states_restored'] += 1
            return None
        self.last_instant, self.last_rates = instant, rates
        self.last_beyond_ns = beyond
        counts['inputs_clipped'] += clipped
        if provisional:
            counts['extrapolated'] += 1
            counts['extrapolated_held'] += beyond > self.run.inputs.extrapolation_limit_ns
            self.extrapolation_max_ns = max(self.extrapolation_max_ns, beyond)
            if not self._provisional:
                self._checkpoint = (good_state, last, good_rates)
            self._provisional.append((instant, periods))
            if len(self._provisional) > CORRECTION_CAPACITY:
                counts['corrections_abandoned'] += 1
                self._drop_checkpoint()
        extra = getattr(model, 'extra_values', None)
        if self.run.wing is not None:
            rows = 3 + len(loads) + (0 if extra is None else len(extra))
            values = np.empty((rows, alpha.size))   # (fields, sections)
            values[0], values[1], values[2], values[3:3 + len(loads)] = alpha, q, mach, loads
            if extra is not None:
                values[3 + len(loads):] = extra
            return Step(instant, values, beyond)
        values = (alpha, q, mach, *loads)
        if extra is not None:
            values += tuple(extra)
        return Step(instant, values, beyond)

    def _advance(self, alpha, q, mach, periods, start_rates, end_rates):
        """Step the model: a cubic hold where both ends have rates, else first order."""
        if start_rates is None or end_rates is None or self.run.stall is not None:
            return self.model.step(alpha, q, mach, periods)
        return self.model.step(alpha, q, mach, periods, start_rates, end_rates)


def _finite(value):
    return value - value == 0.0
