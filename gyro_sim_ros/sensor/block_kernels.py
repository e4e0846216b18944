"""Numba kernels of the block stepping: many inputs (and devices) per compiled call.

:func:`triad_block` does ``GyroTriad.update_rows`` for a block of N inputs: per input the
sub-step edges of ``TriadKernel.segments`` (``SensorChain.substep_edges``, the same
operations), per sub-step the single triad's compiled sub-step ``kernels.triad_substep``
(called, not copied: the same arithmetic, so the same readings bit for bit) and the chain's
bookkeeping of ``ChainKernel.complete`` (raw and ODR indices, times, step count) and the
counts of ``TriadKernel._events`` (summed into ``counts``, added to the triad's counters by
the caller: drive not ready during the lock-in, saturations, clips stay compiled). It returns
early, with the sub-step it reached, at the first sub-step that needs Python (a status with
S_NOT_DONE or S_WARN bits: the numpy engine step, scratch to grow, a large-deflection warning) or
when the reading outputs are full; the caller (``_block_kernel.TriadBlock``) finishes that
sub-step through the single path and calls again. :func:`fleet_block` does the same for the D
devices of a fleet, devices innermost (all devices' sub-step j before any device's j + 1).

The state the Python side keeps as attributes (the chain's indices and times) travels in
two small arrays, ``ints`` (K_* entries) and ``times`` (T_* entries of :data:`BLOCK_TIMES`),
read at the start and written back before returning.
"""

from __future__ import annotations

import math

import numba

from gyro_sim_ros.physics.backend import cached_dispatchers, refresh_stale_caches
from gyro_sim_ros.sensor._kernel_layout import (
    BLOCK_DONE,
    BLOCK_FULL,
    BLOCK_PYTHON,
    BLOCK_SPLIT,
    BLOCK_UNEVEN,
    K_INPUT,
    K_MAX_INSTANTS,
    K_N_SUB,
    K_RAW_AT,
    K_READINGS,
    K_RESULT,
    K_ROW,
    K_SEGMENTS,
    K_SUB,
    N_COUNTS,
    R_K_MASK,
    R_K_SHIFT,
    R_ODR_SHIFT,
    S_COUNTS,
    S_NOT_DONE,
    S_WARN,
    TB_EDGE,
    TB_LOOP_PERIOD,
    TB_ODR_PERIOD,
    TB_ORIGIN,
    TB_START,
    TB_TIME,
    TI_INCR,
)
from gyro_sim_ros.sensor.kernels import TRIAD_SUBSTEP_SOURCES, triad_substep_views, triad_views


@numba.njit(cache=True)
def substep_count(total, period):
    """Sub-steps of an input ``total`` seconds after the last (``TriadKernel.segments``' rule)."""
    if total <= period:
        return 1
    n_sub = math.ceil(total / period - 1e-9)
    return 1 if n_sub < 1 else n_sub


@numba.njit(cache=True)
def substep_edge(start, stamp, j, n_sub):
    """End of sub-step ``j`` of ``n_sub`` from ``start`` to ``stamp`` (``SensorChain.substep_edges``)."""
    if j == n_sub - 1:
        return stamp
    return start + (stamp - start) * float(j + 1) / float(n_sub)


@numba.njit(cache=True)
def start_input(stamp, ints, times):
    """Return the sub-steps of the current input (``ints[K_N_SUB]``), found at its start (K_SUB 0).

    There: 0 when ``stamp`` is not after the chain's time (nothing to step), else
    :func:`substep_count`, and ``times[TB_START]`` the chain's time.
    """
    if ints[K_SUB] == 0:
        ints[K_N_SUB] = 0
        if stamp > times[TB_TIME]:
            times[TB_START] = times[TB_TIME]
            ints[K_N_SUB] = substep_count(stamp - times[TB_TIME], times[TB_LOOP_PERIOD])
    return ints[K_N_SUB]


@numba.njit(cache=True)
def add_counts(triad_i, counts):
    """Add a sub-step's counts (``triad_i[TI_INCR:]``, C_* entries) to ``counts`` (N_COUNTS,)."""
    for c in range(N_COUNTS):
        counts[c] += triad_i[TI_INCR + c]


