"""A fleet: many devices' triads advanced together over the same IMU motion.

:class:`GyroFleet` holds one :class:`~gyro_sim_ros.sensor.triad.GyroTriad` per device (each
with its own configuration, calibration and noise seed) and advances all of them to each
input stamp with one call, :meth:`GyroFleet.update_rows`, with ``GyroTriad.update_rows``'s
contract (hold the previous motion up to the stamp, then hold the new one) and the same
call signature, so :class:`gyro_sim_ros.pipeline.InputPipeline` drives a fleet as it drives
a triad. On the numba backend each sub-step of the whole fleet is one compiled call
(``_fleet_kernel.FleetKernel``: the single triad's kernel looped over the devices), so the
Python around the kernel is paid once per step, not once per device-step; on the numpy
backend the triads step one after the other (the reference). Either way device d's
readings are those of its triad stepped alone, bit for bit (docs/POPULATIONS.md,
"Batched replay").
"""

from __future__ import annotations

import dataclasses
import math
from typing import Sequence

import numpy as np

from gyro_sim_ros.errors import InputError
from gyro_sim_ros.physics.motion import BaseMotion, MotionBlock
from gyro_sim_ros.sensor._fleet_block import FleetBlock
from gyro_sim_ros.sensor._fleet_kernel import FleetKernel
from gyro_sim_ros.sensor._kernel_layout import B_READY, B_SATURATED, N_FIELDS, N_FLAGS, O_RATE, O_TRUE_RATE
from gyro_sim_ros.sensor.calibration import Calibration
from gyro_sim_ros.sensor.config import SensorConfig
from gyro_sim_ros.sensor.triad import GyroTriad, block_stamps

RATE_FIELD, TRUE_RATE_FIELD = O_RATE, O_TRUE_RATE
"""Rows of ``update_rows``' floats: the calibrated rate and the true rate [rad/s]."""
READY_FLAG, SATURATED_FLAG = B_READY, B_SATURATED
"""Rows of ``update_rows``' flags: drive_ready, saturated."""


def nominal_calibration(calibration: Calibration, config: SensorConfig) -> Calibration:
    """Return ``calibration`` (the nominal device's) applied to the device ``config``.

    What a user who skips per-unit calibration gets: the nominal scale factor, zero-rate
    output and demodulation phase on a device whose own differ.
    """
    return dataclasses.replace(calibration, config=config)



def checked_input(stamp_s: float, motion: BaseMotion, time_s: float) -> float:
    """Return the stamp of an input the fleet accepts at fleet time ``time_s`` [s]; else raise InputError.

    A BaseMotion at a finite stamp not before the fleet time (the same input may repeat).
    """
    if not isinstance(motion, BaseMotion):
        raise InputError("motion must be a BaseMotion")
    stamp = float(stamp_s)
    if not math.isfinite(stamp) or stamp < time_s - 1e-12:
        raise InputError(f"stamp {stamp!r} is before the fleet time {time_s!r}")
    return stamp

