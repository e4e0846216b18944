"""A batch of MCAP Message records as arrays: framed, chunked and indexed by numpy.

A one-step record writes ~6000 messages per simulated second; framing them one by one in
Python (a record header per message, a list entry, an index pair) cost more than the MCAP
bytes. Here a batch is one :class:`MessageFrames`: the records of N messages back to back in
one byte array, with their channel ids, log times and record starts as arrays, so that the
writer (:meth:`~gyro_sim_ros.bag.batched_writes.BulkMcapWriter.add_frames`) chunks
and indexes them with array operations. Two ways to make one:

* :func:`frames_of_topics`: from per-topic payload rows (a topic's CDR messages of a block
  have one size: :meth:`~gyro_sim_ros.bag.cdr_templates.TemplateEncoder.encode_rows`) and each
  message's place in the batch: each topic's records are built as one numpy array (header
  fields and payload) and scattered to their places;
* :func:`frames_of_messages`: from ``(channel id, log time, bytes)`` tuples (a replay's
  messages, encoded one by one).

The record is MCAP's Message (opcode 0x05, record length, channel id, sequence 0 as the mcap
Writer's default, log time, publish time = log time, data).
"""

from __future__ import annotations

import math
from typing import Iterator, NamedTuple

import numpy as np

#: MCAP Message record before its data, packed (no padding): 31 bytes.
RECORD_HEAD = np.dtype([("opcode", "u1"), ("length", "<u8"), ("channel", "<u2"),
                        ("sequence", "<u4"), ("log_time", "<u8"), ("publish_time", "<u8")])
_MESSAGE_OPCODE = 0x05
_LENGTH_BYTES = 9                                   # opcode and length: not in the record length


class MessageFrames(NamedTuple):
    """N MCAP Message records back to back.

    Attributes
    ----------
    channels : ndarray of uint16 (N,)
        Channel ids (the rosbags connection ids).
    log_ns : ndarray of int64 (N,)
        Log times = publish times [ns].
    starts : ndarray of int64 (N + 1,)
        Record i is ``records[starts[i]:starts[i + 1]]``.
    records : ndarray of uint8
        The records.
    """

    channels: np.ndarray
    log_ns: np.ndarray
    starts: np.ndarray
    records: np.ndarray

    def __len__(self) -> int:
        return len(self.channels)

    def messages(self) -> Iterator[tuple[int, int, bytes]]:
        """Yield (channel id, log time [ns], data) of each message, in order."""
        data_at = RECORD_HEAD.itemsize
        for channel, log_ns, start, end in zip(self.channels.tolist(), self.log_ns.tolist(),
                                               self.starts[:-1].tolist(), self.starts[1:].tolist(),
                                               strict=True):
            yield channel, log_ns, self.records[start + data_at:end].tobytes()


class TopicRows(NamedTuple):
    """One channel's messages of a batch: their places in the batch, log times and payloads.

    Attributes
    ----------
    channel : int
    positions : ndarray of int (k,)
        Indexes of these messages in the batch (all topics' positions together: 0..N-1).
    log_ns : ndarray of int64 (k,)
    payloads : ndarray of uint8 (k, D)
        The CDR bytes of each message (one size on a topic).
    """

    channel: int
    positions: np.ndarray
    log_ns: np.ndarray
    payloads: np.ndarray


def _heads(channels, log_ns, data_bytes) -> np.ndarray:
    heads = np.zeros(len(log_ns), dtype=RECORD_HEAD)
    heads["opcode"] = _MESSAGE_OPCODE
    heads["length"] = np.asarray(data_bytes) + (RECORD_HEAD.itemsize - _LENGTH_BYTES)
    heads["channel"] = channels
    heads["log_time"] = log_ns
    heads["publish_time"] = log_ns
    return heads


