"""Messages written in batches: the same bytes as one ``write`` per message, a fraction of its cost.

Per message, rosbags' ``Writer.write`` -> the storage's ``write`` -> the mcap Writer's
``add_message`` -> its ``ChunkBuilder`` -> ``Message.write`` cost ~20-60 us of Python (five
calls, a record object, eight small ``struct.pack`` and ``BytesIO`` writes): at the ~6000
messages per simulated second of a one-step bag, more than the physics. Here a batch of
(connection, log time, CDR bytes) goes through in one call each level:

* :class:`BatchedWriter` buffers the messages of a bag writer and writes them at sample
  boundaries (:meth:`BatchedWriter.flush`), keeping the rosbags Writer's per-connection
  counts and time span (what ``metadata.yaml`` says);
* a batch is framed as one :class:`~gyro_sim_ros.bag.message_frames.MessageFrames` (the
  MCAP Message records back to back, made by numpy); ``bag record``'s writer builds its
  blocks' frames directly from per-topic arrays (:func:`write_frames`,
  :meth:`BatchedWriter.write_frames`);
* the storage's ``write_frames`` (:class:`~gyro_sim_ros.bag.mcap_storage.McapStorage`) hands
  them to :meth:`BulkMcapWriter.add_frames`, which does what ``add_message`` does per
  message (statistics, message index, the chunk closed at the same
  message) with array operations and one buffer write per chunk's worth of messages.

The file is byte-identical to the one-call-per-message path (``test_batched_writes.py``
compares them). ``BulkMcapWriter`` reads the state of mcap 1.6.0's Writer and ChunkBuilder
(``mcap==1.6.0`` is pinned in requirements.txt; the test fails if a new mcap changes them).
A storage without ``write_frames`` (rosbags' sqlite3) gets one ``write`` per message.
"""

from __future__ import annotations

import struct

import numpy as np
from mcap.opcode import Opcode
from mcap.records import MessageIndex
from mcap.writer import Writer

from gyro_sim_ros.bag.interrupts import raise_if_interrupted
from gyro_sim_ros.bag.message_frames import MessageFrames, frames_of_messages

_INDEX_HEAD = struct.Struct("<HI")      # MessageIndex: channel id, bytes of its records


class _ArrayMessageIndex(MessageIndex):
    """A MessageIndex whose records are (log time, offset) pairs and (k, 2) arrays of them.

    ``write`` writes them as ``MessageIndex.write`` does, with one ``tobytes``.
    """

    def write(self, stream) -> None:
        """Write the record as ``MessageIndex.write`` does."""
        pairs = (np.concatenate([np.asarray(r, dtype="<u8").reshape(-1, 2) for r in self.records])
                 if self.records else np.zeros((0, 2), dtype="<u8"))
        stream.start_record(Opcode.MESSAGE_INDEX)
        stream.write(_INDEX_HEAD.pack(self.channel_id, pairs.nbytes))
        stream.write(pairs.tobytes())
        stream.finish_record()


class BulkMcapWriter(Writer):
    """The mcap Writer with :meth:`add_frames`: many ``add_message`` calls in one."""

    def add_messages(self, messages: list) -> None:
        """Add ``(channel_id, log_time, data)`` messages, published at their log time (:meth:`add_frames`)."""
        self.add_frames(frames_of_messages(messages))

    def add_frames(self, frames: MessageFrames) -> None:
        """Add the messages of ``frames``, published at their log time (sequence 0, as ``add_message``).

        The same file as :meth:`add_message` per message, in order (chunked writers; otherwise
        it is that loop): the statistics, the chunks' records (one buffer write per chunk's
        worth), their message indexes and the chunk ends (a chunk closed after the message
        that takes it past the chunk size) are those of the loop, made from the arrays.
        """
        builder = self._Writer__chunk_builder
        if not builder:
            for channel_id, log_time, data in frames.messages():
                self.add_message(channel_id, log_time, data, log_time)
            return
        if not len(frames):
            return
        stats = self._Writer__statistics
        for channel_id, n in channel_counts(frames.channels):     # Writer.add_message: the
            stats.channel_message_counts[channel_id] += n        # file's statistics
        _widen(stats, stats.message_count == 0, frames.log_ns)
        stats.message_count += len(frames)
        start = 0
        while start < len(frames):         # one chunk (or the rest of the batch) at a time
            buffer = builder.record_writer._buffer          # a new one per chunk
            ends = buffer.tell() + frames.starts[start + 1:] - frames.starts[start]
            first_over = int(np.searchsorted(ends, self._Writer__chunk_size, side="right"))
            stop = start + min(first_over + 1, len(ends))
            _add_to_chunk(builder, buffer, frames, start, stop)
            if first_over < len(ends):     # Writer.__maybe_finalize_chunk: size > chunk_size
                self._Writer__finalize_chunk()
            start = stop


