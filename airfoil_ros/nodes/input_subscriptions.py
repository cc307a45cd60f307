# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The airloads node's input path: subscriptions, validation, latches and aligned samples.

``input_mode`` chooses what the node listens to:

- ``topics``: ``std_msgs/Float64`` on ``alpha``, ``q``, ``mach``; each tick takes the
  latest valid value of each (unstamped).
- ``stamped``: ``sensor_msgs/JointState`` on ``inputs``, names ``alpha``, ``mach``, ``q``
  (``q`` optional with ``q_source:=derivative``), stamped with the sample instant.
- ``joint_states``: ros2_control ``joint_states`` (pitch and optional plunge joint) and
  the Mach number from the ``mach`` topic or the ``mach`` parameter.

Stamped samples go into the node's ``stepping.Stepper`` (its ``AlignedInputs``:
interpolation at t - input_delay), the code ``replay`` runs on the log.

Every input arrives as CDR bytes (``bag.record.decode_joint_state``, ``decode_float64``),
logged as received (canonical CDR) without a conversion to a message and back. Who
takes them depends on the tick source:

- ``tick_source:=thread``: the tick thread itself, at each tick (``take``), from
  subscriptions no executor serves: no wake-up of the executor thread per
  sample, and no hand-over of the GIL between the two threads at 1-2 kHz of inputs.
  A sample's receive time is the DDS layer's, on the ticks' clock, bounded by
  the takes before and after it; a tick at t takes only the samples received
  before t (the first one received later is held, the rest stay queued, for
  the next tick), so its sample ring is the one a replay of the log builds, and
  a late tick's take is bounded by the samples it can use.
- ``tick_source:=timer`` (always under sim time): the executor, whose thread
  also runs the ticks; the receive time is the ticks' clock at the callback.

The tick and the receive path share the sample ring under the Stepper's lock.
"""

import time

from airfoil_ros.bag.record import CdrError, decode_float64, decode_joint_state
from airfoil_ros.inputs import (
    ClockError, input_limit_error, InputError, joint_sample, LatencyBudget, stamped_sample,
)
from airfoil_ros.model import nondimensional_pitch_rate
from airfoil_ros.model.kinematics import joint_inputs
from airfoil_ros.nodes.parameters import input_error
from airfoil_ros.timing import Histogram
from rclpy.impl.implementation_singleton import rclpy_implementation
from rclpy.type_support import check_is_valid_msg_type
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64

TOPIC_INPUTS = ('alpha', 'q', 'mach')


def joint_inputs_error(config, sample, mach, airfoil):
    """Why a joint sample's own alpha or q is beyond its limit, or None."""
    theta, theta_dot, _, h_dot = sample
    alpha, q = joint_inputs(theta, 0.0 if theta_dot != theta_dot else theta_dot,
                            0.0 if h_dot != h_dot else h_dot, mach, airfoil.chord,
                            airfoil.speed_of_sound, config.pitch_axis, config.alpha_offset)
    return input_limit_error(config, alpha, q)


class _Latch:
    """The last valid value of one input and its monotonic receive time [ns]."""

    __slots__ = ('value', 'receive_ns', 'received', 'rejected', 'last_receive_ns')

    def __init__(self):
        self.value = None
        self.receive_ns = 0
        self.received = 0
        self.rejected = 0
        self.last_receive_ns = None     # on the ticks' clock, taken by the tick thread


