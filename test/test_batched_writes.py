"""Batched bag writes give the bytes of one write per message (``bag/batched_writes.py``)."""

from __future__ import annotations

import io
import random

import pytest
from mcap.reader import make_reader
from mcap.writer import CompressionType, IndexType, Writer

from gyro_sim_ros.bag.batched_writes import BatchedWriter, BulkMcapWriter


def _messages(count: int, seed: int) -> list:
    rng = random.Random(seed)
    t = 1_700_000_000_000_000_000
    out = []
    for _ in range(count):
        t += rng.choice((0, 0, 1_000_000, 3))        # repeated and increasing log times
        out.append((rng.randint(1, 3), t - rng.choice((0, 0, 5)), rng.randbytes(rng.randint(0, 300))))
    return out


def _file(writer_class, messages, bulk: bool, chunk_size: int, compression) -> bytes:
    stream = io.BytesIO()
    writer = writer_class(stream, chunk_size=chunk_size, compression=compression,
                          index_types=IndexType.CHUNK | IndexType.MESSAGE | IndexType.METADATA,
                          enable_crcs=True)
    writer.start(profile="ros2", library="test")
    schema = writer.register_schema("a/msg/B", "ros2msg", b"float64 x")
    for topic in ("/a", "/b", "/c"):
        writer.register_channel(topic, "cdr", schema, {"k": topic})
    if bulk:
        for at in range(0, len(messages), 97):         # batches that do not fit the chunks
            writer.add_messages(messages[at:at + 97])
    else:
        for channel, ns, data in messages:
            writer.add_message(channel, ns, data, ns)
    writer.add_metadata("rosbag2", {"serialized_metadata": "x"})
    writer.finish()
    return stream.getvalue()


@pytest.mark.parametrize("compression", [CompressionType.NONE, CompressionType.ZSTD,
                                         CompressionType.LZ4])
@pytest.mark.parametrize("chunk_size", [1, 700, 4096, 1 << 20])
def test_bulk_writer_writes_the_per_message_bytes(compression, chunk_size):
    messages = _messages(1500, seed=chunk_size)
    expected = _file(Writer, messages, False, chunk_size, compression)
    assert _file(BulkMcapWriter, messages, True, chunk_size, compression) == expected
    read = [(c.id, m.log_time, m.data) for _, c, m in
            make_reader(io.BytesIO(expected)).iter_messages(log_time_order=False)]
    assert read == messages                    # the reference file holds what was written


def test_batched_writer_keeps_the_rosbags_counts(tmp_path):
    from rosbags.rosbag2 import Reader

    from gyro_sim_ros.bag._rosbag2 import bag_writer, typestore
    messages = _messages(600, seed=1)
    folders = {}
    for mode in ("single", "batched"):
        folder = folders[mode] = tmp_path / mode / "bag"
        folder.parent.mkdir()
        with bag_writer(folder, "mcap", "zstd_fast") as writer:
            conns = {i: writer.add_connection(f"/t{i}", "std_msgs/msg/Empty", typestore=typestore())
                     for i in (1, 2, 3)}
            batched = BatchedWriter(writer, max_messages=50)
            for channel, ns, data in messages:
                if mode == "single":
                    writer.write(conns[channel], ns, data)
                else:
                    batched.write(conns[channel], ns, data)
                    batched.flush_if_full()
            batched.flush()
    for name in ("metadata.yaml", "bag.mcap"):
        assert (folders["single"] / name).read_bytes() == (folders["batched"] / name).read_bytes()
    with Reader(folders["batched"]) as reader:
        assert reader.message_count == 600
        assert [(c.id, ns, bytes(d)) for c, ns, d in reader.messages()] == \
            sorted(messages, key=lambda m: m[1])


def test_frames_of_topics_place_each_message():
    import numpy as np

    from gyro_sim_ros.bag.message_frames import TopicRows, frames_of_messages, frames_of_topics
    rng = np.random.default_rng(3)
    order = rng.permutation(60)                     # three topics interleaved at random
    parts, expected = [], [None] * 60
    for channel, (at, size) in enumerate(((0, 7), (20, 0), (45, 40)), start=1):
        positions = order[at:at + {0: 20, 20: 25, 45: 15}[at]]
        log_ns = rng.integers(0, 10**12, len(positions))
        payloads = rng.integers(0, 256, (len(positions), size), dtype=np.uint8)
        parts.append(TopicRows(channel, positions, log_ns, payloads))
        for p, ns, row in zip(positions.tolist(), log_ns.tolist(), payloads, strict=True):
            expected[p] = (channel, ns, row.tobytes())
    frames = frames_of_topics(parts)
    assert list(frames.messages()) == expected
    reference = frames_of_messages(expected)        # the per-message framing: the same records
    assert frames.records.tobytes() == reference.records.tobytes()
    assert frames.starts.tolist() == reference.starts.tolist()
    with pytest.raises(ValueError, match="each once"):
        frames_of_topics([parts[0]._replace(positions=np.zeros(20, dtype=np.int64))] + parts[1:])


@pytest.mark.parametrize("periodic", [True, False])
def test_frames_of_a_repeating_order_are_the_per_message_frames(periodic):
    # a block of inputs making two readings each: per period 1 + 2 x 3 + 1 messages on four
    # channels; the second case swaps two messages of one period (scattered instead)
    import numpy as np

    from gyro_sim_ros.bag.message_frames import TopicRows, frames_of_messages, frames_of_topics
    rng = np.random.default_rng(4)
    periods, layout = 30, [1, 2, 3, 4, 2, 3, 4, 5]          # channel of each place in a period
    channel_of = np.tile(layout, periods)
    if not periodic:
        channel_of[[9, 10]] = channel_of[[10, 9]]
    parts = []
    for channel, size in zip((1, 2, 3, 4, 5), (9, 20, 0, 13, 4), strict=True):
        positions = np.flatnonzero(channel_of == channel)
        parts.append(TopicRows(channel, positions, rng.integers(0, 10**12, len(positions)),
                               rng.integers(0, 256, (len(positions), size), dtype=np.uint8)))
    expected = [None] * len(channel_of)
    for part in parts:
        for p, ns, row in zip(part.positions.tolist(), part.log_ns.tolist(), part.payloads, strict=True):
            expected[p] = (part.channel, ns, row.tobytes())
    frames = frames_of_topics(parts)
    assert list(frames.messages()) == expected
    assert frames.records.tobytes() == frames_of_messages(expected).records.tobytes()


def test_frames_reach_a_storage_without_write_frames_one_by_one(tmp_path):
    from rosbags.rosbag2 import Reader

    from gyro_sim_ros.bag._rosbag2 import bag_writer, typestore
    from gyro_sim_ros.bag.batched_writes import write_frames
    from gyro_sim_ros.bag.message_frames import frames_of_messages
    messages = _messages(120, seed=2)
    with bag_writer(tmp_path / "bag", "sqlite3") as writer:
        for i in (1, 2, 3):
            writer.add_connection(f"/t{i}", "std_msgs/msg/Empty", typestore=typestore())
        write_frames(writer, frames_of_messages(messages))
    with Reader(tmp_path / "bag") as reader:
        assert sorted((c.id, ns, bytes(d)) for c, ns, d in reader.messages()) == sorted(messages)
