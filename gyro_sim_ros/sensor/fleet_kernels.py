"""Numba kernel of the batched fleet path: the sub-step of many triads in one compiled call.

:func:`fleet_substep` runs ``kernels.triad_substep`` (the single triad's compiled sub-step,
the same machine code path) for every device of a fleet in one loop, so the per-call and
per-step Python of ``_triad_kernel.TriadKernel`` and ``_chain_kernel.ChainKernel`` is paid
once per sub-step of the whole fleet instead of once per device. Each device keeps its own
arenas (state, constants, Generators' pointers), passed as one numba typed list of tuples; the
held IMU motion is shared. Per device the arithmetic is that of the single triad, so a
device stepped here gives the single triad's outputs bit for bit (test/test_sensor_fleet.py).

Imported on the first batched sub-step (``physics.backend.kernel_module``), not with the
package; numba's cache is flushed when a file compiled in changed (see ``kernels.py``).
"""

from __future__ import annotations

import numba

from gyro_sim_ros.physics.backend import cached_dispatchers, refresh_stale_caches
from gyro_sim_ros.sensor.kernels import TRIAD_SUBSTEP_SOURCES, triad_substep


@numba.njit(cache=True)
def fleet_substep(devices, end_s, start_s, raw_index, odr_index, no_tips, no_carrier, velocity, acceleration,
                  angular_velocity, angular_acceleration, gravity, row0, results):
    """Do one ``triad_substep`` (draws in the kernel, no numpy engine step) for every device.

    ``devices``: a typed list with, per device, the tuple of its ``triad_substep`` arrays
    (arena_f, arena_c, arena_i, flags, spring, inputs, draws, raw, triad_f, triad_i,
    large_prev, bias_draws, fout, bout, extra) — one list argument, as each list costs numba
    ~8 us to unbox per call; ``raw_index``, ``odr_index`` (D,) int64 its chain's next raw and
    ODR indices; ``results`` (D,) int64 receives each device's ``triad_substep`` result (a
    device whose result has S_NOT_DONE bits is finished by the caller,
    ``ChainKernel.complete``). Raw samples are written at the start of each device's raw
    scratch.
    """
    for d in range(len(devices)):
        a = devices[d]
        results[d] = triad_substep(a[0], a[1], a[2], a[3], a[4], a[5], end_s, start_s, raw_index[d], odr_index[d],
                                   False, a[6], no_tips, no_carrier, a[7], 0, velocity, acceleration,
                                   angular_velocity, angular_acceleration, gravity, a[8], a[9], a[10], a[11], a[12],
                                   a[13], a[14], row0)


# numba's cache does not follow the code and constants compiled in from other files
refresh_stale_caches(__name__.rsplit(".", 1)[-1], cached_dispatchers(globals()), TRIAD_SUBSTEP_SOURCES)
