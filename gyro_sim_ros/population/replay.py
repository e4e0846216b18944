"""``gyro-sim population replay``: every sampled device over one bag's base motion.

The input path is ``bag replay``'s (``bag/replay.py``): the bag's input topic decoded by its
decoders and pushed through gyro_node's :class:`~gyro_sim_ros.pipeline.InputPipeline`
(model time, resets, skips, the motion estimator) to the "triad", here a
:class:`~gyro_sim_ros.sensor.fleet.GyroFleet` of a chunk's devices. That input path does not
depend on the devices, so it runs once per process (:mod:`~gyro_sim_ros.population.replay_input`,
cached by the bag's path and its files' sizes and times), and each chunk steps its fleet through the recorded inputs
:data:`BLOCK_INPUTS` at a time (``GyroFleet.update_block``: one compiled call for every
device and input of a block; the loop of ``update_rows`` bit for bit). ``block_inputs=0``
runs the reference instead: the bag decoded per chunk, the pipeline driving the fleet input
by input (the same rows, byte for byte: ``test_population_replay_blocks.py``). Per device the error statistics of
:mod:`~gyro_sim_ros.population.replay_stats`; ``--bags K`` also writes the output bags of
devices 0..K-1 with ``bag replay``'s writer (the single-device path).

Per device i of seed S: its configuration from ``sample_device(tolerances, nominal, S, i)``,
its noise seed from ``SeedSequence([S, i, 1])`` (:func:`device_noise_seed`), and its
calibration (:data:`CALIBRATIONS`): ``nominal`` (the default) applies the nominal device's
(``nominal_calibration``: what a user who skips per-unit calibration gets), ``factory``
calibrates the device on its own virtual rate table (``characterize.factory_calibration``,
as ``population characterize``'s factory figures; a device whose drive does not lock there
keeps the nominal one, and its row says so). Nothing depends on the chunk, the worker or
the timing.
"""

from __future__ import annotations

import functools
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple

import numpy as np

from gyro_sim_ros.bag._rosbag2 import bag_reader, recovery_of
from gyro_sim_ros.bag.replay import ReplayInput, pipeline_of, replay_bag
from gyro_sim_ros.errors import InputError
from gyro_sim_ros.pipeline import MODEL_T0_NS
from gyro_sim_ros.population.characterize import factory_calibration
from gyro_sim_ros.population.commands import population_identity
from gyro_sim_ros.population.replay_input import bag_identity, replay_input, run_bag
from gyro_sim_ros.population.replay_plots import plot_replay
from gyro_sim_ros.population.replay_stats import ErrorStatistics
from gyro_sim_ros.population.runner import run_population
from gyro_sim_ros.population.sampling import closed_form_figures, sample_device
from gyro_sim_ros.population.tables import summary_rows, write_rows
from gyro_sim_ros.population.tolerances import ToleranceSet
from gyro_sim_ros.sensor.calibration import Calibration, CalibrationError
from gyro_sim_ros.sensor.config import SensorConfig
from gyro_sim_ros.sensor.fleet import GyroFleet, nominal_calibration
from gyro_sim_ros.sensor.readings import LargeDeflectionWarning

CALIBRATIONS = ("nominal", "factory")
"""``--calibration`` choices: the nominal device's calibration on every device, or each its own."""
FACTORY_FAILED = "nominal (factory: drive did not lock)"
"""A device's ``calibration`` column when ``factory`` could not calibrate it."""

BLOCK_INPUTS = 500
"""Inputs per ``GyroFleet.update_block`` call of a chunk (0.5 s of a 1 kHz bag; memory ~D x 0.15 MB)."""

NOISE_STREAM = 1
"""Third entropy word of a device's noise seed (its sampling uses [seed, index])."""


def device_noise_seed(seed: int, index: int) -> int:
    """Return the triad noise seed of device ``index`` of population ``seed`` (64 bits of SeedSequence)."""
    return int(np.random.SeedSequence([seed, index, NOISE_STREAM]).generate_state(1, np.uint64)[0])


class ReplayDevice(NamedTuple):
    """One device of a replay: what its triad is built from, and its ``calibration`` column."""

    config: SensorConfig
    calibration: Calibration
    noise_seed: int
    calibration_used: str


@dataclass(frozen=True)
class ReplayJob:
    """What a replay chunk needs (picklable: shipped to the Dask workers)."""

    bag: str
    topic: str
    tolerances: ToleranceSet
    nominal: SensorConfig
    calibration: Calibration          # the nominal device's
    seed: int
    backend: str | None = None
    calibration_mode: str = "nominal"   # one of CALIBRATIONS
    block_inputs: int = BLOCK_INPUTS    # inputs per GyroFleet.update_block call; 0: per input (the reference)

    def device(self, index: int) -> ReplayDevice:
        """Return device ``index``: its config, calibration, noise seed and the calibration used."""
        config = sample_device(self.tolerances, self.nominal, self.seed, index)[0]
        calibration, used = nominal_calibration(self.calibration, config), "nominal"
        if self.calibration_mode == "factory":
            try:
                calibration, used = factory_calibration(config, self.backend), "factory"
            except CalibrationError:
                used = FACTORY_FAILED
        return ReplayDevice(config, calibration, device_noise_seed(self.seed, index), used)


def replay_rows(job: ReplayJob, indices: range) -> list[dict]:
    """Replay the bag through the devices ``indices`` as one fleet; one row of figures per device."""
    devices = [job.device(i) for i in indices]
    replay = _replay_blocks if job.block_inputs else _replay_per_input
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", LargeDeflectionWarning)     # counted in the saturation figures
        statistics, counts = replay(job, devices)
    return [{"index": i, **closed_form_figures(device.config), "calibration": device.calibration_used, **row,
             **counts} for i, device, row in zip(indices, devices, statistics.rows(), strict=True)]