class InputSubscriptions:
    """Subscribe to the inputs of ``node.config.inputs.mode``; give each tick its inputs.

    Parameters
    ----------
    node : AirloadsNode
        Supplies ``config``, ``stepper`` (its ``aligned`` and ``lock``), the rate
        limited log, the ticks' clock and the MCAP log.
    qos : QoSProfile
    polled : bool
        The tick thread takes the inputs (``take``); else the executor delivers them.
    """

    def __init__(self, node, qos, polled=False):
        self._node = node
        config = node.config.inputs
        self.mode = config.mode
        self._lock = node.stepper.lock
        self.aligned = node.stepper.aligned
        self._log = None
        self._alpha_previous = None
        self._waiting_logged = False
        self._velocity_noted = False
        self.clock_rejected = 0
        self.stale = set()
        # Receive times on the ticks' clock, so that "received before the tick" holds
        # for the node as for a replay of its log.
        self._receive_time_ns = node.tick_clock_ns
        if self.mode == 'topics':
            kinds = {name: Float64 for name in TOPIC_INPUTS}
        elif self.mode == 'stamped':
            kinds = {'inputs': JointState}
        else:                   # the Mach number first: a tick's samples are checked at it
            kinds = {**({} if config.fixed_mach else {'mach': Float64}),
                     'joint_states': JointState}
        self.latches = {name: _Latch() for name in kinds}
        self.latency = None if self.aligned is None else LatencyBudget(
            self.aligned.config.delay_ns, Histogram)
        self._sampled = 'alpha' if self.mode == 'topics' else (
            'inputs' if self.mode == 'stamped' else 'joint_states')
        self.topics = {}                # input name -> resolved topic name
        self._polled = []               # (name, kind, rcl subscription), in take order
        self._held = {}                 # name -> (raw, receive_ns) taken for a later tick
        self._last_take_ns = None
        for name, kind in kinds.items():
            if polled:
                check_is_valid_msg_type(kind)       # imports the type support
                with node.handle:
                    handle = rclpy_implementation.Subscription(
                        node.handle, kind, name, qos.get_c_qos_profile())
                self._polled.append((name, kind, handle))
                topic = handle.get_topic_name()
            else:
                topic = node.create_subscription(kind, name, self._callback(name), qos,
                                                 raw=True).topic_name
            self.topics[name] = topic
        self.types = {self.topics[name]: kind for name, kind in kinds.items()}

    def log_to(self, writer):
        """Log every accepted input message to ``writer``, log time = receive time."""
        self._log = writer

    def destroy(self):
        """Destroy the subscriptions the tick thread takes from (after it stopped)."""
        for _, _, handle in self._polled:
            handle.destroy_when_not_in_use()
        self._polled = []

    def take(self, tick_ns):
        """Take the inputs received before ``tick_ns`` since the previous call (``polled``).

        A sample's receive time is the DDS layer's (``received_timestamp``, system
        clock) on the ticks' clock, bounded by the time it was taken and, below, by
        the previous call's time (it was not there then) and its topic's previous
        sample's. A topic's first sample received at or after ``tick_ns`` is held
        (and the rest left queued) for a later tick: a sample the tick cannot use
        must not change the ring it steps on (its stamp would prune older samples
        there, which a replay of the log still has at this tick).
        """
        if not self._polled:
            return
        clock = self._receive_time_ns
        now = clock()
        offset = time.time_ns() - now
        floor = self._last_take_ns
        held = self._held
        for name, kind, handle in self._polled:
            if name in held:
                if held[name][1] >= tick_ns:
                    continue
                self._receive(name, *held.pop(name))
            latch = self.latches[name]
            while True:
                taken = handle.take_message(kind, True)
                if taken is None:
                    break
                raw, info = taken
                received, taken_ns = info['received_timestamp'], clock()
                receive_ns = min(received - offset, taken_ns) if received else taken_ns
                lowest = max(floor or 0, latch.last_receive_ns or 0)
                if receive_ns < lowest:
                    receive_ns = lowest
                latch.last_receive_ns = receive_ns
                if receive_ns >= tick_ns:
                    held[name] = (raw, receive_ns)
                    break
                self._receive(name, raw, receive_ns)
        self._last_take_ns = now

    def _callback(self, name):
        def accept(raw):
            self._receive(name, raw, self._receive_time_ns())
        return accept

    def _receive(self, name, raw, receive_ns):
        """Decode, validate and store one message (CDR bytes); log it when accepted."""
        latch = self.latches[name]
        with self._lock:
            try:
                value, cdr = self._accept(name, raw, receive_ns)
            except InputError as error:
                latch.rejected += 1
                if isinstance(error, ClockError):
                    self.clock_rejected += 1
                reason = str(error)
                self._node.limited_log.warn(f'rejected_{name}', lambda: (
                    f'rejected {name}: {reason}; holding the last valid sample'))
                return
            latch.value = value
            latch.receive_ns = time.monotonic_ns()
            latch.received += 1
        if self._log is not None:
            self._log.put(self.topics[name], receive_ns, cdr)

    def _accept(self, name, raw, receive_ns):
        """Validate ``raw``; store it; return (the value to latch, its CDR) or raise InputError."""
        config = self._node.config
        if name in TOPIC_INPUTS:
            try:
                value, cdr = decode_float64(raw)
            except CdrError as error:
                raise InputError(str(error)) from None
            error = input_error(config, name, value)
            if error:
                raise InputError(error)
            if name == 'mach':
                if self.aligned is not None:
                    self.aligned.mach.push(receive_ns, value)
            return value, cdr
        try:
            msg = decode_joint_state(raw)
        except CdrError as error:
            raise InputError(str(error)) from None
        stamp_ns = msg.stamp_ns
        aligned = self.aligned
        if aligned.sections is not None:        # a wing: one sample of every section
            mach = (aligned.config.fixed_mach or aligned.mach.value_at(receive_ns + 1)
                    if self.mode == 'joint_states' else None)
            sample = aligned.sections.sample(msg.name, msg.position, msg.velocity, mach)
        elif self.mode == 'stamped':
            sample = stamped_sample(msg.name, msg.position, msg.velocity,
                                    aligned.config.derivative_q)
            for input_name, value in zip(('alpha', 'mach', 'q'), sample):
                error = input_error(config, input_name, value)
                if error:
                    raise InputError(error)
        else:
            inputs = aligned.config
            sample = joint_sample(msg.name, msg.position, msg.velocity, inputs.pitch_joint,
                                  inputs.plunge_joint)
            mach = inputs.fixed_mach or aligned.mach.value_at(receive_ns + 1)
            if mach:                # the sample's own alpha and q within their limits
                error = joint_inputs_error(inputs, sample, mach, config.airfoil)
                if error:
                    raise InputError(error)
            if not self._velocity_noted and sample[1] != sample[1]:
                self._velocity_noted = True
                self._node.get_logger().info(
                    'joint_states without velocity: joint rates from the stamped positions')
        aligned.samples.push(stamp_ns, receive_ns, sample, aligned.config.clock_tolerance_ns)
        self.latency.add(receive_ns - stamp_ns)
        return sample, msg.cdr

    # --- the tick's input part --------------------------------------------------------

    def tick_inputs(self, periods):
        """Return a tick's ``topics`` inputs (alpha, q, mach), or None.

        Stamped modes: None (the Stepper takes the samples); checks staleness
        and notes once while no input arrived. ``topics``: the latest valid value
        of each (None while one is still missing), q from the tick difference of
        alpha with ``q_source:=derivative``.
        """
        latches = self.latches
        config = self._node.config
        if self.aligned is not None:
            self._check_stale(latches)
            if self.aligned.evaluations == 0:
                self._note_waiting(list(latches))
            return None
        needed = TOPIC_INPUTS if config.q_source == 'topic' else ('alpha', 'mach')
        missing = [name for name in needed if latches[name].value is None]
        if missing:
            self._note_waiting(missing)
            return None
        self._check_stale(latches)
        alpha, mach = latches['alpha'].value, latches['mach'].value
        if config.q_source == 'topic':
            q = latches['q'].value
        else:
            previous = self._alpha_previous if self._alpha_previous is not None else alpha
            q = nondimensional_pitch_rate(config.airfoil, (alpha - previous) * (
                config.rate_hz / periods), mach)
            self._alpha_previous = alpha
        return alpha, q, mach

    def reset(self):
        """Forget the tick-difference derivative (on a reset or a clock jump)."""
        self._alpha_previous = None

    def _note_waiting(self, missing):
        if not self._waiting_logged:
            self._waiting_logged = True
            self._node.get_logger().info(f"waiting for {', '.join(missing)}: nothing is "
                                         'published until every input has arrived')

    def _check_stale(self, latches):
        config = self._node.config
        now = time.monotonic_ns()
        timeout_ns = config.input_timeout * 1e9
        needed = [name for name in latches if name != 'q' or config.q_source == 'topic']
        self.stale = {name for name in needed
                      if latches[name].value is not None
                      and now - latches[name].receive_ns > timeout_ns}

    def newest_receive_ns(self):
        """Monotonic receive time of the newest alpha (topics) or sample [ns]."""
        return self.latches[self._sampled].receive_ns

    def waiting(self):
        """Whether an input the tick needs never arrived."""
        q_needed = self._node.config.q_source == 'topic'
        return any(latch.value is None for name, latch in self.latches.items()
                   if name != 'q' or q_needed)

    def diagnostics(self, now_ns):
        """Per-input counts and ages, and the alignment figures; problems as text."""
        values, problems = {}, []
        for name, latch in self.latches.items():
            values[f'{name}_received'] = latch.received
            values[f'{name}_rejected'] = latch.rejected
            values[f'{name}_age_s'] = (round((now_ns - latch.receive_ns) * 1e-9, 4)
                                       if latch.value is not None else 'never')
            if latch.rejected:
                problems.append(f'{latch.rejected} {name} rejected')
        values['input_mode'] = self.mode
        aligned = self.aligned
        if aligned is not None:
            values['input_delay_s'] = aligned.config.delay_ns * 1e-9
            values['input_underruns'] = aligned.underruns
            values['input_underrun_max_ms'] = round(aligned.underrun_max_ns * 1e-6, 3)
            values['underrun_policy'] = aligned.config.underrun_policy
            if aligned.config.underrun_policy == 'wait':
                values['input_waited'] = aligned.waited
                values['input_wait_max_ms'] = round(aligned.wait_max_ns * 1e-6, 3)
                values['input_wait_dropped'] = aligned.wait_dropped
                if aligned.wait_dropped:
                    problems.append(f'{aligned.wait_dropped} instants dropped after waiting '
                                    'input_timeout for their samples')
            values['input_age_mean_ms'] = (
                round(aligned.age_total_ns / aligned.evaluations * 1e-6, 3)
                if aligned.evaluations else 'n/a')
            if aligned.underruns:
                problems.append(f'{aligned.underruns} input underruns (up to '
                                f'{aligned.underrun_max_ns * 1e-6:.3f} ms late)')
            values.update(self.latency.last_figures)
            if self.latency.warning:
                problems.append(self.latency.warning)
            stepper = self._node.stepper
            counts = stepper.counts
            values['input_extrapolated'] = counts['extrapolated']
            values['input_extrapolated_beyond_limit'] = counts['extrapolated_held']
            values['extrapolation_max_ms'] = round(stepper.extrapolation_max_ns * 1e-6, 3)
            values['corrections'] = counts['corrections']
            values['corrected_instants'] = counts['corrected_instants']
            values['corrections_abandoned'] = counts['corrections_abandoned']
            values['inputs_clipped'] = counts['inputs_clipped']
            values['input_clock_steps'] = aligned.samples.clock_steps
            if aligned.predictor is not None:      # extrapolation 'prediction'
                values['prediction_fits'] = aligned.predictor.fits
                values['prediction_refused'] = aligned.predictor.rejected
            values['input_stamps_in_future'] = self.clock_rejected
            if self.clock_rejected:
                problems.append(f'{self.clock_rejected} samples stamped beyond '
                                'clock_tolerance in the future: clocks out of sync')
        return values, problems
