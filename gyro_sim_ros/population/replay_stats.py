"""Per-device rate-error statistics of a fleet replay, accumulated reading block by block.

For each device and IMU axis, over the readings at which all three of its drive loops are
locked (what ``/imu/data_raw`` publishes) and finite, the rate error e = rate - true rate,
the true rate being the reading's ``true_rate_rad_s`` (the IMU-frame angular velocity of the
input the triad held, as ``bag replay``'s summary compares):

* ``bias``: mean of e [rad/s];
* ``rms``: sqrt(mean e^2) [rad/s];
* ``max_abs``: max |e| [rad/s];
* ``sf_error``: the scale-factor error k of the least-squares fit e = k t + b (t the true
  rate), k = cov(t, e) / var(t), in ppm; NaN when the axis' true rate does not vary
  (std(t) < ``SF_MIN_STD_RAD_S``: a bias cannot be told from a scale error then).

Means, second moments and the co-moment are combined group by group with Chan et al.'s
pairwise update (no sum of squares of large numbers), a group being :data:`GROUP_READINGS`
consecutive readings counted from the first (the last group shorter): the groups do not
depend on how the readings arrive (input by input, or in blocks of inputs), so neither do the
sums. Every operation is along the reading axis of one device's rows, so a device's figures
do not depend on which other devices share its fleet (the replay table is the same whatever
the chunking).
"""

from __future__ import annotations

import math

import numpy as np

from gyro_sim_ros.sensor.fleet import RATE_FIELD, READY_FLAG, SATURATED_FLAG, TRUE_RATE_FIELD

AXES = ("x", "y", "z")
GROUP_READINGS = 1000
"""Readings per Chan update (1 s at 1 kHz; ~D x 0.2 MB buffered)."""
SF_MIN_STD_RAD_S = 1e-3
"""Least true-rate standard deviation on an axis for its scale-factor error [rad/s]."""


class ErrorStatistics:
    """Streaming error moments of D devices, 3 axes (module docstring)."""

    def __init__(self, n_devices: int, start_s: float) -> None:
        shape = (n_devices, 3)
        self.start_s = start_s
        self.readings = np.zeros(n_devices, dtype=np.int64)
        self.used = np.zeros(n_devices, dtype=np.int64)
        self.saturated = np.zeros(n_devices, dtype=np.int64)
        self.lock_s = np.full(n_devices, math.nan)
        self.mean_e, self.mean_t = np.zeros(shape), np.zeros(shape)
        self.m2_e, self.m2_t, self.c_te = np.zeros(shape), np.zeros(shape), np.zeros(shape)
        self.max_abs = np.zeros(shape)
        self._pending: list[tuple] = []
        self._pending_readings = 0

    def add(self, stamps, floats: np.ndarray, flags: np.ndarray) -> None:
        """Take R consecutive readings: stamps (R,) [s], floats (D, R, 6, 3), flags (D, R, 3, 3).

        As ``GyroFleet.update_rows`` or ``update_block`` return them; kept until a group of
        :data:`GROUP_READINGS` is complete (module docstring).
        """
        if len(stamps) == 0:
            return
        self._pending.append((np.asarray(stamps, dtype=float), np.asarray(floats, dtype=float),
                              np.asarray(flags, dtype=bool)))
        self._pending_readings += len(stamps)
        if self._pending_readings >= GROUP_READINGS:
            self._combine_pending(last=False)

    def _combine_pending(self, last: bool) -> None:
        """Combine the complete groups of the readings kept (and, if ``last``, the rest)."""
        if not self._pending:
            return
        stamps = np.concatenate([p[0] for p in self._pending])
        floats = np.concatenate([p[1] for p in self._pending], axis=1)
        flags = np.concatenate([p[2] for p in self._pending], axis=1)
        end = stamps.size if last else stamps.size // GROUP_READINGS * GROUP_READINGS
        for at in range(0, end, GROUP_READINGS):
            group = slice(at, min(at + GROUP_READINGS, end))
            self._combine(stamps[group], np.ascontiguousarray(floats[:, group]), np.ascontiguousarray(flags[:, group]))
        self._pending = [(stamps[end:], floats[:, end:], flags[:, end:])] if end < stamps.size else []
        self._pending_readings = stamps.size - end

    def _combine(self, stamps: np.ndarray, floats: np.ndarray, flags: np.ndarray) -> None:
        """Take one group of readings into the moments (Chan et al.)."""
        self.readings += len(stamps)
        self.saturated += flags[:, :, SATURATED_FLAG].any(axis=2).sum(axis=1)
        rate, true = floats[:, :, RATE_FIELD], floats[:, :, TRUE_RATE_FIELD]       # (D, R, 3)
        use = flags[:, :, READY_FLAG].all(axis=2) & np.isfinite(floats).all(axis=(2, 3))   # (D, R)
        first = np.where(use.any(axis=1), use.argmax(axis=1), -1)
        new_lock = np.isnan(self.lock_s) & (first >= 0)
        self.lock_s[new_lock] = stamps[first[new_lock]] - self.start_s
        n_b = use.sum(axis=1)
        if not n_b.any():
            return
        weight = use[:, :, None]
        e = np.where(weight, rate - true, 0.0)
        t = np.where(weight, true, 0.0)
        count = np.maximum(n_b, 1)[:, None]
        mean_e_b, mean_t_b = e.sum(axis=1) / count, t.sum(axis=1) / count
        de, dt = np.where(weight, e - mean_e_b[:, None], 0.0), np.where(weight, t - mean_t_b[:, None], 0.0)
        m2_e_b, m2_t_b, c_te_b = (de * de).sum(axis=1), (dt * dt).sum(axis=1), (de * dt).sum(axis=1)
        n_a = self.used[:, None].astype(float)
        n_bf = n_b[:, None].astype(float)
        total = np.maximum(n_a + n_bf, 1.0)
        delta_e, delta_t = mean_e_b - self.mean_e, mean_t_b - self.mean_t
        factor = n_a * n_bf / total
        self.m2_e += m2_e_b + delta_e * delta_e * factor
        self.m2_t += m2_t_b + delta_t * delta_t * factor
        self.c_te += c_te_b + delta_e * delta_t * factor
        self.mean_e += delta_e * n_bf / total
        self.mean_t += delta_t * n_bf / total
        self.max_abs = np.maximum(self.max_abs, np.abs(e).max(axis=1))
        self.used += n_b

    def rows(self) -> list[dict]:
        """Per device: readings, locked readings, lock time, saturated readings, then per axis the figures."""
        self._combine_pending(last=True)
        rows = []
        n = np.maximum(self.used, 1)[:, None].astype(float)
        rms = np.sqrt(self.m2_e / n + self.mean_e * self.mean_e)
        var_t = self.m2_t / n
        with np.errstate(invalid="ignore", divide="ignore"):
            sf_ppm = np.where(var_t >= SF_MIN_STD_RAD_S ** 2, self.c_te / self.m2_t * 1e6, math.nan)
        none = self.used == 0
        for d in range(self.readings.size):
            row = {"readings": int(self.readings[d]), "locked_readings": int(self.used[d]),
                   "lock_time_s": float(self.lock_s[d]), "saturated_readings": int(self.saturated[d])}
            for k, axis in enumerate(AXES):
                for name, values in ((f"bias_{axis}_rad_s", self.mean_e), (f"rms_{axis}_rad_s", rms),
                                     (f"max_abs_{axis}_rad_s", self.max_abs), (f"sf_error_{axis}_ppm", sf_ppm)):
                    row[name] = math.nan if none[d] else float(values[d, k])
            rows.append(row)
        return rows
