"""Cheap throttled logging for the node's 1 kHz paths.

rclpy's ``logger.warn(..., throttle_duration_sec=...)`` identifies its call site
with ``inspect`` (stack walk, ``getsourcefile``, a ``stat`` of the file) on every
call, also when the message is then suppressed: ~0.3-1 ms here, which a flood
of bad input would turn into a denial of service. :class:`ThrottledLog` first
checks a monotonic clock per key and calls the rclpy logger only when a message
is due (at most one per key per period), so a suppressed call costs ~0.3 µs.
"""

from __future__ import annotations

import time
from typing import Any


class ThrottledLog:
    """At most one message per key and ``period_s`` to an rclpy logger.

    Parameters
    ----------
    logger : rclpy logger
        Where due messages go (``logger.warning`` / ``logger.error``).
    period_s : float
        Minimum spacing of two messages with the same key [s] (monotonic clock).
    """

    def __init__(self, logger: Any, period_s: float) -> None:
        self._logger = logger
        self._period_ns = int(period_s * 1e9)
        self._next_ns: dict[str, int] = {}

    def _due(self, key: str) -> bool:
        now = time.monotonic_ns()
        if now < self._next_ns.get(key, 0):
            return False
        self._next_ns[key] = now + self._period_ns
        return True

    def warning(self, key: str, text: str) -> None:
        """Log ``text`` as a warning unless ``key`` was logged less than a period ago."""
        if self._due(key):
            self._logger.warning(text)

    def error(self, key: str, text: str) -> None:
        """Log ``text`` as an error unless ``key`` was logged less than a period ago."""
        if self._due(key):
            self._logger.error(text)
