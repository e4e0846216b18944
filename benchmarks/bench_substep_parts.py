"""The parts of a locked triad sub-step (``sensor.kernels.triad_substep``), each looped alone in numba.

A default ``GyroTriad`` is locked in (1.5 s of 1 kHz changing motion, ``update_rows``); the
arguments of its next ``triad_substep`` call are copied, and each part's kernel is called N
times in a compiled loop on a copy of those arenas (CPU µs per call, the minimum of ``--runs``
loops: the least disturbed on a shared machine):

- **full**: ``triad_substep`` itself, a new closed-form operator every call (its cache cleared);
- **normals**: the sub-step's 12 + 6 K standard normal draws (``standard_normal_into``);
- **operator**: ``physics.kernels.closed_form_into`` of the sub-step's coefficients;
- **propagation**: ``propagate_half_into`` to the K raw samples (K = 84 of the default device);
- **electronics**: the raw-sample work (noise add, ADC, I/Q products, the low-passes, the ODR
  phasors: ``_sample_work``).

full - (the four parts) is the rest: feature rows, beam inputs, drive loops, readings, calls;
each part is also printed as its share of the full sub-step. Compare two trees by running this
script with each on ``PYTHONPATH``, alternately.

Run: ``PYTHONPATH=$PWD .venv/bin/python benchmarks/bench_substep_parts.py [--calls N] [--runs R]``
"""

from __future__ import annotations

import argparse
import copy
import math
import os
import time

import numba
import numpy as np

from gyro_sim_ros.physics import kernels as physics_kernels
from gyro_sim_ros.physics.motion import BaseMotion
from gyro_sim_ros.sensor import GyroTriad, SensorConfig, calibrate
from gyro_sim_ros.sensor import _kernel_layout as layout
from gyro_sim_ros.sensor import kernels as sensor_kernels

_arrays = sensor_kernels._chain_arrays          # the kernels' internals, on purpose
_sample_work = sensor_kernels._sample_work


def _motion(t: float) -> BaseMotion:
    phase = 2 * np.pi * 3.0 * t + np.array([0.0, 2.0, 4.0])
    return BaseMotion(angular_velocity=0.4 * np.sin(phase), angular_acceleration=0.4 * 2 * np.pi * 3.0 * np.cos(phase),
                      acceleration=0.3 * np.cos(phase), gravity=np.array([0.0, 0.0, -9.81]))


def locked_call() -> tuple:
    """Return (the triad, a copy of the arguments of its next ``triad_substep`` call), locked in.

    The arenas hold the addresses of the triad's Generators' states: keep the triad alive.
    """
    config = SensorConfig()
    triad = GyroTriad(config, seed=1, calibration=calibrate(config))
    for i in range(1, 1501):
        triad.update_rows(i * 1e-3, _motion(i * 1e-3))
    captured = []
    original = sensor_kernels.triad_substep

    def spy(*args):
        captured.append(copy.deepcopy(args))
        return original(*args)

    sensor_kernels.triad_substep = spy
    try:
        triad.update_rows(1.501, _motion(1.501))
    finally:
        sensor_kernels.triad_substep = original
    return triad, captured[0]


@numba.njit
def _loop_full(n, a):
    info_at = a[2][layout.L_INFO]
    result = 0
    for _ in range(n):
        a[0][info_at] = 0.0                  # operator cache invalid: a new operator every call
        result += sensor_kernels.triad_substep(*a)
    return result


@numba.njit
def _loop_normals(n, arena_f, arena_c, arena_i, draws, k):
    bitgen = _arrays(arena_f, arena_c, arena_i)[16]
    for _ in range(n):
        sensor_kernels.standard_normal_into(bitgen, draws[:12 + 6 * k])


@numba.njit
def _engine_inputs(arena_f, arena_c, arena_i, inputs, draws, h):
    """Return the sub-step's feature rows through the linear map (as ``_chain_substep`` makes them)."""
    arrays = _arrays(arena_f, arena_c, arena_i)
    params, matrix, drive = arrays[0], arrays[1], arrays[11]
    count = drive.shape[1]
    tip_force = np.zeros((count, 2))
    amplitude = np.zeros((count, 2))
    for b in range(count):
        tip_force[b, 0] = draws[2 * b] * math.sqrt(params[layout.P_PSD2] / (2.0 * h))
        tip_force[b, 1] = draws[2 * b + 1] * math.sqrt(params[layout.P_PSD3] / (2.0 * h))
        amplitude[b, 0] = draws[2 * count + 2 * b] * math.sqrt(2.0 * params[layout.P_PSD2] / (2.0 * h))
        amplitude[b, 1] = (draws[2 * count + 2 * b + 1] * math.sqrt(2.0 * params[layout.P_PSD3] / (2.0 * h))
                           + drive[layout.D_FORCE, b])
    out = np.empty((count, matrix.shape[1]))
    physics_kernels.linear_map(inputs[0], inputs[1], tip_force, inputs[2], amplitude, matrix, out)
    return out


@numba.njit
def _loop_operator(n, arena_f, arena_c, arena_i, out):
    arrays = _arrays(arena_f, arena_c, arena_i)
    params, scales, blocks, tip_output, packed, info = arrays[0], arrays[2], arrays[3], arrays[4], arrays[7], arrays[9]
    n_coeffs = int(params[layout.P_N_COEFFS])
    conservative = np.zeros(out.shape[0], dtype=np.bool_)
    min_rate = 0.0
    for _ in range(n):
        _, min_rate = physics_kernels.closed_form_into(out[:, :n_coeffs], scales, blocks, tip_output, conservative,
                                                       False, packed, False)
    info[1] = min_rate


