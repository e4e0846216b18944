"""The numba path of ``GyroFleet.update_block``: devices x inputs per ``block_kernels.fleet_block`` call.

:class:`FleetBlock` does for a fleet what ``_block_kernel.TriadBlock`` does for one triad: the
stamps checked as ``GyroFleet.update_rows`` checks them, the held motions stacked, one kernel
call for every device and input, and, for the rare sub-step the kernel hands back, per device
what ``FleetKernel._finish`` does (``ChainKernel.complete``, counts and warnings). Only fleets
whose devices are all batched (draws in the kernels, closed form possible) take this path.
"""

from __future__ import annotations

import numpy as np

from gyro_sim_ros.physics.backend import kernel_module
from gyro_sim_ros.physics.motion import MotionBlock
from gyro_sim_ros.sensor._block_kernel import (
    BLOCK_KERNELS_MODULE,
    NO_CARRIER,
    NO_TIPS,
    block_ready,
    grown,
    held_fields,
    output_rows,
    run_valid_prefix,
)
from gyro_sim_ros.sensor._fleet_kernel import typed_list
from gyro_sim_ros.sensor._kernel_layout import (
    BLOCK_DONE,
    BLOCK_FULL,
    BLOCK_UNEVEN,
    K_INPUT,
    K_MAX_INSTANTS,
    K_READINGS,
    K_ROW,
    K_SUB,
    N_BLOCK_INTS,
    N_BLOCK_TIMES,
    N_COUNTS,
    N_EXTRA,
    N_FIELDS,
    N_FLAGS,
    R_ODR_SHIFT,
    S_EVENTS,
    S_NOT_DONE,
    S_WARN,
    TB_EDGE,
    TB_LOOP_PERIOD,
    TB_ODR_PERIOD,
    TB_ORIGIN,
    TB_TIME,
)
from gyro_sim_ros.sensor._triad_kernel import add_counters


