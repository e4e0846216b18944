"""The numba path of ``GyroTriad.update``: one ``kernels.triad_substep`` call per sub-step.

Each call computes the beam inputs of the held IMU motion, runs the chain's sub-step and
turns its ODR instants into readings (calibration, bias terms, clipping, flags, counts),
written to pooled output blocks; :class:`TriadKernel` makes the triad's arenas
(``_kernel_layout.py``: TF, TI, TB), runs the calls through ``ChainKernel.step`` and turns
the blocks into GyroReadings or the plain lists of ``update_rows``.
"""

from __future__ import annotations

import math
import warnings

import numpy as np

from gyro_sim_ros.sensor._chain_kernel import bit_generator_pointers
from gyro_sim_ros.sensor._kernel_layout import (
    C_ADC_CLIPS,
    C_LARGE,
    C_NOT_READY,
    C_SATURATIONS,
    N_COUNTS,
    N_EXTRA,
    N_FIELDS,
    N_FLAGS,
    N_TRIAD_PARAMS,
    S_COUNTS,
    S_EVENTS,
    S_WARN,
    T_BIAS_ACTIVE,
    T_DEFL_LIMIT,
    T_GM_SCALE,
    T_LIMIT,
    T_PHI,
    T_ROT_IM,
    T_ROT_RE,
    T_SF,
    T_WALK_SCALE,
    T_ZRO,
    TI_BITGEN,
    TI_INCR,
    TI_LEVER,
    TI_SIZE,
    X_DEFL,
    X_WARN,
)
from gyro_sim_ros.sensor.readings import GyroReading, LargeDeflectionWarning, large_deflection_message

_POOL = 64            # readings per block of output arrays


def add_counters(counters: dict, counts: list) -> None:
    """Add a sub-step's (or a block's summed) counts, ``counts`` by their C_* index, to a triad's ``counters``."""
    counters["saturations"] += counts[C_SATURATIONS]
    counters["adc_clips"] += counts[C_ADC_CLIPS]
    counters["large_deflections"] += counts[C_LARGE]
    counters["drive_not_ready"] += counts[C_NOT_READY]