def channel_counts(channels: np.ndarray) -> list[tuple[int, int]]:
    """Return (channel id, messages) of ``channels``, in order of first appearance (as a dict fills)."""
    unique, first, counts = np.unique(channels, return_index=True, return_counts=True)
    order = np.argsort(first)
    return list(zip(unique[order].tolist(), counts[order].tolist(), strict=True))


def _widen(span, first: bool, times: np.ndarray) -> None:
    """Take ``times`` into ``span``'s message_start_time / message_end_time (mcap's min / max).

    ``first``: the span holds no message yet (its start is then the first time's, not 0).
    """
    low, high = int(times.min()), int(times.max())
    span.message_start_time = low if first else min(span.message_start_time, low)
    span.message_end_time = max(span.message_end_time, high)


def _add_to_chunk(builder, buffer, frames: MessageFrames, start: int, stop: int) -> None:
    """ChunkBuilder.add_message of messages ``start:stop`` of ``frames`` (appended to ``buffer``)."""
    times = frames.log_ns[start:stop]
    _widen(builder, builder.num_messages == 0, times)
    offsets = buffer.tell() + frames.starts[start:stop] - frames.starts[start]
    ids = frames.channels[start:stop]
    indices = builder.message_indices
    for channel_id, _ in channel_counts(ids):                # new indexes in order of appearance
        index = indices.get(channel_id)
        if not isinstance(index, _ArrayMessageIndex):      # none yet, or one of add_message
            index = indices[channel_id] = _ArrayMessageIndex(
                channel_id=channel_id, records=[] if index is None else list(index.records))
        chosen = ids == channel_id
        index.records.append(np.column_stack((times[chosen], offsets[chosen])))
    builder.num_messages += stop - start
    buffer.write(frames.records[frames.starts[start]:frames.starts[stop]])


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
        self._write_pending()
        raise_if_interrupted()

    def write_frames(self, frames: MessageFrames) -> None:
        """Write the buffered messages, then ``frames`` (whole samples), then raise a noted interrupt."""
        self._write_pending()
        write_frames(self.writer, frames)
        raise_if_interrupted()

    def _write_pending(self) -> None:
        batch, self.pending = self.pending, []
        if batch:
            write_batch(self.writer, batch)


def write_batch(writer, batch: list) -> None:
    """Write ``batch`` (connection, log time [ns], bytes) through rosbags ``writer``.

    As ``writer.write`` per message would (:func:`write_frames`; a storage without
    ``write_frames``: ``writer.write`` per message).
    """
    if getattr(writer.storage, "write_frames", None) is None:
        for connection, log_ns, data in batch:
            writer.write(connection, log_ns, data)
        return
    write_frames(writer, frames_of_messages([(c.id, ns, data) for c, ns, data in batch]))   # checks the ids


def _check_known(writer, ids) -> None:
    unknown = set(ids) - {c.id for c in writer.connections}
    if unknown:
        from rosbags.rosbag2.errors import WriterError
        raise WriterError(f"tried to write to unknown connections {sorted(unknown)}")


def write_frames(writer, frames: MessageFrames) -> None:
    """Write ``frames`` (channel ids = connection ids) through rosbags ``writer``.

    As ``writer.write`` per message would: the storage's ``write_frames`` if it has one
    (else ``writer.write`` of each message), and the Writer's counts and time span for
    ``metadata.yaml``.
    """
    if not len(frames):
        return
    counts = channel_counts(frames.channels)
    _check_known(writer, [channel_id for channel_id, _ in counts])
    write = getattr(writer.storage, "write_frames", None)
    if write is None:
        connections = {c.id: c for c in writer.connections}
        for channel_id, log_ns, data in frames.messages():
            writer.write(connections[channel_id], log_ns, data)
        return
    write(frames)
    for conn_id, n in counts:
        writer.counts[conn_id] += n
    writer.min_timestamp = min(writer.min_timestamp, int(frames.log_ns.min()))
    writer.max_timestamp = max(writer.max_timestamp, int(frames.log_ns.max()))


__all__ = ["BatchedWriter", "BulkMcapWriter", "channel_counts", "write_batch", "write_frames"]
