"""Numba kernel cache: compile it ahead of the node's first start, and tell whether a start will compile.

The kernels (``physics/kernels.py``, ``sensor/kernels.py``) are ``cache=True`` numba functions.
The first process that calls one compiles it (~25 s per module on a 2-core VM) and saves the
machine code in numba's cache for the *installed* package; later processes load it (< 1 s).
The cache is, in numba's order: under ``NUMBA_CACHE_DIR`` when that is set; else the
``__pycache__`` folder beside the installed source file when it is writable (a venv, a colcon
``install/``); else numba's per-user cache. An entry holds the source file's mtime and size, so
a reinstall makes it stale (numba then compiles again and overwrites it).

:func:`warm_up` runs what ``gyro_node`` runs at start-up (the virtual rate-table calibration and
:func:`exercise_triad`, with the same argument types), so afterwards the node's first start finds
every kernel it calls in the cache, and the node's start-up (``exercise_triad`` again) loads them
all before the first input. It also steps a small :class:`~gyro_sim_ros.sensor.fleet.GyroFleet`
(:func:`exercise_fleet`), so the first ``population replay`` of an install and its Dask workers
load the fleet kernel instead of compiling it (1-2 min), and the block paths (:func:`exercise_block`:
``update_block`` of a triad and of a fleet). ``gyro-sim warmup`` runs it; ``make
install`` does that after installing, and colcon users run it once after ``colcon build`` (docs/PACKAGING.md).
:func:`kernel_cache_status` tells, without compiling anything, whether the cache holds them
(the node says so, with a time estimate, before it starts compiling or calibrating).
"""

from __future__ import annotations

import importlib
import time
from dataclasses import dataclass

import numpy as np

from gyro_sim_ros.physics.backend import cached_dispatchers, default_backend
from gyro_sim_ros.physics.motion import BaseMotion, MotionBlock
from gyro_sim_ros.sensor.calibration import calibrate
from gyro_sim_ros.sensor.config import SensorConfig
from gyro_sim_ros.sensor.fleet import GyroFleet
from gyro_sim_ros.sensor.triad import GyroTriad

KERNEL_MODULES = ("gyro_sim_ros.physics.kernels", "gyro_sim_ros.sensor._normal_kernel", "gyro_sim_ros.sensor.kernels",
                  "gyro_sim_ros.sensor.fleet_kernels", "gyro_sim_ros.sensor.block_kernels")
"""The modules whose ``cache=True`` kernels :func:`warm_up` compiles."""

BLOCK_KERNELS = ("gyro_sim_ros.sensor.block_kernels.triad_block", "gyro_sim_ros.sensor.block_kernels.fleet_block")
"""The block stepping's entry kernels (``update_block``), compiled or loaded by :func:`warm_up` too."""

ENTRY_KERNELS = ("gyro_sim_ros.sensor.kernels.chain_substep", "gyro_sim_ros.sensor.kernels.triad_substep")
"""The kernels the node calls (the others are compiled into them): what a start needs cached.

Near-resonant sub-steps run inside them too (the engine's exprel branch), so no input reaches
the engine's stand-alone kernels (:func:`exercise_triad` checks the paths)."""

WARMED_KERNELS = ENTRY_KERNELS + ("gyro_sim_ros.sensor.fleet_kernels.fleet_substep",) + BLOCK_KERNELS
"""The entry kernels :func:`warm_up` compiles or loads: the node's, the fleet's (``population replay``)
and the block stepping's."""

# Start-up estimates on a 2-core VM (measured with `gyro-sim warmup`, see docs/PACKAGING.md): compiling
# both kernel modules, loading them from the cache, and the rate-table calibration itself.
COMPILE_ESTIMATE_S = 45.0
LOAD_ESTIMATE_S = 1.0
CALIBRATION_ESTIMATE_S = 3.0


@dataclass(frozen=True)
class KernelCacheReport:
    """What :func:`warm_up` did.

    Attributes
    ----------
    backend : str
        ``"numba"``, or ``"numpy"`` (nothing to compile: numba missing or GYRO_SIM_NO_NUMBA=1).
    compiled : int
        Kernel overloads compiled (and saved to the cache) by this run.
    loaded : int
        Kernel overloads loaded from the cache.
    cache_dirs : tuple of str
        Where numba keeps the cache of each kernel module.
    seconds : float
        Wall time of the run [s].
    """

    backend: str
    compiled: int
    loaded: int
    cache_dirs: tuple
    seconds: float

    def summary(self) -> str:
        """One line for a person."""
        if self.backend != "numba":
            return f"backend {self.backend}: no numba kernels to compile ({self.seconds:.1f} s)"
        return (f"numba kernels: {self.compiled} compiled, {self.loaded} loaded from the cache "
                f"in {self.seconds:.1f} s; cache: {', '.join(self.cache_dirs)}")


def _dispatcher(qualified_name: str):
    module_name, name = qualified_name.rsplit(".", 1)
    return getattr(importlib.import_module(module_name), name)


def kernel_cache_status() -> bool | None:
    """Tell whether numba's cache holds fresh machine code for every kernel the node calls.

    True if it does, False if a start will compile (no cache yet, or a stale one after a reinstall); None when
    it cannot be told (numpy backend, or a numba whose cache index this does not know how to
    read: it reads numba's own index file, the check numba makes before loading). Imports the
    kernel modules (and numba, ~0.5 s) but compiles nothing.
    """
    if default_backend() != "numba":
        return None
    try:
        return all(bool(_dispatcher(name)._cache._cache_file._load_index()) for name in ENTRY_KERNELS)
    except Exception:  # an unknown numba layout: say nothing rather than something wrong
        return None