@numba.njit(cache=True)
def triad_block(arena_f, arena_c, arena_i, flags, spring, inputs, draws, raw, triad_f, triad_i, large_prev,
                bias_draws, no_tips, no_carrier, stamps, velocity, acceleration, angular_velocity,
                angular_acceleration, gravity, fout, bout, extra, out_stamps, ends, segments, ints, chain_ints,
                times, bank_time, counts):
    """Step one triad through the block's inputs from ``ints[K_INPUT]``, sub-step ``ints[K_SUB]``.

    ``arena_f`` .. ``bias_draws``: the triad's ``triad_substep`` arrays; ``stamps`` (N,) and the
    held motions' fields (N, 3) (row i: the motion held up to ``stamps[i]``, the one before
    input i); outputs from row ``ints[K_ROW]``: ``fout`` (R, N_FIELDS, 3), ``bout``, ``extra``,
    ``out_stamps`` (R,), ``ends`` (N,), and ``segments`` (S, 2) the (raw_at, K) of the current
    input's sub-steps. ``chain_ints`` = [raw_index, odr_index, steps], ``times`` (T_*) and
    ``bank_time`` (1,): the chain's state, updated; ``counts`` (N_COUNTS,) the C_* counts of the
    sub-steps done here, summed. Returns BLOCK_DONE, BLOCK_PYTHON (sub-step
    ``ints[K_SUB]`` of input ``ints[K_INPUT]`` ended at ``times[TB_EDGE]`` with status
    ``ints[K_RESULT]``, nothing booked), BLOCK_FULL (outputs full: nothing done for that
    sub-step) or BLOCK_SPLIT (more sub-steps than ``segments`` holds).
    """
    beams = inputs.shape[1]
    n_inputs = stamps.shape[0]
    max_instants = ints[K_MAX_INSTANTS]
    views = triad_views(arena_f, arena_c, arena_i, triad_f, triad_i)     # once for the block
    i = ints[K_INPUT]
    while i < n_inputs:
        stamp = stamps[i]
        if ints[K_SUB] == 0:                          # the input's start: its sub-steps
            ints[K_SEGMENTS] = 0
            ints[K_RAW_AT] = 0
        n_sub = start_input(stamp, ints, times)
        if n_sub > segments.shape[0]:
            return BLOCK_SPLIT
        for j in range(ints[K_SUB], n_sub):
            row = ints[K_ROW]
            if row + max_instants > fout.shape[0]:
                ints[K_SUB] = j
                return BLOCK_FULL
            edge = substep_edge(times[TB_START], stamp, j, n_sub)
            start = times[TB_TIME]
            raw_at = ints[K_RAW_AT]
            result = triad_substep_views(views, flags, spring, inputs, edge, start, chain_ints[0], chain_ints[1],
                                         False, draws, no_tips, no_carrier, raw, raw_at, velocity[i],
                                         acceleration[i], angular_velocity[i], angular_acceleration[i], gravity[i],
                                         large_prev, bias_draws, fout, bout, extra, row)
            if result & (S_NOT_DONE | S_WARN):
                ints[K_INPUT] = i
                ints[K_SUB] = j
                ints[K_RESULT] = result
                times[TB_EDGE] = edge
                return BLOCK_PYTHON
            if result & S_COUNTS:
                add_counts(triad_i, counts)
            k = (result >> R_K_SHIFT) & R_K_MASK
            n_odr = result >> R_ODR_SHIFT
            for r in range(n_odr):                    # TriadKernel.rows' stamps (same operations)
                out_stamps[row + r] = times[TB_ORIGIN] + float(chain_ints[1] + r) * times[TB_ODR_PERIOD]
            chain_ints[0] += k                        # ChainKernel.complete's bookkeeping
            chain_ints[1] += n_odr
            chain_ints[2] += 1
            bank_time[0] += edge - start
            times[TB_TIME] = edge
            segments[ints[K_SEGMENTS], 0] = raw_at
            segments[ints[K_SEGMENTS], 1] = k
            ints[K_SEGMENTS] += 1
            ints[K_RAW_AT] = raw_at + k * (1 + 2 * beams)        # times (K,), measured (B, K, 2)
            ints[K_ROW] = row + n_odr
            ints[K_READINGS] += n_odr
        ends[i] = ints[K_ROW]
        ints[K_SUB] = 0
        i += 1
        ints[K_INPUT] = i
    return BLOCK_DONE