def _fleet(job: ReplayJob, devices: list[ReplayDevice], start_time_s: float) -> GyroFleet:
    """Return the fleet of ``devices`` powered on at ``start_time_s``."""
    return GyroFleet.build([d.config for d in devices], [d.noise_seed for d in devices], start_time_s,
                           [d.calibration for d in devices], backend=job.backend)


def _replay_blocks(job: ReplayJob, devices: list[ReplayDevice]) -> tuple[ErrorStatistics, dict]:
    """Step the fleet over the bag's recorded input (``replay_input``), ``job.block_inputs`` inputs per call."""
    inputs = replay_input(job.bag, job.topic, job.nominal.electronics.output_rate_hz)
    statistics = ErrorStatistics(len(devices), MODEL_T0_NS / 1e9)
    for segment in inputs.segments:
        fleet = _fleet(job, devices, segment.start_s)
        for stamps_s, motions in segment.blocks(job.block_inputs):
            stamps, floats, flags, _ = fleet.update_block(stamps_s, motions)
            statistics.add(stamps, floats, flags)
    return statistics, {"inputs": inputs.inputs, "rejected_inputs": inputs.rejected_inputs,
                        "resets": inputs.resets}


def _replay_per_input(job: ReplayJob, devices: list[ReplayDevice]) -> tuple[ErrorStatistics, dict]:
    """Run the reference: the bag decoded here, each input through the node's pipeline to the fleet."""
    pipeline = pipeline_of(functools.partial(_fleet, job, devices), job.nominal.electronics.output_rate_hz)
    statistics = ErrorStatistics(len(devices), MODEL_T0_NS / 1e9)
    inputs, rejected = run_bag(job.bag, job.topic, pipeline,
                               lambda advance: statistics.add(advance.stamps, advance.floats, advance.flags))
    return statistics, {"inputs": inputs, "rejected_inputs": rejected, "resets": pipeline.resets}


def replay_population(bag: Path, tolerances: ToleranceSet, nominal: SensorConfig, n_devices: int, seed: int,
                      out_dir: Path, *, topic: str | None = None, bags: int = 0, workers: int = 0,
                      scheduler: str | None = None, chunk_size: int | None = None, progress: bool = False,
                      calibration: Calibration | None = None, backend: str | None = None,
                      calibration_mode: str = "nominal", notify=None, block_inputs: int = BLOCK_INPUTS) -> list[dict]:
    """Replay ``bag`` through ``n_devices`` devices; write ``OUT/replay.csv``, its summary, PNGs, bags.

    The input topic is resolved (and the bag checked) here, before any device runs; a truncated
    bag is read up to its last complete chunk (as ``bag replay``), and ``notify(line)``, if
    given, gets the line saying what was recovered.
    ``calibration``: the nominal device's (default: calibrated here); ``calibration_mode``: one
    of :data:`CALIBRATIONS` (module docstring), recorded in the rows, the summary and ``run.json``.

    Returns
    -------
    list of dict
        The rows of ``replay.csv``.

    Raises
    ------
    InputError
        An unreadable bag, no or an ambiguous input topic, an ``--out`` holding another run.
    """
    from gyro_sim_ros.sensor.calibration import calibrate
    if calibration_mode not in CALIBRATIONS:
        raise InputError(f"calibration must be one of {', '.join(CALIBRATIONS)}, got {calibration_mode!r}")
    out_dir, bag = Path(out_dir), Path(bag)
    with bag_reader(bag) as reader:
        topic = ReplayInput.resolve(reader, bag, topic).topic
        recovery = recovery_of(reader)
    if recovery is not None and notify is not None:
        notify(f"truncated:  {recovery.line()}")
    if calibration is None:
        calibration = calibrate(nominal)
    if block_inputs < 0:
        raise InputError(f"block_inputs must be >= 0, got {block_inputs}")
    job = ReplayJob(str(bag.resolve()), topic, tolerances, nominal, calibration, seed, backend, calibration_mode,
                    block_inputs)
    identity = {**population_identity("replay", tolerances, nominal, seed), "bag_sha256": bag_identity(bag),
                "topic": topic, "calibration": calibration_mode}
    rows = run_population(functools.partial(replay_rows, job), n_devices, out_dir, "replay", identity,
                          chunk_size=chunk_size, workers=workers, scheduler=scheduler, progress=progress)
    write_rows(out_dir / "replay.csv", rows)
    write_rows(out_dir / "replay_summary.csv",
               [{"quantity": r.pop("quantity"), "calibration": calibration_mode, **r} for r in summary_rows(rows)])
    plot_replay(rows, out_dir, f"{len(rows)} devices over {bag.name} ({topic}), {tolerances.name}, seed {seed}")
    for index in range(min(bags, n_devices)):
        write_device_bag(job, index, out_dir)
    return rows


def write_device_bag(job: ReplayJob, index: int, out_dir: Path) -> Path:
    """Write device ``index``'s output bag (``bag replay``) to ``OUT/bags/device_<index>``; kept if complete."""
    path = out_dir / "bags" / f"device_{index:07d}"
    if (path / "metadata.yaml").exists():
        return path                        # written by an earlier run of the same folder
    device = job.device(index)
    path.parent.mkdir(parents=True, exist_ok=True)
    replay_bag(job.bag, path, job.topic, seed=device.noise_seed, config=device.config, calibration=device.calibration)
    return path


__all__ = ["BLOCK_INPUTS", "CALIBRATIONS", "FACTORY_FAILED", "ReplayDevice", "ReplayJob", "device_noise_seed",
           "replay_rows", "replay_population", "write_device_bag",
           "bag_identity"]
