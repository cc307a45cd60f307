# Copyright 2026 airfoil_ros developers
# SPDX-License-Identifier: Apache-2.0
"""Log lines counted per cause and written at most once an interval, before the logger.

A throttled rclpy call costs ~0.9 ms even when it prints nothing (it looks up the
caller's frame to key the throttle), so a warning issued every tick starves a
1 kHz loop. ``RateLimitedLog`` decides first, with a counter and a monotonic
clock per cause (well under a microsecond), and calls the logger at most once per
``interval_s`` per cause, with the count since the line before:

    log = RateLimitedLog(node.get_logger())
    log.warn('alpha_beyond_attached', lambda: f'|alpha| = {alpha:.4f} rad exceeds ...')

The message may be a string or a callable returning one (built only when written).
"""

import time

LEVELS = ('debug', 'info', 'warning', 'error', 'fatal')


class RateLimitedLog:
    """Per-cause rate limit in front of a logger (rclpy's or any with ``warning`` etc.).

    Parameters
    ----------
    logger : object
        Has ``debug``, ``info``, ``warning``, ``error`` (an rclpy logger).
    interval_s : float
        Least time between two lines of the same cause [s].
    clock_ns : callable
        Monotonic clock [ns] (a test may pass its own).
    """

    def __init__(self, logger, interval_s=1.0, clock_ns=time.monotonic_ns):
        self._logger = logger
        self._interval_ns = int(interval_s * 1e9)
        self._clock_ns = clock_ns
        self._causes = {}                # cause -> [last written ns, count since, level]
        self.totals = {}                 # cause -> count over the run

    def log(self, level, cause, message):
        """Count one occurrence of ``cause``; write ``message`` if its interval has passed.

        Returns True when a line was written.
        """
        self.totals[cause] = self.totals.get(cause, 0) + 1
        now = self._clock_ns()
        entry = self._causes.get(cause)
        if entry is not None and now - entry[0] < self._interval_ns:
            entry[1] += 1
            return False
        text = message() if callable(message) else message
        if entry is not None and entry[1]:
            text += (f' ({entry[1]} more since the last such line '
                     f'{(now - entry[0]) * 1e-9:.1f} s ago)')
        self._causes[cause] = [now, 0, level]
        self._write(level, text)
        return True

    def _write(self, level, text):
        # rclpy keys a logger's severity by the calling line and refuses another
        # severity from the same line ("Logger severity cannot be changed between
        # calls"): one line per level.
        logger = self._logger
        if level == 'error':
            logger.error(text)
        elif level == 'warning':
            logger.warning(text)
        elif level == 'info':
            logger.info(text)
        elif level == 'debug':
            logger.debug(text)
        else:
            logger.fatal(text)

    def debug(self, cause, message):
        """``log('debug', ...)``."""
        return self.log('debug', cause, message)

    def info(self, cause, message):
        """``log('info', ...)``."""
        return self.log('info', cause, message)

    def warn(self, cause, message):
        """``log('warning', ...)``."""
        return self.log('warning', cause, message)

    def error(self, cause, message):
        """``log('error', ...)``."""
        return self.log('error', cause, message)

    def pending(self):
        """Occurrences not yet written, by cause (those after each cause's last line)."""
        return {cause: entry[1] for cause, entry in self._causes.items() if entry[1]}

    def flush(self, write=None):
        """Write one line per cause with occurrences not yet written (at shutdown).

        ``write(level, text)`` replaces the logger (after shutdown /rosout is gone).
        """
        for cause, entry in self._causes.items():
            if entry[1]:
                text = f'{cause}: {entry[1]} more occurrences since the last line'
                if write is None:
                    self._write(entry[2], text)
                else:
                    write(entry[2], text)
                entry[1] = 0
