"""One step, one bag: a scenario's input, its truth and the node's outputs (``gyro-sim bag record``).

The bag ``scenario record`` + ``bag replay --copy-others`` would give, byte for byte, made in
blocks of :data:`BLOCK_INPUTS` samples (the whole input is known in advance):

* the scenario is sampled as arrays (:mod:`gyro_sim_ros.bag.scenario_blocks`), the node's
  inputs of each block the same arrays (a SampleBlock, the fields the node's decoder reads);
* the node's pipeline takes the block (:meth:`~gyro_sim_ros.pipeline.InputPipeline.push_block`:
  the estimator and the triad on runs of plain samples, any sample that is not the plain
  case through the replay's per-input push);
* a second process (:mod:`gyro_sim_ros.bag.writer_process`) encodes the input, truth and
  output messages and writes and compresses the MCAP, on the other core, in the replay's
  message order (input, its readings, truth).

No intermediate bag; Ctrl-C / SIGTERM finalize the one bag with the blocks computed so far.
"""

from __future__ import annotations

import warnings
from pathlib import Path
from typing import Callable

from gyro_sim_ros.bag._rosbag2 import prepare_out_dir, sensor_qos
from gyro_sim_ros.bag.interrupts import deferred_interrupts, raise_if_interrupted
from gyro_sim_ros.bag.mcap_storage import DEFAULT_COMPRESSION
from gyro_sim_ros.bag.record import RECORD_QOS_DEPTH
from gyro_sim_ros.bag.replay import (
    ReplayInput,
    check_compression,
    node_pipeline,
    published_variance,
    push_input,
)
from gyro_sim_ros.bag.scenario_blocks import BlockEncoder, InputBlock, ScenarioInput, input_blocks, sample_block
from gyro_sim_ros.bag.summary import ReplaySummary, ReplayTally
from gyro_sim_ros.bag.topics import START_NS, TRUTH_TOPIC, VECTOR3STAMPED
from gyro_sim_ros.bag.writer_process import Block, WriterProcess

#: Inputs per block handed to the writer process (0.5 s at 1 kHz): the interrupt latency.
BLOCK_INPUTS = 500


def scenario_connection(conn_id: int, topic: str, msgtype: str):
    """Return a rosbags Connection as a reader would give it (a sensor publisher's QoS)."""
    from rosbags.interfaces import Connection, ConnectionExtRosbag2
    return Connection(conn_id, topic, msgtype, None, "", 0,
                      ConnectionExtRosbag2("cdr", [sensor_qos(RECORD_QOS_DEPTH)]), None)


def record_scenario_bag(name: str, out_dir: object, duration_s: float | None = None,
                        seed: int = 0, message_type: str = "twist_stamped",
                        rate_hz: float = 1000.0, compression: str = DEFAULT_COMPRESSION,
                        preset: str = "table3", config=None, calibration=None,
                        progress: Callable[[int, int], None] | None = None,
                        frame_id: str = "base_link", topic: str = "/base_motion",
                        start_ns: int = START_NS,
                        scenario_seed: int | None = None) -> ReplaySummary:
    """Record scenario ``name`` with the emulated gyro's outputs as one rosbag2 folder.

    Parameters
    ----------
    name, duration_s, message_type, rate_hz, frame_id, topic, start_ns, scenario_seed
        As :func:`~gyro_sim_ros.bag.record_scenario` (``scenario_seed``: the base seed of
        the scenario's random terms; ``seed`` is the gyro's noise seed).
    out_dir : path
        The bag folder to create (new or empty).
    seed, preset, config, calibration
        As :func:`~gyro_sim_ros.bag.replay_bag`.
    compression : str
        MCAP chunk compression preset.
    progress : callable or None
        ``progress(done, total)`` in base-motion samples, every 1000 and at the end.

    Returns
    -------
    ReplaySummary
        Of the replay part (``input_path`` is the scenario name).

    Raises
    ------
    InputError
        Unknown scenario, bad arguments, an existing non-empty ``out_dir``, a write
        error (the half-written bag is removed). Ctrl-C / SIGTERM finalize the bag
        written so far and are re-raised.
    """
    from gyro_sim_ros.bag.replay import check_replay_args
    from gyro_sim_ros.sensor import calibrate
    config = check_replay_args(seed, preset, config, calibration)
    check_compression(compression)
    scenario_input = input_blocks(name, rate_hz, duration_s, message_type, frame_id, topic,
                                  start_ns, scenario_seed, BLOCK_INPUTS)
    out_path = prepare_out_dir(out_dir)
    motion = scenario_connection(1, scenario_input.topic, scenario_input.msgtype)
    truth = scenario_connection(2, TRUTH_TOPIC, VECTOR3STAMPED)
    source = ReplayInput.of_connections(Path(f"scenario:{name}"), [motion], [truth],
                                        scenario_input.total)
    if calibration is None:
        calibration = calibrate(config)
    with deferred_interrupts():
        return _record(source, scenario_input, out_path, config, calibration, int(seed),
                       progress, compression)


def _record(source: ReplayInput, scenario_input: ScenarioInput, out_path: Path, config,
            calibration, seed: int, progress, compression: str) -> ReplaySummary:
    """Run the node's pipeline on the scenario block by block; the writer process writes the bag."""
    from gyro_sim_ros.sensor.triad import LargeDeflectionWarning
    pipeline = node_pipeline(config, calibration, seed)
    variance = published_variance(pipeline)
    tally = ReplayTally()
    encoder = BlockEncoder(scenario_input.message_type, scenario_input.frame_id)

    def encode_inputs(inputs: InputBlock) -> tuple:
        return (inputs.log_ns, *encoder.encode_rows(inputs))
    with WriterProcess(out_path, source, variance, compression, encode_inputs) as writer, \
            warnings.catch_warnings():
        warnings.simplefilter("ignore", LargeDeflectionWarning)   # counted instead
        for inputs in scenario_input.blocks:
            writer.send(_block(inputs, scenario_input, pipeline, tally))
            raise_if_interrupted()
            if progress is not None:
                progress(tally.inputs, source.message_count)
        tally.take_readings(writer.finish())
    return tally.summary(str(source.path), str(out_path), source.topic, source.msgtype,
                         pipeline, variance)


def _block(inputs: InputBlock, scenario_input: ScenarioInput, pipeline,
           tally: ReplayTally) -> Block:
    """Push a block of the scenario's samples through the node's pipeline (as the replay does).

    The samples as the node's decoder reads them, as arrays (:func:`sample_block`), then
    :meth:`InputPipeline.push_block`, whose samples that are not the plain case go through
    the replay's own per-input push.
    """
    tally.count_inputs(inputs.log_ns)
    samples = sample_block(scenario_input.message_type, scenario_input.frame_id, inputs)
    readings = pipeline.push_block(samples, lambda raw, ns: push_input(pipeline, raw, ns, tally))
    return Block(inputs, readings.ends, readings.stamps_ns, readings.floats, readings.flags)


__all__ = ["record_scenario_bag", "scenario_connection", "BLOCK_INPUTS"]