class GyroFleet:
    """D device triads stepped together (module docstring).

    Parameters
    ----------
    triads : sequence of GyroTriad
        The devices, all at the same time, on the same backend, with the same output rate
        and drive-loop period (so their sub-steps and ODR instants coincide).

    Attributes
    ----------
    count : int
        Number of devices D.
    backend : str
        Their backend.
    time_s : float
        The fleet's time [s].
    """

    def __init__(self, triads: Sequence[GyroTriad]) -> None:
        triads = list(triads)
        if not triads:
            raise InputError("a fleet needs at least one device")
        first = triads[0]
        for name in ("backend", "time_s", "output_rate_hz", "loop_period_s"):
            values = {getattr(t, name) for t in triads}
            if len(values) > 1:
                raise InputError(f"the devices of a fleet must share {name}, got {sorted(values)}")
        if len({id(t) for t in triads}) < len(triads):
            raise InputError("a triad appears twice in the fleet")
        self.triads = triads
        self.count = len(triads)
        self.backend = first.backend
        self.time_s = first.time_s
        self.rate_variance_rad2_s2 = np.array([t.rate_variance_rad2_s2 for t in triads])
        self._kernel = FleetKernel(triads) if self.backend == "numba" else None
        self._block = FleetBlock(self, self._kernel.numpy_substeps) if self._kernel is not None else None

    @classmethod
    def build(cls, configs: Sequence[SensorConfig], seeds: Sequence[int], start_time_s: float = 0.0,
              calibrations: Sequence[Calibration | None] | None = None, backend: str | None = None) -> GyroFleet:
        """Make the fleet of ``GyroTriad(configs[d], seeds[d], start_time_s, calibrations[d], backend)``."""
        if len(configs) != len(seeds) or (calibrations is not None and len(calibrations) != len(configs)):
            raise InputError("configs, seeds (and calibrations) must have one entry per device")
        calibrations = [None] * len(configs) if calibrations is None else calibrations
        return cls([GyroTriad(c, seed=s, start_time_s=start_time_s, calibration=cal, backend=backend)
                    for c, s, cal in zip(configs, seeds, calibrations, strict=True)])

    @property
    def unbatched_substeps(self) -> np.ndarray:
        """Per device, the sub-steps not done by the batched call alone (D,) int.

        Those whose engine step took the numpy engine (springs, a step the closed form rejects:
        see docs/POPULATIONS.md; near-resonant steps stay compiled) or that stepped through
        their own triad; on the numpy backend all of them. Such a sub-step costs the single
        triad's numpy path (~1 ms), not ~30 us.
        """
        if self._kernel is None:
            return np.array([t.chain.steps for t in self.triads], dtype=np.int64)
        return self._kernel.numpy_substeps.copy()

    def update_rows(self, stamp_s: float, motion: BaseMotion) -> tuple[list, np.ndarray, np.ndarray]:
        """Hold the previous motion up to ``stamp_s``, then hold ``motion``, on every device.

        Returns
        -------
        stamps : list of float
            The ODR instants crossed (the same for every device) [s].
        floats : ndarray (D, R, 6, 3)
            Per device and reading the rows of ``GyroTriad.update_rows`` (rate, in-phase,
            quadrature, true rate [rad/s], drive and sense amplitude [m]; per axis), a fresh array.
        flags : ndarray (D, R, 3, 3) bool
            Per device and reading drive_ready, saturated, large_deflection per axis.
        """
        stamp = checked_input(stamp_s, motion, self.time_s)
        if stamp > self.time_s:
            if self._kernel is not None:
                stamps, floats, flags = self._kernel.update_rows(stamp, motion)
                floats, flags = floats.copy(), flags.copy()
            else:
                stamps, floats, flags = self._one_by_one(stamp, motion)
        else:
            stamps, floats, flags = [], np.zeros((self.count, 0, N_FIELDS, 3)), \
                np.zeros((self.count, 0, N_FLAGS, 3), dtype=bool)
        for triad in self.triads:
            triad.time_s = max(stamp, triad.time_s)
            triad.motion = motion
            triad.counters["updates"] += 1
        self.time_s = max(stamp, self.time_s)
        return stamps, floats, flags

    def update_block(self, stamps_s, motions: MotionBlock) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Do :meth:`update_rows` for each of N inputs (``GyroTriad.update_block`` for every device).

        On the numba backend, with every device batched, one compiled call steps all devices
        through all inputs (``_fleet_block.FleetBlock``); otherwise a loop of :meth:`update_rows`.
        Either way the result is that loop's, bit for bit.

        Returns
        -------
        stamps : ndarray (R,)
            The ODR instants crossed [s].
        floats : ndarray (D, R, 6, 3)
            Per device :meth:`update_rows`' floats.
        flags : ndarray (D, R, 3, 3) bool
            Per device :meth:`update_rows`' flags.
        ends : ndarray (N,) int64
            Readings made by inputs 0..i.
        """
        stamps, count = block_stamps(stamps_s, motions)
        if self._block is not None and self._block.ready():
            return self._block.run(stamps, motions)
        out_stamps: list = []
        floats, flags = [np.zeros((self.count, 0, N_FIELDS, 3))], [np.zeros((self.count, 0, N_FLAGS, 3), dtype=bool)]
        ends = np.zeros(count, dtype=np.int64)
        for i, stamp in enumerate(stamps.tolist()):
            s, f, b = self.update_rows(stamp, motions.motion(i))
            out_stamps += s
            floats.append(f)
            flags.append(b)
            ends[i] = len(out_stamps)
        return np.array(out_stamps, dtype=float), np.concatenate(floats, axis=1), np.concatenate(flags, axis=1), ends

    def _one_by_one(self, stamp: float, motion: BaseMotion) -> tuple[list, np.ndarray, np.ndarray]:
        """Step the triads one after the other (the numpy backend); their readings stacked."""
        stamps = None
        floats, flags = [], []
        for triad in self.triads:
            updates = triad.counters["updates"]
            s, f, b = triad.update_rows(stamp, motion)
            triad.counters["updates"] = updates           # counted once by update_rows
            stamps = s if stamps is None else stamps
            floats.append(np.array(f, dtype=float).reshape(len(s), N_FIELDS, 3))
            flags.append(np.array(b, dtype=bool).reshape(len(s), N_FLAGS, 3))
        return stamps, np.stack(floats), np.stack(flags)


__all__ = ["GyroFleet", "checked_input", "nominal_calibration",
           "RATE_FIELD", "TRUE_RATE_FIELD", "READY_FLAG", "SATURATED_FLAG"]