class TriadKernel:
    """The numba stepping of ``triad``, a ``GyroTriad`` (module docstring; not annotated: no import cycle).

    ``setup`` (made on the first update, after the chain's): the triad's arenas for
    ``kernels.triad_substep`` (TF, TI, TB: mounting, readout constants and state, the bias
    Generator's pointers), the (3, B, 3) beam-input buffer, the bias-draw scratch, and whether
    numpy makes the bias draws; ``bias.state`` and the warning state are rebound to views of
    the arenas. ``pool``: the output blocks of the next readings (see :meth:`_new_pool`).
    """

    def __init__(self, triad) -> None:
        self.triad = triad
        self.setup = None
        self.pool = (np.empty((0, N_FIELDS, 3)),)
        self.pool_at = 0
        self.raw_segments: list[tuple[int, int]] = []

    def __getstate__(self) -> dict:
        """Pickle / deepcopy without the arenas.

        They hold the address of the bias Generator's state: the copy makes its own on its first
        update.
        """
        return {"triad": self.triad}

    def __setstate__(self, state: dict) -> None:
        self.__init__(state["triad"])

    def _setup(self) -> tuple:
        """:attr:`setup`, made on the first call."""
        setup = self.setup
        if setup is None:
            triad = self.triad
            cal = triad.calibration
            ele = triad.config.electronics
            bias = triad.bias
            values = {T_ROT_RE: math.cos(cal.demod_phase_rad), T_ROT_IM: -math.sin(cal.demod_phase_rad),
                      T_SF: cal.scale_factor_m_per_rad_s, T_ZRO: cal.zero_rate_output_m, T_LIMIT: ele.range_rad_s,
                      T_DEFL_LIMIT: ele.small_deflection_limit, T_PHI: bias.phi, T_GM_SCALE: bias.gm_scale,
                      T_WALK_SCALE: bias.walk_scale, T_BIAS_ACTIVE: float(bias.active)}
            tparams = np.zeros(N_TRIAD_PARAMS)
            for index, value in values.items():
                tparams[index] = value
            lever = np.zeros((0, 3)) if triad.no_lever_arms else triad.lever_arms
            triad_f = np.concatenate([np.ravel(triad.rotations_t), np.ravel(lever), tparams, np.ravel(bias.state)])
            bias.state = triad_f[triad_f.size - bias.state.size:].reshape(bias.state.shape)
            bitgen = bit_generator_pointers(bias.rng).astype(np.int64)
            triad_i = np.zeros(TI_SIZE, dtype=np.int64)
            triad_i[TI_LEVER] = lever.shape[0]
            triad_i[TI_BITGEN:] = bitgen
            triad.large_prev = np.array(triad.large_prev, dtype=bool)
            setup = self.setup = ((triad_f, triad_i, triad.large_prev), np.zeros((3, 3, 3)),
                                  np.empty(6 * triad.chain.path.max_instants), not bitgen[0])
        return setup

    def arenas(self) -> tuple:
        """Return :attr:`setup`, made on the first call (the batched path's way in)."""
        return self.setup or self._setup()

    def count_events(self, bits: int, extra: np.ndarray) -> None:
        """Count and warn the rarer outcomes (S_EVENTS ``bits``) of a sub-step's readings ``extra``."""
        triad_i = self.arenas()[0][1]
        self._events(bits, triad_i[TI_INCR:TI_INCR + N_COUNTS], extra)

    def segments(self, stamp: float) -> list[tuple]:
        """Step to ``stamp`` (> now), one kernel call per sub-step (``update``'s stepping).

        Returns, per sub-step with readings, (first ODR index, its output blocks (see
        :meth:`_new_pool`), first row, number of readings).
        """
        triad = self.triad
        chain = triad.chain
        path = chain.path
        fused = path.setup()
        (triad_f, triad_i, large_prev), inputs, bias_draws, numpy_bias_draws = self.setup or self._setup()
        kernels = path.kernels
        start = chain.time_s
        total = stamp - start
        # (total <= loop period: one sub-step, as max(1, ceil(total / period - 1e-9)) says)
        period = triad.loop_period_s
        n_sub = 1 if total <= period else max(1, math.ceil(total / period - 1e-9))
        edges = (stamp,) if n_sub == 1 else chain.substep_edges(stamp, n_sub)
        motion = triad.motion
        out = []
        segments = []
        raw_at = 0
        rows = path.max_instants
        for edge in edges:
            at = self.pool_at
            pool = self.pool
            if at + rows > pool[0].shape[0]:
                pool = self._new_pool(rows)
                at = 0
            fout, bout, extra = pool
            if numpy_bias_draws:
                bias = triad.bias
                if bias.active:
                    bias.rng.standard_normal(out=bias_draws[:6 * path.grid(edge)[5]])
            if not fused[1]:                    # every engine step in numpy: it needs the beam inputs first
                inputs[0], inputs[1], inputs[2] = triad.beam_inputs(motion)
            odr_index = chain.odr_index
            bits, k, n_odr = path.step(
                kernels.triad_substep, fused, inputs, edge, raw_at,
                (motion.velocity, motion.acceleration, motion.angular_velocity, motion.angular_acceleration,
                 motion.gravity, triad_f, triad_i, large_prev, bias_draws, fout, bout, extra, at))
            segments.append((raw_at, k))
            raw_at += k * (1 + 2 * chain.count)       # times (K,), measured (B, K, 2)
            if not n_odr:
                continue
            self.pool_at = at + n_odr
            triad.counters["readings"] += n_odr
            if bits & S_EVENTS:
                self._events(bits, triad_i[TI_INCR:TI_INCR + N_COUNTS], extra[at:at + n_odr])
            out.append((odr_index, pool, at, n_odr))
        self.raw_segments = segments
        return out

    def readings(self, segments) -> list[GyroReading]:
        """Return the GyroReadings of :meth:`segments`' blocks.

        Each field is its own (3,) row of the blocks (written once, by the kernel).
        """
        readings = []
        origin, period = self.triad.chain.origin_s, self.triad.chain.odr_period_s
        new = object.__new__
        set_dict = object.__setattr__
        for odr_index, (fout, bout, _), at, n_odr in segments:
            floats = list(fout[at:at + n_odr].reshape(-1, 3))
            flags = list(bout[at:at + n_odr].reshape(-1, 3))
            for r in range(n_odr):
                rate, in_phase, quad, true_rate, drive_amp, sense_amp = floats[6 * r:6 * r + 6]
                ready, saturated, large = flags[3 * r:3 * r + 3]
                reading = new(GyroReading)          # frozen dataclass: its fields set directly
                set_dict(reading, "__dict__", {
                    "stamp_s": origin + (odr_index + r) * period,     # the kernel's stamp (same operations)
                    "rate_rad_s": rate, "in_phase": in_phase, "quadrature": quad,
                    "true_rate_rad_s": true_rate, "drive_amplitude_m": drive_amp, "sense_amplitude_m": sense_amp,
                    "drive_ready": ready, "saturated": saturated, "large_deflection": large})
                readings.append(reading)
        return readings

    def rows(self, segments) -> tuple[list, list, list]:
        """Return ``update_rows``' lists of :meth:`segments`' blocks."""
        if len(segments) == 1:                 # the usual case: one sub-step
            ((odr_index, (fout, bout, _), at, n_odr),) = segments
            chain = self.triad.chain
            return ([chain.origin_s + (odr_index + r) * chain.odr_period_s for r in range(n_odr)],
                    fout[at:at + n_odr].tolist(), bout[at:at + n_odr].tolist())
        stamps: list = []
        floats: list = []
        flags: list = []
        for segment in segments:
            s, f, b = self.rows((segment,))
            stamps += s
            floats += f
            flags += b
        return stamps, floats, flags

    def raw(self) -> tuple[np.ndarray, np.ndarray]:
        """Return (t (K,), measured (B, K, 2)) of the last update, copied out of the raw scratch."""
        raw = self.triad.chain.path.raw_scratch
        b = self.triad.chain.count
        return (np.concatenate([raw[at:at + k] for at, k in self.raw_segments]),
                np.concatenate([raw[at + k:at + k * (1 + 2 * b)].reshape(b, k, 2) for at, k in self.raw_segments],
                               axis=1))

    def _new_pool(self, rows: int) -> tuple:
        """Make the output blocks for the next ``_POOL`` (at least ``rows``) readings.

        (R, N_FIELDS, 3) float fields, (R, N_FLAGS, 3) flags, (R, N_EXTRA) extra (X_* entries).
        """
        size = max(rows, _POOL)
        pool = self.pool = (np.empty((size, N_FIELDS, 3)), np.empty((size, N_FLAGS, 3), dtype=bool),
                            np.empty((size, N_EXTRA)))
        return pool

    def _events(self, result: int, incr: np.ndarray, extra: np.ndarray) -> None:
        """Handle the rarer outcomes of a ``triad_substep``.

        Counts (saturation, ADC clips, large deflections, drive not ready) and large-deflection
        warnings (reported at the caller of update).
        """
        if result & S_COUNTS:
            add_counters(self.triad.counters, incr.tolist())
        if result & S_WARN:
            limit = self.triad.config.electronics.small_deflection_limit
            for row in extra:
                if row[X_WARN]:
                    warnings.warn(large_deflection_message(row[X_DEFL:X_DEFL + 3].max(), limit),
                                  LargeDeflectionWarning, stacklevel=5)
