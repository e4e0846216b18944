"""The numba path of ``GyroTriad.update_block``: a block of inputs per ``block_kernels.triad_block`` call.

:class:`TriadBlock` checks the block's stamps as ``update_rows`` would (an invalid stamp
raises after the inputs before it were stepped, with ``update_rows``' error), stacks the held
motions (input i holds the motion of input i - 1), gives the kernel its arrays and the chain's
state, and finishes through the single path (``ChainKernel.complete``, ``TriadKernel``'s
event handling) each sub-step the kernel hands back; then books what ``update_rows`` books
per input (times, motion, counters, the last input's raw samples).
"""

from __future__ import annotations

import numpy as np

from gyro_sim_ros.physics.backend import kernel_module
from gyro_sim_ros.physics.motion import MotionBlock
from gyro_sim_ros.sensor._kernel_layout import (
    BLOCK_DONE,
    BLOCK_FULL,
    BLOCK_SPLIT,
    K_INPUT,
    K_MAX_INSTANTS,
    K_N_SUB,
    K_RAW_AT,
    K_READINGS,
    K_RESULT,
    K_ROW,
    K_SEGMENTS,
    K_SUB,
    N_BLOCK_INTS,
    N_BLOCK_TIMES,
    N_COUNTS,
    N_EXTRA,
    N_FIELDS,
    N_FLAGS,
    S_EVENTS,
    TB_EDGE,
    TB_LOOP_PERIOD,
    TB_ODR_PERIOD,
    TB_ORIGIN,
    TB_TIME,
)
from gyro_sim_ros.sensor._triad_kernel import add_counters

BLOCK_KERNELS_MODULE = "gyro_sim_ros.sensor.block_kernels"
FIELDS = ("velocity", "acceleration", "angular_velocity", "angular_acceleration", "gravity")
NO_TIPS = np.zeros((0, 0, 2))
NO_CARRIER = np.zeros((0, 0), dtype=complex)


def valid_prefix(stamps: np.ndarray, time_s: float) -> int:
    """Return how many leading ``stamps`` ``update_rows`` accepts one after the other from ``time_s``.

    A stamp is refused when not finite or more than 1e-12 s before the latest of ``time_s``
    and the stamps before it (``GyroTriad._advance``'s test).
    """
    finite = np.isfinite(stamps)
    n = stamps.shape[0] if finite.all() else int(np.argmin(finite))
    latest = np.maximum.accumulate(np.concatenate([[time_s], stamps[:n]]))[:-1]
    early = np.flatnonzero(stamps[:n] < latest - 1e-12)
    return int(early[0]) if early.size else n


def block_ready(triad) -> bool:
    """Tell whether the block kernels can step ``triad`` (draws in the kernels, closed form possible)."""
    return bool(triad.chain.path.setup()[4]) and not triad.kernel_path.arenas()[3]


def run_valid_prefix(stepper, steps, stamps: np.ndarray, motions: MotionBlock) -> tuple:
    """Return ``steps(stamps[:n], motions, n)`` for the ``n`` stamps ``stepper`` (a triad or fleet) accepts.

    Then, if a stamp was refused, ``stepper.update_rows`` of it raises its own error (after the
    inputs before it were stepped, as the loop of ``update_rows`` would).
    """
    n = valid_prefix(stamps, stepper.time_s)
    out = steps(stamps[:n], motions, n)
    if n < stamps.shape[0]:
        stepper.update_rows(float(stamps[n]), motions.motion(n))      # raises update_rows' error
        raise AssertionError("update_rows accepted a stamp valid_prefix refused")
    return out


def held_fields(first, motions: MotionBlock, n: int) -> list[np.ndarray]:
    """Per field (N, 3): row i the motion held up to input i (``first`` for i = 0, then input i - 1).

    Read-only, as BaseMotion's fields: a row handed to ``kernels.triad_substep`` from Python
    then has the type of the single path's (no second compiled signature).
    """
    fields = []
    for name in FIELDS:
        field = np.ascontiguousarray(np.concatenate([getattr(first, name)[None], getattr(motions, name)[:n - 1]]))
        field.setflags(write=False)
        fields.append(field)
    return fields


