"""Messages written in batches: the same bytes as one ``write`` per message, a fraction of its cost.

Per message, rosbags' ``Writer.write`` -> the storage's ``write`` -> the mcap Writer's
``add_message`` -> its ``ChunkBuilder`` -> ``Message.write`` cost ~20-60 us of Python (five
calls, a record object, eight small ``struct.pack`` and ``BytesIO`` writes): at the ~6000
messages per simulated second of a one-step bag, more than the physics. Here a batch of
(connection, log time, CDR bytes) goes through in one call each level:

* :class:`BatchedWriter` buffers the messages of a bag writer and writes them at sample
  boundaries (:meth:`BatchedWriter.flush`), keeping the rosbags Writer's per-connection
  counts and time span (what ``metadata.yaml`` says);
* the storage's ``write_many`` (:class:`~gyro_sim_ros.bag.mcap_storage.McapStorage`) hands
  the batch to :meth:`BulkMcapWriter.add_messages`, which does what ``add_message`` does per
  message (statistics, message index, the record headers packed by numpy, the chunk closed at the same
  message) with one buffer write per chunk's worth of messages, and each chunk's message
  indexes with one ``struct.pack`` each.

The file is byte-identical to the one-call-per-message path (``test_batched_writes.py``
compares them). ``BulkMcapWriter`` reads the state of mcap 1.6.0's Writer and ChunkBuilder
(``mcap==1.6.0`` is pinned in requirements.txt; the test fails if a new mcap changes them).
A storage without ``write_many`` (rosbags' sqlite3) gets one ``write`` per message.
"""

from __future__ import annotations

import itertools
import struct
from collections import Counter

import numpy as np
from mcap.opcode import Opcode
from mcap.records import MessageIndex
from mcap.writer import Writer

from gyro_sim_ros.bag.interrupts import raise_if_interrupted

#: MCAP Message record: opcode 0x05, record length, channel id, sequence, log time,
#: publish time (then the data).
_MESSAGE_HEAD = struct.Struct("<BQHIQQ")
_MESSAGE_OPCODE = 0x05
_FIXED_BYTES = 2 + 4 + 8 + 8            # the record's fields before the data
_INDEX_HEAD = struct.Struct("<HI")      # MessageIndex: channel id, bytes of its records


class _PackedMessageIndex(MessageIndex):
    """A MessageIndex that writes its (log time, offset) pairs with one ``struct.pack``."""

    def write(self, stream) -> None:
        """Write the record as ``MessageIndex.write`` does."""
        records = self.records
        stream.start_record(Opcode.MESSAGE_INDEX)
        stream.write(_INDEX_HEAD.pack(self.channel_id, len(records) * 16))
        stream.write(struct.pack(f"<{2 * len(records)}Q", *itertools.chain.from_iterable(records)))
        stream.finish_record()


class BulkMcapWriter(Writer):
    """The mcap Writer with :meth:`add_messages`: many ``add_message`` calls in one."""

    def add_messages(self, messages: list) -> None:
        """Add ``(channel_id, log_time, data)`` messages, published at their log time.

        The same file as ``add_message(channel_id, log_time, data, log_time)`` per message,
        in order (chunked writers; otherwise it is that loop): per chunk the messages' record
        headers are packed by numpy in one array and written with their data in one buffer
        write; the statistics, message indexes and the chunk ends are those of the loop.
        """
        builder = self._Writer__chunk_builder
        if not builder:
            for channel_id, log_time, data in messages:
                self.add_message(channel_id, log_time, data, log_time)
            return
        if not messages:
            return
        channels, times, datas = (list(column) for column in zip(*messages, strict=True))
        stats = self._Writer__statistics
        for channel_id, n in Counter(channels).items():        # Writer.add_message: the file's
            stats.channel_message_counts[channel_id] += n      # statistics
        _widen_many(stats, stats.message_count == 0, times)
        stats.message_count += len(times)
        sizes = np.fromiter(map(len, datas), dtype=np.int64, count=len(datas)) + _MESSAGE_HEAD.size
        start = 0
        while start < len(times):          # one chunk (or the rest of the batch) at a time
            buffer = builder.record_writer._buffer          # a new one per chunk
            ends = buffer.tell() + np.cumsum(sizes[start:])
            over = np.flatnonzero(ends > self._Writer__chunk_size)
            stop = start + (int(over[0]) + 1 if len(over) else len(ends))
            _add_to_chunk(builder, buffer, channels[start:stop], times[start:stop],
                          datas[start:stop], (ends[:stop - start] - sizes[start:stop]).tolist())
            if len(over):                  # Writer.__maybe_finalize_chunk: size > chunk_size
                self._Writer__finalize_chunk()
            start = stop


