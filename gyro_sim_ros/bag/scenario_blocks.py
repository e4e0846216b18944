"""A scenario's samples in blocks, for ``bag record``: the node's inputs and the bag's CDR of a block.

In a one-step record the whole input is known in advance, so it is made a block of samples
at a time (:func:`input_blocks`: :func:`gyro_sim_ros.scenarios.iter_state_blocks`' arrays,
stamped as :func:`~gyro_sim_ros.bag.record.serialized_samples` stamps them), and each block
is used twice:

* :func:`sample_block` (main process): the block's samples as the node's decoder
  (:mod:`gyro_sim_ros.ros.cdr`) reads its base-motion messages, as arrays (a
  :class:`~gyro_sim_ros.motion_input.SampleBlock`, whose ``raw(i)`` is the decoder's RawSample),
  the same floats without the CDR round trip (float64 in CDR is exact, so they are
  equal bit for bit: ``test_bag_blocks.py`` checks them against the decoder for every message
  type);
* :class:`BlockEncoder` (writer process): the base-motion and truth CDR of the block, the
  bytes of ``scenario record``'s templates (:meth:`TemplateEncoder.encode_many`).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from fractions import Fraction
from types import SimpleNamespace
from typing import Iterator, NamedTuple

import numpy as np

from gyro_sim_ros.bag.record import (
    TEMPLATE_FIELDS,
    WorldPosition,
    checked_scenario,
    motion_template,
    stamps_grid,
    truth_template,
)
from gyro_sim_ros.bag.topics import MESSAGE_TYPES, NS_PER_S
from gyro_sim_ros.motion_input import RawSample, SampleBlock
from gyro_sim_ros.scenarios import StateBlock, iter_state_blocks


class InputBlock(NamedTuple):
    """Consecutive samples of a scenario: their stamps = log times [ns] and states."""

    log_ns: list
    states: StateBlock


@dataclass(frozen=True)
class ScenarioInput:
    """A scenario's samples in blocks (:func:`input_blocks`).

    Attributes
    ----------
    topic, msgtype : str
        The base-motion topic and its ROS 2 type.
    message_type, frame_id : str
        As ``scenario record``'s arguments.
    total : int
        About how many samples there are (for progress fractions).
    blocks : iterator of InputBlock
    """

    topic: str
    msgtype: str
    message_type: str
    frame_id: str
    total: int
    blocks: Iterator[InputBlock]


def input_blocks(name: str, rate_hz: float, duration_s: float | None, message_type: str,
                 frame_id: str, topic: str, start_ns: int, scenario_seed: int | None,
                 size: int) -> ScenarioInput:
    """Return scenario ``name``'s samples in blocks of ``size``, as ``serialized_samples`` has them.

    The same arguments and checks (InputError) as :func:`~gyro_sim_ros.bag.record_scenario`.
    """
    scenario = checked_scenario(name, rate_hz, duration_s, message_type, frame_id, topic,
                                start_ns, scenario_seed)
    rate = Fraction(float(rate_hz))
    # a TwistStamped carries neither orientation nor specific force: no attitude integration
    states = iter_state_blocks(scenario, float(rate_hz), duration_s, attitude=message_type != "twist_stamped")
    length_s = scenario.duration_s if duration_s is None else duration_s

    def blocks() -> Iterator[InputBlock]:
        k = 0
        for chunk in states:
            for at in range(0, len(chunk.t_s), size):
                rows = StateBlock(*(getattr(chunk, f.name)[at:at + size]
                                    for f in dataclasses.fields(StateBlock)))
                n = len(rows.t_s)
                yield InputBlock([start_ns + ns for ns in stamps_grid(k, n, rate)], rows)
                k += n
    return ScenarioInput(topic, MESSAGE_TYPES[message_type], message_type, frame_id,
                         max(1, int(length_s * float(rate_hz)) + 1), blocks())


def sample_block(message_type: str, frame_id: str, block: InputBlock) -> SampleBlock:
    """Return the samples as the node's decoder gives them, as a :class:`SampleBlock`.

    The decoder of the base-motion message :func:`input_blocks` records for ``message_type``
    (``decode_twist_stamped``, ``decode_imu``, ``decode_odometry``: the header stamp, the
    frame, the fields the message carries, a present covariance, an all-zero quaternion as
    None: ``SampleBlock.raw``).
    """
    s = block.states
    w = s.angular_velocity
    if message_type == "twist_stamped":
        return SampleBlock(block.log_ns, w, linear_velocity=s.linear_velocity, frame_id=frame_id)
    if message_type == "imu":
        return SampleBlock(block.log_ns, w, specific_force=s.specific_force, orientation=s.orientation,
                           frame_id=frame_id)
    return SampleBlock(block.log_ns, w, linear_velocity=s.linear_velocity, orientation=s.orientation,
                       frame_id=frame_id)


def raw_samples(message_type: str, frame_id: str, block: InputBlock) -> list[tuple[RawSample, int]]:
    """Return (RawSample, stamp [ns]) of each sample of :func:`sample_block`."""
    samples = sample_block(message_type, frame_id, block)
    return [(samples.raw(i), ns) for i, ns in enumerate(block.log_ns)]


class BlockEncoder:
    """The base-motion and truth CDR of :class:`InputBlock` s, in order (stateful: Odometry's position)."""

    def __init__(self, message_type: str, frame_id: str) -> None:
        self.message_type = message_type
        self.motion = motion_template(message_type, frame_id)
        self.truth = truth_template(frame_id)
        self.position = WorldPosition() if message_type == "odometry" else None

    def encode(self, block: InputBlock) -> tuple[list, list]:
        """Return (base-motion CDR, truth CDR) of every sample of ``block`` (bytes each)."""
        return tuple([row.tobytes() for row in rows] for rows in self.encode_rows(block))

    def encode_rows(self, block: InputBlock) -> tuple[np.ndarray, np.ndarray]:
        """Return (base-motion CDR, truth CDR) of every sample of ``block``: uint8 rows (N, bytes)."""
        sec, nanosec = np.divmod(np.array(block.log_ns, dtype=np.int64), NS_PER_S)
        s = block.states
        columns = [getattr(s, name) for name in TEMPLATE_FIELDS[self.message_type]]
        if self.position is not None:          # the trapezoidal integral, sample by sample
            columns.insert(0, np.array([self.position.advance(SimpleNamespace(
                orientation=q, linear_velocity=v), ns).tolist() for q, v, ns in zip(
                    s.orientation.tolist(), s.linear_velocity.tolist(), block.log_ns,
                    strict=True)]).reshape(-1, 3))
        return (self.motion.encode_rows(sec, nanosec, np.hstack(columns)),
                self.truth.encode_rows(sec, nanosec, s.angular_acceleration))


__all__ = ["BlockEncoder", "InputBlock", "ScenarioInput", "input_blocks", "raw_samples", "sample_block"]