@numba.njit
def _loop_propagation(n, arena_f, arena_c, arena_i, out, h, first_offset, k, tips, carrier, start):
    arrays = _arrays(arena_f, arena_c, arena_i)
    params, packed, info, states, drive = arrays[0], arrays[7], arrays[9], arrays[10], arrays[11]
    n_coeffs = int(params[layout.P_N_COEFFS])
    size = states.shape[1]
    new_states = np.empty_like(states)
    for _ in range(n):
        physics_kernels.propagate_half_into(
            packed, info[1], start, out[:, n_coeffs:n_coeffs + size], out[:, n_coeffs + size:],
            drive[layout.D_OMEGA], drive[layout.D_THETA], h, np.empty(0), True, first_offset,
            params[layout.P_SPACING], k, params[layout.P_REGULAR], carrier, tips, new_states)


@numba.njit
def _loop_electronics(n, arena_f, arena_c, arena_i, flags, k, n_odr, raw_index, odr_index, tips, draws, carrier,
                      raw):
    (params, _, _, _, _, sos_sense, sos_drive, _, _, _, _, drive, _, z_state, zi_sense,
     zi_drive, _) = _arrays(arena_f, arena_c, arena_i)
    count = drive.shape[1]
    times = raw[:k]
    measured = raw[k:k * (1 + 2 * count)].reshape((count, k, 2))
    rows = n_odr + 1
    stamps = np.empty(rows)
    rows_f = np.empty((rows, 3, count))
    rows_c = np.empty((rows, count), dtype=np.complex128)
    rows_b = np.empty((rows, 2, count), dtype=np.bool_)
    for _ in range(n):
        _sample_work(params, raw_index, odr_index, n_odr, tips, draws, 4 * count, carrier, sos_sense, zi_sense,
                     sos_drive, zi_drive, z_state, drive, flags, times, measured, stamps, rows_f, rows_c, rows_b)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--calls", type=int, default=1000, help="kernel calls per timed loop")
    parser.add_argument("--runs", type=int, default=9, help="timed loops per part (the minimum is printed)")
    args = parser.parse_args()
    triad, call = locked_call()
    arena_f, arena_c, arena_i, flags = call[:4]
    inputs, end_s, start_s, raw_index, odr_index = call[5:10]
    params = arena_f[arena_i[layout.L_PARAMS]:arena_i[layout.L_PARAMS] + layout.N_PARAMS]
    h = end_s - start_s
    origin = params[layout.P_ORIGIN]
    k = math.ceil((end_s - origin) * params[layout.P_RAW_RATE] - 1e-9) - raw_index
    first_offset = max(origin + float(raw_index) * params[layout.P_SPACING] - start_s, 0.0)
    n_odr = 0
    while origin + float(odr_index + n_odr) * params[layout.P_ODR_PERIOD] <= end_s + 1e-12:
        n_odr += 1
    ready = copy.deepcopy(call)             # the sub-step's draws, operator and tips, made once
    _loop_normals(1, ready[0], ready[1], ready[2], ready[11], k)
    draws = ready[11].copy()
    out = _engine_inputs(arena_f, arena_c, arena_i, inputs, draws, h)
    count = inputs.shape[1]
    tips, carrier = np.empty((count, k, 2)), np.empty((count, k), dtype=complex)
    _loop_operator(1, ready[0], ready[1], ready[2], out)
    start = _arrays(ready[0], ready[1], ready[2])[10].copy()
    _loop_propagation(1, ready[0], ready[1], ready[2], out, h, first_offset, k, tips, carrier, start)

    def parts(n: int) -> dict:
        a, r = copy.deepcopy(call), copy.deepcopy(ready)
        loops = {
            "full": lambda: _loop_full(n, a),
            "normals": lambda: _loop_normals(n, a[0], a[1], a[2], a[11], k),
            "operator": lambda: _loop_operator(n, r[0], r[1], r[2], out),
            "propagation": lambda: _loop_propagation(n, r[0], r[1], r[2], out, h, first_offset, k, tips, carrier,
                                                     start),
            "electronics": lambda: _loop_electronics(n, a[0], a[1], a[2], a[3], k, n_odr, raw_index, odr_index,
                                                     tips, draws.copy(), carrier, a[14])}
        times = {}
        for name, loop in loops.items():
            begin = time.process_time()
            loop()
            times[name] = (time.process_time() - begin) / max(n, 1) * 1e6
        return times

    parts(2)                                  # compile
    best = {}
    for _ in range(args.runs):
        for name, value in parts(args.calls).items():
            best[name] = min(best.get(name, math.inf), value)
    rest = best["full"] - sum(v for name, v in best.items() if name != "full")
    print(f"triad sub-step parts, K = {k} raw samples x {count} beams, CPU us per call (min of {args.runs} x "
          f"{args.calls}; load average {os.getloadavg()[0]:.2f})")
    print("  " + "  ".join(f"{name} {value:.2f}" for name, value in best.items()) + f"  rest {rest:.2f}")
    shares = {name: value for name, value in best.items() if name != "full"} | {"rest": rest}
    print("  share of the full sub-step: " + "  ".join(f"{name} {value / best['full']:.0%}"
                                                    for name, value in shares.items()))
    del triad                                 # (alive until here: the arenas point into its Generators)


if __name__ == "__main__":
    main()