@numba.njit(cache=True)
def fleet_block(devices, no_tips, no_carrier, stamps, velocity, acceleration, angular_velocity, angular_acceleration,
                gravity, fout, bout, extra, out_stamps, ends, ints, chain_ints, times, bank_time, results, counts):
    """Step a fleet's D devices through the block's inputs from ``ints[K_INPUT]``, sub-step ``ints[K_SUB]``.

    :func:`triad_block` for D devices, devices innermost: ``devices`` a typed list with, per
    device, the tuple (arena_f, arena_c, arena_i, flags, spring, inputs, draws, raw, triad_f,
    triad_i, large_prev, bias_draws) of its ``triad_substep`` arrays (raw samples written at
    the start of its raw scratch, as ``fleet_kernels.fleet_substep``); outputs (D, R, ...) from
    row ``ints[K_ROW]``; ``chain_ints`` (D, 3) and ``bank_time`` (D,) each chain's state;
    ``times`` the chain time shared by all; ``counts`` (D, N_COUNTS). Every device does the
    sub-step; one whose status has S_NOT_DONE or S_WARN bits is left unbooked (``results`` (D,) holds every device's
    status) and BLOCK_PYTHON returned after the sub-step, the others booked. Returns as
    :func:`triad_block`, or BLOCK_UNEVEN when the devices crossed different numbers of ODR
    instants.
    """
    n_devices = len(devices)
    n_inputs = stamps.shape[0]
    max_instants = ints[K_MAX_INSTANTS]
    views = [triad_views(a[0], a[1], a[2], a[8], a[9]) for a in devices]       # once for the block
    i = ints[K_INPUT]
    while i < n_inputs:
        stamp = stamps[i]
        n_sub = start_input(stamp, ints, times)
        for j in range(ints[K_SUB], n_sub):
            row = ints[K_ROW]
            if row + max_instants > fout.shape[1]:
                ints[K_SUB] = j
                return BLOCK_FULL
            edge = substep_edge(times[TB_START], stamp, j, n_sub)
            start = times[TB_TIME]
            odr_index = chain_ints[0, 1]
            n_odr_all = -1
            python = False
            for d in range(n_devices):
                a = devices[d]
                result = triad_substep_views(views[d], a[3], a[4], a[5], edge, start, chain_ints[d, 0],
                                             chain_ints[d, 1], False, a[6], no_tips, no_carrier, a[7], 0, velocity[i],
                                             acceleration[i], angular_velocity[i], angular_acceleration[i],
                                             gravity[i], a[10], a[11], fout[d], bout[d], extra[d], row)
                results[d] = result
                if result & (S_NOT_DONE | S_WARN):
                    python = True
                    continue
                if result & S_COUNTS:
                    add_counts(a[9], counts[d])
                k = (result >> R_K_SHIFT) & R_K_MASK
                n_odr = result >> R_ODR_SHIFT
                if n_odr_all >= 0 and n_odr != n_odr_all:
                    return BLOCK_UNEVEN
                n_odr_all = n_odr
                chain_ints[d, 0] += k
                chain_ints[d, 1] += n_odr
                chain_ints[d, 2] += 1
                bank_time[d] += edge - start
            if python:
                ints[K_INPUT] = i
                ints[K_SUB] = j
                times[TB_EDGE] = edge
                return BLOCK_PYTHON
            for r in range(n_odr_all):
                out_stamps[row + r] = times[TB_ORIGIN] + float(odr_index + r) * times[TB_ODR_PERIOD]
            times[TB_TIME] = edge
            ints[K_ROW] = row + n_odr_all
            ints[K_READINGS] += n_odr_all
        ends[i] = ints[K_ROW]
        ints[K_SUB] = 0
        i += 1
        ints[K_INPUT] = i
    return BLOCK_DONE


# numba's cache does not follow the code and constants compiled in from other files
refresh_stale_caches(__name__.rsplit(".", 1)[-1], cached_dispatchers(globals()), TRIAD_SUBSTEP_SOURCES)