def substeps_bound(stamps: np.ndarray, time_s: float, period_s: float) -> int:
    """Return an upper bound of the sub-steps of any input (the kernel asks for more if short)."""
    latest = np.maximum.accumulate(np.concatenate([[time_s], stamps]))
    return int(np.ceil(np.max(np.diff(latest)) / period_s)) + 2 if stamps.size else 1


def output_rows(span_s: float, odr_period_s: float, max_instants: int) -> int:
    """Return the reading rows to make for a block spanning ``span_s``: its ODR instants and one sub-step more.

    (The kernels return BLOCK_FULL before a sub-step without room for ``max_instants``; the
    caller then grows the outputs.)
    """
    return int(max(span_s, 0.0) / odr_period_s) + 2 * max_instants + 2


def grown(arrays: tuple, rows: int, used: int, axis: int = 0) -> tuple:
    """Return ``arrays`` with room for ``rows`` along ``axis``, the first ``used`` kept."""
    out = []
    for array in arrays:
        shape = list(array.shape)
        shape[axis] = rows
        new = np.empty(shape, dtype=array.dtype)
        index = (slice(None),) * axis + (slice(0, used),)
        new[index] = array[index]
        out.append(new)
    return tuple(out)


class TriadBlock:
    """The numba block stepping of ``triad``, a ``GyroTriad`` (module docstring; not annotated: no cycle)."""

    def __init__(self, triad) -> None:
        self.triad = triad
        self.kernels = None

    def __getstate__(self) -> dict:
        """Pickle / deepcopy without the kernel module."""
        return {"triad": self.triad}

    def __setstate__(self, state: dict) -> None:
        self.__init__(state["triad"])

    def ready(self) -> bool:
        """Tell whether the kernel can step the triad."""
        return block_ready(self.triad)

    def run(self, stamps: np.ndarray, motions: MotionBlock) -> tuple:
        """Do ``GyroTriad.update_block`` (``stamps`` (N,) float, checked against ``motions``)."""
        return run_valid_prefix(self.triad, self._steps, stamps, motions)

    def _steps(self, stamps: np.ndarray, motions: MotionBlock, n: int) -> tuple:
        """Step the first ``n`` inputs (all valid); return update_block's arrays."""
        triad = self.triad
        chain = triad.chain
        path = chain.path
        if not n:
            return np.zeros(0), np.zeros((0, N_FIELDS, 3)), np.zeros((0, N_FLAGS, 3), dtype=bool), \
                np.zeros(0, dtype=np.int64)
        if self.kernels is None:
            self.kernels = kernel_module(BLOCK_KERNELS_MODULE, "numba")
        held = held_fields(triad.motion, motions, n)
        span = float(stamps.max()) - triad.time_s if n else 0.0
        rows = output_rows(span, chain.odr_period_s, path.max_instants)
        outputs = (np.empty((rows, N_FIELDS, 3)), np.empty((rows, N_FLAGS, 3), dtype=bool),
                   np.empty((rows, N_EXTRA)), np.empty(rows))
        ends = np.zeros(n, dtype=np.int64)
        segments = np.zeros((substeps_bound(stamps, triad.time_s, triad.loop_period_s), 2), dtype=np.int64)
        ints = np.zeros(N_BLOCK_INTS, dtype=np.int64)
        ints[K_MAX_INSTANTS] = path.max_instants
        chain_ints = np.array([chain.raw_index, chain.odr_index, chain.steps], dtype=np.int64)
        times = np.zeros(N_BLOCK_TIMES)
        times[[TB_TIME, TB_LOOP_PERIOD, TB_ORIGIN, TB_ODR_PERIOD]] = (chain.time_s, triad.loop_period_s,
                                                                     chain.origin_s, chain.odr_period_s)
        bank_time = np.array([chain.bank.time_s])
        counts = np.zeros(N_COUNTS, dtype=np.int64)
        while True:
            fused = path.setup()
            (triad_f, triad_i, large_prev), inputs, bias_draws, _ = triad.kernel_path.arenas()
            status = self.kernels.triad_block(
                *fused[0], chain.spring, inputs, path.draw_scratch, path.raw_scratch, triad_f, triad_i, large_prev,
                bias_draws, NO_TIPS, NO_CARRIER, stamps, *held, *outputs, ends, segments, ints, chain_ints, times,
                bank_time, counts)
            if status == BLOCK_DONE:
                break
            if status == BLOCK_FULL:
                outputs = grown(outputs, 2 * outputs[0].shape[0], int(ints[K_ROW]))
            elif status == BLOCK_SPLIT:
                segments = np.zeros((2 * segments.shape[0], 2), dtype=np.int64)
            else:
                self._book(chain_ints, times, bank_time)
                self._python_substep(fused, inputs, held, outputs, segments, ints, times[TB_EDGE])
                chain_ints[:] = (chain.raw_index, chain.odr_index, chain.steps)
                times[TB_TIME] = chain.time_s
                bank_time[0] = chain.bank.time_s
        self._book(chain_ints, times, bank_time)
        self._finish_inputs(stamps, motions, n, ints, segments)
        add_counters(triad.counters, counts.tolist())
        rows = int(ints[K_ROW])
        return outputs[3][:rows].copy(), outputs[0][:rows].copy(), outputs[1][:rows].copy(), ends

    def _book(self, chain_ints: np.ndarray, times: np.ndarray, bank_time: np.ndarray) -> None:
        """Write the kernel's copy of the chain's state back into the chain."""
        chain = self.triad.chain
        chain.raw_index, chain.odr_index, chain.steps = (int(v) for v in chain_ints)
        chain.time_s = float(times[TB_TIME])
        chain.bank.time_s = float(bank_time[0])

    def _python_substep(self, fused, inputs, held, outputs, segments, ints, edge: float) -> None:
        """Finish the sub-step the kernel handed back, as ``TriadKernel.segments`` does, and move on."""
        triad = self.triad
        chain = triad.chain
        path = chain.path
        i, row, raw_at = int(ints[K_INPUT]), int(ints[K_ROW]), int(ints[K_RAW_AT])
        (triad_f, triad_i, large_prev), _, bias_draws, _ = triad.kernel_path.arenas()
        fout, bout, extra, out_stamps = outputs
        odr_index = chain.odr_index
        extras = (*(field[i] for field in held), triad_f, triad_i, large_prev, bias_draws, fout, bout, extra, row)
        bits, k, n_odr = path.complete(path.kernels.triad_substep, fused, inputs, edge, raw_at, extras,
                                       int(ints[K_RESULT]))
        if n_odr:
            out_stamps[row:row + n_odr] = [chain.origin_s + (odr_index + r) * chain.odr_period_s
                                           for r in range(n_odr)]
            triad.counters["readings"] += n_odr
            if bits & S_EVENTS:
                triad.kernel_path.count_events(bits, extra[row:row + n_odr])
        segments[ints[K_SEGMENTS]] = (raw_at, k)
        ints[K_SEGMENTS] += 1
        ints[K_RAW_AT] = raw_at + k * (1 + 2 * chain.count)
        ints[K_ROW] = row + n_odr
        ints[K_SUB] += 1

    def _finish_inputs(self, stamps: np.ndarray, motions: MotionBlock, n: int, ints, segments) -> None:
        """Book what ``update_rows`` books per input: time, motion, counters; the last input's raw segments."""
        if not n:
            return
        triad = self.triad
        triad.counters["updates"] += n
        triad.counters["readings"] += int(ints[K_READINGS])
        triad.time_s = max(triad.time_s, float(stamps.max()))
        triad.motion = motions.motion(n - 1)
        triad.book_raw_segments([(int(a), int(k)) for a, k in segments[:ints[K_SEGMENTS]]] if ints[K_N_SUB]
                                else None)