def _widen_many(span, first: bool, times: list) -> None:
    """Take ``times`` into ``span``'s message_start_time / message_end_time (mcap's min / max).

    ``first``: the span holds no message yet (its start is then the first time's, not 0).
    """
    span.message_start_time = min(times) if first else min(span.message_start_time, min(times))
    span.message_end_time = max(span.message_end_time, max(times))


_HEAD_DTYPE = np.dtype([("opcode", "u1"), ("length", "<u8"), ("channel", "<u2"),
                        ("sequence", "<u4"), ("log_time", "<u8"), ("publish_time", "<u8")])


def _add_to_chunk(builder, buffer, channels: list, times: list, datas: list, offsets: list) -> None:
    """ChunkBuilder.add_message of each message (its record at ``offsets`` in ``buffer``)."""
    _widen_many(builder, builder.num_messages == 0, times)
    indices = builder.message_indices
    ids = np.array(channels)
    unique, first = np.unique(ids, return_index=True)
    times_array, offsets_array = np.array(times, dtype=np.uint64), np.array(offsets, dtype=np.uint64)
    for channel_id in unique[np.argsort(first)].tolist():    # new indexes in order of appearance
        index = indices.get(channel_id)
        if index is None:
            index = indices[channel_id] = _PackedMessageIndex(channel_id=channel_id, records=[])
        chosen = ids == channel_id
        index.records += zip(times_array[chosen].tolist(), offsets_array[chosen].tolist(), strict=True)
    builder.num_messages += len(times)
    heads = np.zeros(len(times), dtype=_HEAD_DTYPE)
    heads["opcode"] = _MESSAGE_OPCODE
    heads["length"] = np.fromiter(map(len, datas), dtype=np.int64, count=len(datas)) + _FIXED_BYTES
    heads["channel"] = channels
    heads["log_time"] = times
    heads["publish_time"] = times
    packed = heads.tobytes()
    size = _HEAD_DTYPE.itemsize
    parts = [None] * (2 * len(datas))
    parts[0::2] = [packed[at:at + size] for at in range(0, len(packed), size)]
    parts[1::2] = datas
    buffer.write(b"".join(parts))


class BatchedWriter:
    """Buffers the messages of a rosbags rosbag2 ``Writer``; :meth:`flush` writes them.

    Parameters
    ----------
    writer : rosbags.rosbag2.Writer
        Open, with its connections added.
    max_messages : int
        :meth:`flush_if_full` writes once this many are buffered.

    The caller flushes at its sample boundaries, so a batch never splits a sample's
    messages; a Ctrl-C / SIGTERM noted meanwhile is raised after the batch is written
    (:mod:`gyro_sim_ros.bag.interrupts`).
    """

    def __init__(self, writer, max_messages: int = 4096) -> None:
        self.writer = writer
        self.max_messages = int(max_messages)
        self.pending: list = []

    def write(self, connection, log_ns: int, data: bytes) -> None:
        """Buffer one message of ``connection`` logged at ``log_ns``."""
        self.pending.append((connection, log_ns, data))

    def flush_if_full(self) -> None:
        """Write the buffered messages if there are ``max_messages`` or more."""
        if len(self.pending) >= self.max_messages:
            self.flush()

    def flush(self) -> None:
        """Write the buffered messages, then raise a noted interrupt."""
        batch, self.pending = self.pending, []
        if batch:
            write_batch(self.writer, batch)
        raise_if_interrupted()


def write_batch(writer, batch: list) -> None:
    """Write ``batch`` (connection, log time [ns], bytes) through rosbags ``writer``.

    As ``writer.write`` per message would: the storage's ``write_many`` if it has one, and the
    Writer's counts and time span for ``metadata.yaml``.
    """
    storage = writer.storage
    write_many = getattr(storage, "write_many", None)
    if write_many is None:
        for connection, log_ns, data in batch:
            writer.write(connection, log_ns, data)
        return
    known = {c.id for c in writer.connections}
    ids = [c.id for c, _, _ in batch]
    counts = Counter(ids)
    if not counts.keys() <= known:
        from rosbags.rosbag2.errors import WriterError
        raise WriterError(f"tried to write to unknown connections {sorted(counts.keys() - known)}")
    times = [ns for _, ns, _ in batch]
    write_many(list(zip(ids, times, [data if type(data) is bytes else bytes(data)
                                     for _, _, data in batch], strict=True)))
    for conn_id, n in counts.items():
        writer.counts[conn_id] += n
    writer.min_timestamp = min(writer.min_timestamp, min(times))
    writer.max_timestamp = max(writer.max_timestamp, max(times))


__all__ = ["BatchedWriter", "BulkMcapWriter", "write_batch"]