def frames_of_topics(parts: list[TopicRows]) -> MessageFrames:
    """Return the batch of the messages of ``parts``, each at its position.

    Each part's records are made as one array (header fields and payload). A batch whose
    order repeats with a period (the messages of one period in the same order each time: a
    block of inputs that each made the same readings) is their columns side by side, one
    copy (:func:`_periodic_records`); any other order scatters each part's records to its
    byte offsets.

    Raises
    ------
    ValueError
        The positions of all parts are not 0..N-1, each once.
    """
    n = sum(len(p.positions) for p in parts)
    channels = np.zeros(n, dtype=np.uint16)
    log_ns = np.zeros(n, dtype=np.int64)
    sizes = np.zeros(n, dtype=np.int64)
    for part in parts:
        channels[part.positions] = part.channel
        log_ns[part.positions] = part.log_ns
        sizes[part.positions] = RECORD_HEAD.itemsize + part.payloads.shape[1]
    placed = np.bincount(np.concatenate([p.positions for p in parts] + [np.zeros(0, np.int64)]),
                         minlength=n)
    if len(placed) != n or not (placed == 1).all():
        raise ValueError("message positions are not 0..N-1, each once")
    starts = np.zeros(n + 1, dtype=np.int64)
    np.cumsum(sizes, out=starts[1:])
    rows = [_records(part) for part in parts]
    records = _periodic_records(parts, rows, n)
    if records is None:
        records = np.empty(int(starts[-1]), dtype=np.uint8)
        for part, part_rows in zip(parts, rows, strict=True):
            records[starts[part.positions][:, None] + np.arange(part_rows.shape[1])] = part_rows
    return MessageFrames(channels, log_ns, starts, records)


def _records(part: TopicRows) -> np.ndarray:
    """Return the Message records of ``part`` as uint8 rows (k, record bytes)."""
    k, data_bytes = part.payloads.shape
    rows = np.empty(k, dtype=np.dtype([("head", RECORD_HEAD), ("data", "u1", (data_bytes,))]))
    rows["head"] = _heads(part.channel, part.log_ns, data_bytes)
    rows["data"] = part.payloads
    return rows.view(np.uint8).reshape(k, rows.dtype.itemsize)


def _periodic_records(parts: list[TopicRows], rows: list[np.ndarray], n: int) -> np.ndarray | None:
    """Return the records in order if the batch is g periods of one order, else None.

    g: the greatest common divisor of the parts' message counts; a part with m messages per
    period must have them at the same places of every period (positions of period p = those
    of period 0 + p * n / g). The batch is then, row by row, the parts' records of each
    period side by side in the period's order. The positions are valid (checked before).
    """
    periods = math.gcd(*(len(p.positions) for p in parts))
    if periods < 2:
        return None
    period = n // periods
    columns = []
    for part, part_rows in zip(parts, rows, strict=True):
        per_period = len(part.positions) // periods
        grid = np.asarray(part.positions).reshape(periods, per_period)
        if not (grid == grid[0] + period * np.arange(periods)[:, None]).all():
            return None
        columns += [(int(grid[0, j]), part_rows[j::per_period]) for j in range(per_period)]
    columns.sort(key=lambda column: column[0])
    return np.hstack([column for _, column in columns]).reshape(-1)


def frames_of_messages(messages: list) -> MessageFrames:
    """Return the batch of ``(channel id, log time [ns], data)`` messages, in their order."""
    if not messages:
        return MessageFrames(np.zeros(0, np.uint16), np.zeros(0, np.int64), np.zeros(1, np.int64),
                             np.zeros(0, np.uint8))
    channels, times, datas = zip(*messages, strict=True)
    data_bytes = np.fromiter(map(len, datas), dtype=np.int64, count=len(datas))
    heads = _heads(channels, times, data_bytes).tobytes()
    size = RECORD_HEAD.itemsize
    parts = [None] * (2 * len(datas))
    parts[0::2] = [heads[at:at + size] for at in range(0, len(heads), size)]
    parts[1::2] = datas
    starts = np.zeros(len(datas) + 1, dtype=np.int64)
    np.cumsum(data_bytes + size, out=starts[1:])
    return MessageFrames(np.array(channels, dtype=np.uint16), np.array(times, dtype=np.int64), starts,
                         np.frombuffer(b"".join(parts), dtype=np.uint8))


__all__ = ["MessageFrames", "RECORD_HEAD", "TopicRows", "frames_of_messages", "frames_of_topics"]
