# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""The tick source a fixed-rate node owns: a thread on absolute deadlines, or a ROS timer.

A node builds one ``Ticker`` with its ``tick(periods, lateness_ns, tick_ns)``
(which returns a new period [ns] after a rate change, else None) and calls
``start()`` once its topics exist and ``stop()`` in ``destroy_node``:

- ``thread`` (the default without sim time): a dedicated thread sleeping to
  absolute deadlines ``t_0 + k T`` on the monotonic clock (``timing.run_schedule``),
  timer slack 1 ns, optionally SCHED_FIFO; its clock (``clock_ns``) is ROS time at
  start plus monotonic time since.
- ``timer`` (always under ``use_sim_time``): a ROS timer on the node's clock; the
  tick index comes from the clock reading (``timing.ClockGrid``).

A tick that comes late spans the missed periods; one later than ``max_catch_up``
[s] (a stall, a /clock jump forward) steps one period instead and a /clock that
goes back restarts the grid at the new time: each is a ``timing.ClockJump``,
passed to ``on_jump`` before the tick (in the tick's thread), logged (rate
limited), counted, and kept for the node's diagnostics (``take_jumps``). So no
tick does more than ``max_catch_up`` of work and SIGINT is honoured within a
tick at any time.
"""

import collections
import sys
import threading
import time

from airfoil_ros.nodes.rate_limited_log import RateLimitedLog
from airfoil_ros.timing import bound_catch_up, ClockGrid, run_schedule, set_fifo_priority
from airfoil_ros.timing import set_timer_slack
from rclpy._rclpy_pybind11 import RCLError


class Ticker:
    """Fixed-rate ticks for ``node``; see the module docstring.

    Parameters
    ----------
    node : rclpy.node.Node
    tick : callable
        ``tick(periods, lateness_ns, tick_ns) -> new period [ns] or None``.
    period_ns : int
        Initial period [ns].
    use_thread : bool
        Thread (True) or ROS timer (False; always under sim time).
    name : str
        Name of the tick thread.
    wake_early_ns : callable
        ``wake_early_ns() -> int``: the thread wakes this early and spins (read each tick).
    max_catch_up_s : float
        Longest late tick stepped period by period [s] (``max_catch_up``).
    realtime_priority : int
        SCHED_FIFO priority of the thread (0 = normal scheduling).
    on_jump : callable, optional
        ``on_jump(ClockJump)``, called in the tick's thread before the tick after a jump.
    """

    def __init__(self, node, tick, period_ns, use_thread, name, wake_early_ns=lambda: 100_000,
                 max_catch_up_s=1.0, realtime_priority=0, on_jump=None):
        self._node, self._tick, self._name = node, tick, name
        self.period_ns = int(period_ns)
        self.use_thread = bool(use_thread) and not node.get_parameter('use_sim_time').value
        self._wake_early_ns = wake_early_ns
        self.max_catch_up_ns = round(max_catch_up_s * 1e9)
        self._priority = realtime_priority
        self._on_jump = on_jump
        self._stop = threading.Event()
        self._thread = self._timer = None
        self._grid = ClockGrid()
        self._log = RateLimitedLog(node.get_logger())
        self._jumps = collections.deque(maxlen=100)
        self.jump_count = 0
        self.skipped_total = 0
        self.notes = []                    # what the realtime set-up achieved
        self._origin = (node.get_clock().now().nanoseconds, time.monotonic_ns())

    @property
    def source(self):
        """'thread' or 'timer'."""
        return 'thread' if self.use_thread else 'timer'

    def clock_ns(self):
        """Read the ticks' clock [ns].

        Thread: ROS time at start plus monotonic time since; timer: the node's
        clock (sim time follows /clock).
        """
        if self.use_thread:
            ros_start, mono_start = self._origin
            return ros_start + time.monotonic_ns() - mono_start
        return self._node.get_clock().now().nanoseconds

    def start(self):
        """Start ticking (a thread, or a timer served by the node's executor)."""
        if self.use_thread:
            self._origin = (self._node.get_clock().now().nanoseconds, time.monotonic_ns())
            self._thread = threading.Thread(target=self._run_thread, daemon=True,
                                            name=self._name)
            self._thread.start()
        else:
            self._start_timer()

    def stop(self, timeout=2.0):
        """Stop ticking; wait up to ``timeout`` s for a tick in progress to end."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=timeout)
        if self._timer is not None:
            self._timer.cancel()

    def take_jumps(self):
        """Return the clock jumps since the previous call, oldest first."""
        jumps = []
        while self._jumps:
            jumps.append(self._jumps.popleft())
        return jumps

    def prioritize_caller(self):
        """With ``realtime_priority`` P > 1, run the calling (executor) thread at FIFO P - 1.

        The tick thread needs the GIL after every sleep; an executor thread that
        holds it must not be preempted by ordinary processes meanwhile (priority
        inversion through the GIL).
        """
        if self._priority > 1:
            error = set_fifo_priority(self._priority - 1)
            note = (f'executor thread SCHED_FIFO {self._priority - 1}' if error is None
                    else f'executor thread SCHED_FIFO refused ({error})')
            self.notes.append(note)
            self._node.get_logger().info(note)

    # --- jumps ------------------------------------------------------------------------

    def _jumped(self, jump):
        self._jumps.append(jump)
        self.jump_count += 1
        self.skipped_total += jump.skipped
        self._log.error('clock_jump', lambda: (
            f'{jump.text()}: more than max_catch_up = {self.max_catch_up_ns * 1e-9:g} s, '
            'not stepped period by period'))
        if self._on_jump is not None:
            self._on_jump(jump)

    # --- thread -----------------------------------------------------------------------

    def _run_thread(self):
        error = set_timer_slack(1)
        self.notes.append('timer slack 1 ns' if error is None
                          else f'timer slack not set: {error}')
        if self._priority:
            error = set_fifo_priority(self._priority)
            self.notes.append(f'SCHED_FIFO {self._priority}' if error is None
                              else f'SCHED_FIFO {self._priority} refused ({error}): '
                              'normal scheduling')
        for note in self.notes:
            self._node.get_logger().info(f'tick thread: {note}')
        sys.setswitchinterval(1e-4)        # a thread woken from sleep gets the GIL soon
        ros_start, mono_start = self._origin
        try:
            run_schedule(self.period_ns, self._stop, self._wake_early_ns, self._thread_tick,
                         lambda mono_ns: ros_start + mono_ns - mono_start,
                         lambda: self.max_catch_up_ns, self._jumped)
        except RCLError:
            if self._node.context.ok():
                raise                  # else shutdown (SIGINT/SIGTERM) invalidated publishers

    def _thread_tick(self, periods, lateness_ns, tick_ns):
        new_period = self._tick(periods, lateness_ns, tick_ns)
        if new_period:
            self.period_ns = int(new_period)
        return new_period

    # --- timer ------------------------------------------------------------------------

    def _start_timer(self, origin_ns=None):
        # A new rate keeps the tick grid: the next tick is one new period after origin_ns.
        if self._timer is not None:
            self._node.destroy_timer(self._timer)
        self._grid.restart(origin_ns)
        self._timer = self._node.create_timer(self.period_ns * 1e-9, self._on_timer)

    def _on_timer(self):
        if self._stop.is_set():
            return
        now = self._node.get_clock().now().nanoseconds
        due = self._grid.due(now, self.period_ns)
        if due is None:
            return
        periods, tick_ns, back = due
        periods, forward = bound_catch_up(periods, self.period_ns, tick_ns,
                                          self.max_catch_up_ns)
        for jump in (back, forward):
            if jump is not None:
                self._jumped(jump)
        new_period = self._tick(periods, now - tick_ns, tick_ns)
        if new_period:
            self.period_ns = int(new_period)
            self._start_timer(tick_ns)