class FleetBlock:
    """The numba block stepping of ``fleet``, a ``GyroFleet`` (module docstring; not annotated: no cycle)."""

    def __init__(self, fleet, numpy_substeps: np.ndarray) -> None:
        self.fleet = fleet
        self.kernels = None
        self.numpy_substeps = numpy_substeps          # the fleet kernel's count of sub-steps finished in Python

    def ready(self) -> bool:
        """Tell whether every device can be stepped by the batched kernels."""
        return all(block_ready(triad) for triad in self.fleet.triads)

    def run(self, stamps: np.ndarray, motions: MotionBlock) -> tuple:
        """Do ``GyroFleet.update_block`` (``stamps`` (N,) float, checked against ``motions``)."""
        return run_valid_prefix(self.fleet, self._steps, stamps, motions)

    def _devices(self):
        """Return the typed list of the devices' ``triad_substep`` arrays (``block_kernels.fleet_block``)."""
        devices = []
        for triad in self.fleet.triads:
            path = triad.chain.path
            fused = path.setup()
            (triad_f, triad_i, large_prev), inputs, bias_draws, _ = triad.kernel_path.arenas()
            devices.append((*fused[0], triad.chain.spring, inputs, path.draw_scratch, path.raw_scratch, triad_f,
                            triad_i, large_prev, bias_draws))
        return typed_list(devices)

    def _steps(self, stamps: np.ndarray, motions: MotionBlock, n: int) -> tuple:
        """Step the first ``n`` inputs (all valid) on every device; return update_block's arrays."""
        fleet = self.fleet
        triads = fleet.triads
        count = fleet.count
        if not n:
            return (np.zeros(0), np.zeros((count, 0, N_FIELDS, 3)), np.zeros((count, 0, N_FLAGS, 3), dtype=bool),
                    np.zeros(0, dtype=np.int64))
        if self.kernels is None:
            self.kernels = kernel_module(BLOCK_KERNELS_MODULE, "numba")
        first = triads[0]
        chain = first.chain
        held = held_fields(first.motion, motions, n)
        devices = self._devices()                     # (made first: it makes the chains' scratch)
        max_instants = max(t.chain.path.max_instants for t in triads)
        rows = output_rows(float(stamps.max()) - fleet.time_s, chain.odr_period_s, max_instants)
        outputs = (np.empty((count, rows, N_FIELDS, 3)), np.empty((count, rows, N_FLAGS, 3), dtype=bool),
                   np.empty((count, rows, N_EXTRA)))
        out_stamps = np.empty(rows)
        ends = np.zeros(n, dtype=np.int64)
        ints = np.zeros(N_BLOCK_INTS, dtype=np.int64)
        ints[K_MAX_INSTANTS] = max_instants
        chain_ints = np.array([[t.chain.raw_index, t.chain.odr_index, t.chain.steps] for t in triads], dtype=np.int64)
        times = np.zeros(N_BLOCK_TIMES)
        times[[TB_TIME, TB_LOOP_PERIOD, TB_ORIGIN, TB_ODR_PERIOD]] = (chain.time_s, first.loop_period_s,
                                                                     chain.origin_s, chain.odr_period_s)
        bank_time = np.array([t.chain.bank.time_s for t in triads])
        results = np.zeros(count, dtype=np.int64)
        counts = np.zeros((count, N_COUNTS), dtype=np.int64)
        while True:
            status = self.kernels.fleet_block(devices, NO_TIPS, NO_CARRIER, stamps, *held, *outputs, out_stamps,
                                              ends, ints, chain_ints, times, bank_time, results, counts)
            if status == BLOCK_DONE:
                break
            if status == BLOCK_UNEVEN:
                raise RuntimeError("fleet devices crossed different numbers of ODR instants")
            if status == BLOCK_FULL:
                used = int(ints[K_ROW])
                outputs = grown(outputs, 2 * rows, used, axis=1)
                (out_stamps,) = grown((out_stamps,), 2 * rows, used)
                rows *= 2
                continue
            self._book(chain_ints, times, bank_time)
            self._python_substep(held, outputs, out_stamps, ints, results, float(times[TB_EDGE]))
            chain_ints[:] = [[t.chain.raw_index, t.chain.odr_index, t.chain.steps] for t in triads]
            bank_time[:] = [t.chain.bank.time_s for t in triads]
            times[TB_TIME] = chain.time_s
            devices = self._devices()                 # a device's scratch may have grown
        self._book(chain_ints, times, bank_time)
        last = motions.motion(n - 1)
        time_s = max(fleet.time_s, float(stamps.max()))
        for triad, device_counts in zip(triads, counts.tolist(), strict=True):   # what update_rows books
            add_counters(triad.counters, device_counts)
            triad.counters["readings"] += int(ints[K_READINGS])
            triad.counters["updates"] += n
            triad.time_s = max(triad.time_s, time_s)
            triad.motion = last
        fleet.time_s = time_s
        used = int(ints[K_ROW])
        return out_stamps[:used].copy(), outputs[0][:, :used].copy(), outputs[1][:, :used].copy(), ends

    def _book(self, chain_ints: np.ndarray, times: np.ndarray, bank_time: np.ndarray) -> None:
        """Write the kernel's copy of each chain's state back into the chains."""
        time_s = float(times[TB_TIME])
        for triad, (raw_index, odr_index, steps), bank_s in zip(self.fleet.triads, chain_ints.tolist(),
                                                               bank_time.tolist(), strict=True):
            chain = triad.chain
            chain.raw_index, chain.odr_index, chain.steps = raw_index, odr_index, steps
            chain.bank.time_s = bank_s
            chain.time_s = time_s

    def _python_substep(self, held, outputs, out_stamps, ints, results, edge: float) -> None:
        """Finish, per device, the sub-step the kernel handed back (``FleetKernel._finish``); move on."""
        fleet = self.fleet
        fout, bout, extra = outputs
        i, row = int(ints[K_INPUT]), int(ints[K_ROW])
        chain = fleet.triads[0].chain
        odr_index = chain.odr_index                   # device 0's before the sub-step (booked: after)
        if not results[0] & (S_NOT_DONE | S_WARN):
            odr_index -= int(results[0]) >> R_ODR_SHIFT
        n_odr_all = set()
        for d, (triad, result) in enumerate(zip(fleet.triads, results.tolist(), strict=True)):
            n_odr = result >> R_ODR_SHIFT
            if result & (S_NOT_DONE | S_WARN):
                path = triad.chain.path
                (triad_f, triad_i, large_prev), inputs, bias_draws, _ = triad.kernel_path.arenas()
                extras = (*(field[i] for field in held), triad_f, triad_i, large_prev, bias_draws, fout[d], bout[d],
                          extra[d], row)
                if result & S_NOT_DONE:
                    self.numpy_substeps[d] += 1
                bits, _, n_odr = path.complete(path.kernels.triad_substep, path.fused, inputs, edge, 0, extras,
                                               result)
                if n_odr and bits & S_EVENTS:
                    triad.kernel_path.count_events(bits, extra[d, row:row + n_odr])
            else:
                triad.chain.time_s = edge             # booked by the kernel, its counts too
            triad.counters["readings"] += n_odr
            n_odr_all.add(n_odr)
        if len(n_odr_all) > 1:
            raise RuntimeError(f"fleet devices crossed different numbers of ODR instants: {sorted(n_odr_all)}")
        n_odr = n_odr_all.pop()
        out_stamps[row:row + n_odr] = [chain.origin_s + (odr_index + r) * chain.odr_period_s for r in range(n_odr)]
        ints[K_ROW] = row + n_odr
        ints[K_SUB] += 1