def startup_notice() -> str:
    """Return the node's start-up log line: what it is about to do and about how long it takes."""
    return notice_for(kernel_cache_status())


def notice_for(cached: bool | None) -> str:
    """Return :func:`startup_notice` for a :func:`kernel_cache_status` result."""
    calibration = f"the virtual rate-table calibration (~{CALIBRATION_ESTIMATE_S:.0f} s unless cached)"
    if default_backend() != "numba":
        return f"preparing the sensor (numpy backend): {calibration}"
    if cached:
        return (f"preparing the sensor: numba kernels from their cache (~{LOAD_ESTIMATE_S:.0f} s), "
                f"then {calibration}")
    if cached is False:
        return (f"preparing the sensor: compiling the numba kernels (once per install, "
                f"~{COMPILE_ESTIMATE_S:.0f} s on 2 cores; `gyro-sim warmup` after installing does it ahead), "
                f"then {calibration}")
    return (f"preparing the sensor: numba kernels (compiled once per install, ~{COMPILE_ESTIMATE_S:.0f} s, "
            f"unless cached), then {calibration}")


def exercise_triad(triad) -> None:
    """Update ``triad`` (powered on at 0 s) through every kernel path an input can take.

    A regular step (``update``, the fused sensor kernels), ``update_rows`` (the node's call) and
    a step of 1 ns: a near-resonant sub-step (``|rate| h`` below the regular threshold,
    ``propagation.REGULAR_THRESHOLD``), the engine's exprel branch. Inputs stamped just after an
    output instant take that path (stamp jitter, the step of a skip): any kernel it needed and
    the warm-up had not loaded would be compiled inside the node's input callback (a 15-40 s
    stall of the input on a 2-core machine, issue 14); ``test_warmup`` checks that none is.
    """
    motion = BaseMotion()
    triad.update(1e-3, motion)
    triad.update_rows(2e-3, motion)
    triad.update_rows(2e-3 + 1e-9, motion)


def exercise_fleet(config: SensorConfig, calibration) -> None:
    """Step a two-device :class:`~gyro_sim_ros.sensor.fleet.GyroFleet` through :func:`exercise_triad`'s paths.

    Its numba path is ``fleet_kernels.fleet_substep`` (one call per sub-step for the fleet). The
    kernel's signatures depend on the argument types only, so two copies of one device compile
    what any population's devices call.
    """
    fleet = GyroFleet.build([config, config], [0, 1], 0.0, [calibration, calibration])
    motion = BaseMotion()
    fleet.update_rows(1e-3, motion)
    fleet.update_rows(2e-3, motion)
    fleet.update_rows(2e-3 + 1e-9, motion)


def exercise_block(config: SensorConfig, calibration) -> None:
    """Step ``update_block`` of a triad and of a two-device fleet through every path a block can take.

    A block of regular inputs, a repeated stamp and a 1 ns step (near-resonant sub-step), and
    the sub-steps the block kernels hand back to Python (drive not ready yet: counts).
    """
    stamps = np.array([1e-3, 2e-3, 2e-3, 2e-3 + 1e-9, 4.5e-3])
    motions = MotionBlock.from_motions([BaseMotion()] * stamps.size)
    GyroTriad(config, seed=0, start_time_s=0.0, calibration=calibration).update_block(stamps, motions)
    GyroFleet.build([config, config], [0, 1], 0.0, [calibration, calibration]).update_block(stamps, motions)


def warm_up(config: SensorConfig | None = None) -> KernelCacheReport:
    """Compile (or load) every kernel the node and the fleet use, into numba's cache of this installation.

    Runs what ``gyro_node`` does at start-up: :func:`~gyro_sim_ros.sensor.calibration.calibrate`
    on ``config`` (default: the ``table3`` preset, the node's default) and one update of a triad;
    then :func:`exercise_fleet`.
    The kernels' argument types do not depend on the configuration's values, so any valid
    configuration compiles the same overloads.
    """
    start = time.perf_counter()
    backend = default_backend()
    config = SensorConfig.preset("table3") if config is None else config
    calibration = calibrate(config, use_cache=False)
    exercise_triad(GyroTriad(config, seed=0, start_time_s=0.0, calibration=calibration))
    exercise_fleet(config, calibration)
    exercise_block(config, calibration)
    if backend != "numba":
        return KernelCacheReport(backend, 0, 0, (), time.perf_counter() - start)
    compiled = loaded = 0
    cache_dirs = []
    for module_name in KERNEL_MODULES:
        dispatchers = cached_dispatchers(vars(importlib.import_module(module_name)))
        compiled += sum(sum(d.stats.cache_misses.values()) for d in dispatchers)
        loaded += sum(sum(d.stats.cache_hits.values()) for d in dispatchers)
        cache_dirs.append(dispatchers[0].stats.cache_path)
    return KernelCacheReport(backend, compiled, loaded, tuple(dict.fromkeys(cache_dirs)),
                             time.perf_counter() - start)


__all__ = ["BLOCK_KERNELS", "ENTRY_KERNELS", "KERNEL_MODULES", "WARMED_KERNELS", "KernelCacheReport",
           "exercise_block", "exercise_fleet", "exercise_triad", "kernel_cache_status",
           "notice_for", "startup_notice", "warm_up"]
