"""Fast CDR for the recorded messages: rosbags' bytes, found once per bag from a sentinel message.

``rosbags``' ``serialize_cdr`` builds and walks a message object per call (~25 us per
message, two per sample, more than the rest of ``scenario record``). The recorded messages
have a fixed layout for a given frame id: only the stamp and some float64 fields change from
sample to sample. So :class:`TemplateEncoder` asks rosbags once for the bytes of a message whose
stamp and varying floats hold distinct sentinel values, finds where each sentinel landed, and
from then on packs the sample's values into those places with one ``struct.pack`` (the other
bytes — frame ids, zero covariances, padding — are rosbags' own). The layout is rosbags', not
:mod:`gyro_sim_ros.ros.cdr`'s (which the replay decodes the records with), so the record and
replay ends stay independent; ``test_cdr_templates.py`` checks the bytes against
``serialize_cdr`` for every message type, on random values, signed zeros and non-finite ones.
"""

from __future__ import annotations

import operator
import struct
from typing import Callable

import numpy as np

_SENTINEL_SEC = 0x1234_5678
_SENTINEL_NANOSEC = 0x2345_6789


def _sentinel(index: int) -> float:
    """Return a float64 whose 8 bytes are unlike any zero, count or other sentinel of a message."""
    return -(1.0 + index / 64.0) * 2.0 ** 700


class TemplateEncoder:
    """CDR bytes of the messages ``build(sec, nanosec, values)`` returns, by ``struct.pack``.

    Parameters
    ----------
    build : callable
        ``build(sec, nanosec, values)`` -> a rosbags message in which ``values`` (a sequence of
        ``n_values`` floats) and the stamp are the only parts that vary, each float stored once
        as a float64.
    msgtype : str
        Its ROS 2 type (``geometry_msgs/msg/TwistStamped`` ...).
    n_values : int

    Raises
    ------
    RuntimeError
        A sentinel not found exactly once (the message does not have that layout).
    """

    def __init__(self, build: Callable, msgtype: str, n_values: int) -> None:
        from gyro_sim_ros.bag._rosbag2 import typestore
        sentinels = [_sentinel(i) for i in range(n_values)]
        data = bytes(typestore().serialize_cdr(build(_SENTINEL_SEC, _SENTINEL_NANOSEC, sentinels), msgtype))
        self._layout(data, n_values, sentinels)

    @classmethod
    def of_encoder(cls, encode: Callable, n_values: int) -> TemplateEncoder:
        """Return the template of ``encode(sec, nanosec, *values) -> bytes`` (e.g. the node's encoders).

        For an encoder that writes the stamp and each value once, as int32 / uint32 / float64
        at fixed places (its finite values: the sentinels are finite).
        """
        template = cls.__new__(cls)
        sentinels = [_sentinel(i) for i in range(n_values)]
        template._layout(encode(_SENTINEL_SEC, _SENTINEL_NANOSEC, *sentinels), n_values, sentinels)
        return template

    def _layout(self, data: bytes, n_values: int, sentinels: list) -> None:
        """Find the stamp's and the values' places in the sentinel message ``data``."""
        places = [(_place(data, struct.pack("<i", _SENTINEL_SEC)), "i", -2),
                  (_place(data, struct.pack("<I", _SENTINEL_NANOSEC)), "I", -1)]
        places += [(_place(data, struct.pack("<d", s)), "d", i) for i, s in enumerate(sentinels)]
        places.sort()
        self._bytes, self._places = data, places
        fmt, self._order, at = ["<"], [], 0
        self._literals: list[bytes] = []
        for offset, code, index in places:
            if offset > at:                          # bytes that never change
                fmt.append(f"{offset - at}s")
                self._literals.append(data[at:offset])
                self._order.append(None)
            fmt.append(code)
            self._order.append(index)
            at = offset + struct.calcsize("<" + code)
        if at < len(data):
            fmt.append(f"{len(data) - at}s")
            self._literals.append(data[at:])
            self._order.append(None)
        self._pack = struct.Struct("".join(fmt)).pack
        # pack arguments = items of (sec, nanosec, *values, *literals), picked in file order
        literal_at = iter(range(2 + n_values, 2 + n_values + len(self._literals)))
        self._pick = operator.itemgetter(*(next(literal_at) if index is None else index + 2
                                           for index in self._order))

    def encode(self, sec: int, nanosec: int, values) -> bytes:
        """Return the bytes ``serialize_cdr(build(sec, nanosec, values))`` gives."""
        return self._pack(*self._pick((sec, nanosec, *values, *self._literals)))

    def encode_many(self, sec: np.ndarray, nanosec: np.ndarray, values: np.ndarray) -> list[bytes]:
        """Return :meth:`encode` of each row: ``sec``, ``nanosec`` (N,), ``values`` (N, n_values).

        The rows of :meth:`encode_rows` as bytes.
        """
        data = self.encode_rows(sec, nanosec, values).tobytes()
        size = len(self._bytes)
        return [data[at:at + size] for at in range(0, len(data), size)]

    def encode_rows(self, sec: np.ndarray, nanosec: np.ndarray, values: np.ndarray) -> np.ndarray:
        """Return :meth:`encode` of each row as the rows of a uint8 array (N, message bytes).

        The same bytes, made by numpy for the block: the sentinel message repeated, each
        varying field overwritten in place (float64, int32 and uint32 little endian, as the
        ``struct`` codes). Raises ``struct.error`` for a ``sec`` or ``nanosec`` out of range,
        as :meth:`encode` does.
        """
        sec, nanosec = np.asarray(sec, dtype=np.int64), np.asarray(nanosec, dtype=np.int64)
        values = np.asarray(values, dtype=float).reshape(len(sec), -1)
        if len(sec) and not (-2**31 <= sec.min() and sec.max() < 2**31
                             and 0 <= nanosec.min() and nanosec.max() < 2**32):
            raise struct.error("sec or nanosec out of the int32 / uint32 range")
        rows = np.tile(np.frombuffer(self._bytes, dtype=np.uint8), (len(sec), 1))
        columns = {"i": sec.astype("<i4"), "I": nanosec.astype("<u4")}
        for offset, code, index in self._places:
            column = columns[code] if code in columns else values[:, index].astype("<f8")
            rows[:, offset:offset + column.itemsize] = column.view(np.uint8).reshape(len(sec), -1)
        return rows


def _place(data: bytes, pattern: bytes) -> int:
    first = data.find(pattern)
    if first < 0 or data.find(pattern, first + 1) >= 0:
        raise RuntimeError(f"template: sentinel {pattern.hex()} found {data.count(pattern)} times")
    return first


__all__ = ["TemplateEncoder"]
