"""What goes into the motion estimator and what comes out of it.

A :class:`RawSample` is one input message's content as the message conversions
(:mod:`gyro_sim_ros.ros.conversions`, :mod:`gyro_sim_ros.ros.cdr`) read it,
unvalidated; :meth:`~gyro_sim_ros.motion_input.estimator.MotionEstimator.push`
answers with a :class:`MotionSample` (accepted: the IMU's base motion) or a
:class:`Rejection` (a :class:`RejectReason` and a detail for the log). A
:class:`SampleBlock` holds N samples as arrays, for the block path.

The vectors are tuples of Python floats rather than arrays: the node builds one
sample per input message at up to 1 kHz, and at this size every numpy call
costs more than the arithmetic done on the values.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass

import numpy as np

from gyro_sim_ros.errors import InputError
from gyro_sim_ros.physics.motion import BaseMotion


@dataclass(frozen=True, eq=False, init=False)
class RawSample:
    """One input message, unvalidated (NaN/Inf allowed: the estimator rejects them).

    Attributes
    ----------
    stamp_s : float
        Header stamp [s] (node clock time of arrival for Twist).
    angular_velocity : tuple of 3 floats, or None
        omega in the input frame [rad/s]; None if the message has none.
    linear_velocity : tuple of 3 floats, or None
        V of the input-frame origin, input-frame components [m/s] (twist inputs).
    specific_force : tuple of 3 floats, or None
        Accelerometer reading f = a - g, input-frame components [m/s^2] (Imu).
        Takes precedence over ``linear_velocity`` if both are given.
    orientation : tuple (x, y, z, w) of floats, or None
        Orientation of the input frame in a z-up world frame, if known.
    frame_id : str or None
        Frame of the vectors; None when the message has no header (Twist).

    The vectors may be given as any sequence or array of real numbers; they are
    stored as tuples of Python floats (a tuple of floats, as the message
    conversions produce, is stored as is, for about a microsecond per sample).
    Only the shapes are checked here (InputError): conversions always produce
    well-formed samples, so a shape error is a programming error.
    """

    stamp_s: float
    angular_velocity: tuple[float, float, float] | None
    linear_velocity: tuple[float, float, float] | None = None
    specific_force: tuple[float, float, float] | None = None
    orientation: tuple[float, float, float, float] | None = None
    frame_id: str | None = None

    def __init__(self, stamp_s: float, angular_velocity: object,
                 linear_velocity: object = None, specific_force: object = None,
                 orientation: object = None, frame_id: str | None = None) -> None:
        # Frozen: fields are written to the instance dict directly (what the
        # generated __init__ does through object.__setattr__, but cheaper).
        d = self.__dict__
        d["stamp_s"] = stamp_s if type(stamp_s) is float else _stamp(stamp_s)
        d["angular_velocity"] = _float_tuple("angular_velocity", angular_velocity, 3)
        d["linear_velocity"] = (None if linear_velocity is None else
                                _float_tuple("linear_velocity", linear_velocity, 3))
        d["specific_force"] = (None if specific_force is None else
                               _float_tuple("specific_force", specific_force, 3))
        d["orientation"] = (None if orientation is None else
                            _float_tuple("orientation", orientation, 4))
        if frame_id is not None and not isinstance(frame_id, str):
            raise InputError(f"RawSample.frame_id must be a str or None, got {frame_id!r}")
        d["frame_id"] = frame_id


def _stamp(value: object) -> float:
    try:
        return float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise InputError(f"RawSample.stamp_s must be a real number, got {value!r}") from None


def _float_tuple(name: str, value: object, length: int) -> tuple[float, ...] | None:
    """``value`` as a tuple of ``length`` Python floats (NaN allowed), or None.

    Fast path: a tuple or list of exactly ``length`` floats (what the message
    conversions produce) is taken as is; anything else goes through numpy.
    """
    if value is None:
        return None
    kind = type(value)
    if (kind is tuple or kind is list) and len(value) == length:  # type: ignore[arg-type]
        for c in value:  # type: ignore[union-attr]
            if type(c) is not float:
                break
        else:
            return value if kind is tuple else tuple(value)  # type: ignore[return-value]
    try:
        array = np.array(value, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise InputError(f"RawSample.{name} must be {length} real numbers, "
                         f"got {value!r}") from None
    if array.shape != (length,):
        raise InputError(f"RawSample.{name} must have {length} components, "
                         f"got shape {np.shape(value)}")
    return tuple(array.tolist())


class RejectReason(enum.Enum):
    """Why a sample was rejected (the values are the diagnostics keys).

    The checks and their order are those of
    :class:`~gyro_sim_ros.motion_input.estimator.MotionEstimator`.
    """

    MISSING_DATA = "missing_data"
    NON_FINITE = "non_finite"
    ABSURD_MAGNITUDE = "absurd_magnitude"
    INVALID_ORIENTATION = "invalid_orientation"
    MISSING_STAMP = "missing_stamp"
    FRAME_MISMATCH = "frame_mismatch"
    DUPLICATE_STAMP = "duplicate_stamp"
    OUT_OF_ORDER = "out_of_order"
    FLOOD = "flood"


@dataclass(frozen=True)
class Rejection:
    """A rejected sample: the reason and a human-readable detail for the log."""

    reason: RejectReason
    detail: str


@dataclass(frozen=True, init=False)
class MotionSample:
    """An accepted sample: its stamp [s] and the base motion of the IMU (IMU frame).

    ``restarted`` is True for the first sample and the first after a gap: its
    derivatives are zero, not estimated.
    """

    stamp_s: float
    motion: BaseMotion
    restarted: bool = False

    def __init__(self, stamp_s: float, motion: BaseMotion, restarted: bool = False) -> None:
        d = self.__dict__  # frozen: as RawSample.__init__
        d["stamp_s"] = stamp_s
        d["motion"] = motion
        d["restarted"] = restarted


@dataclass(frozen=True)
class SampleBlock:
    """N consecutive input samples as arrays: the fields their :class:`RawSample` s would hold.

    For the block path (``InputPipeline.push_block``, ``MotionEstimator.push_plain``), which
    screens and estimates on the arrays and makes a :class:`RawSample` (:meth:`raw`) only for a
    sample that goes the per-sample way. A row of NaN angular velocity never passes the block
    screen, so such a row is how :meth:`of_raw` marks a sample that must go that way.

    Attributes
    ----------
    ns : list of int
        The stamps [ns] (RawSample.stamp_s is ns / 1e9, computed on the int).
    angular_velocity : ndarray (N, 3)
    linear_velocity, specific_force : ndarray (N, 3) or None
        None: no sample of the block has the field.
    orientation : ndarray (N, 4) or None
        An all-zero row is a sample without orientation (None), as the decoders have it.
    frame_id : str or None
        Every sample's frame.
    raws : list of (RawSample or None) or None
        The samples themselves if they exist already (:meth:`of_raw`); None: a sample that
        did not decode (no readings).
    """

    ns: list
    angular_velocity: np.ndarray
    linear_velocity: np.ndarray | None = None
    specific_force: np.ndarray | None = None
    orientation: np.ndarray | None = None
    frame_id: str | None = None
    raws: list | None = None

    def __len__(self) -> int:
        return len(self.ns)

    def raw(self, i: int) -> RawSample | None:
        """Return sample ``i`` as a RawSample (None if it did not decode)."""
        if self.raws is not None:
            return self.raws[i]
        v, f, q = self.linear_velocity, self.specific_force, self.orientation
        q_i = None if q is None else tuple(q[i].tolist())
        return RawSample(self.ns[i] / 1_000_000_000, tuple(self.angular_velocity[i].tolist()),
                         linear_velocity=None if v is None else tuple(v[i].tolist()),
                         specific_force=None if f is None else tuple(f[i].tolist()),
                         orientation=None if q_i is None or not any(q_i) else q_i,
                         frame_id=self.frame_id)

    @classmethod
    def of_raw(cls, samples: list) -> SampleBlock:
        """Return the block of (RawSample or None, ns) pairs, as they are.

        The fields and frame are those of the first sample; a sample that did not decode or
        differs in which fields it has, or in its frame, is marked for the per-sample way.
        """
        raws = [raw for raw, _ in samples]
        first = next((raw for raw in raws if raw is not None), None)
        names = ("linear_velocity", "specific_force", "orientation")
        has = [first is not None and getattr(first, name) is not None for name in names]
        frame = None if first is None else first.frame_id

        def regular(raw) -> bool:
            return raw is not None and raw.angular_velocity is not None and raw.frame_id == frame \
                and [getattr(raw, name) is not None for name in names] == has

        def column(name: str, width: int) -> np.ndarray:
            return np.array([getattr(raw, name) if regular(raw) else (math.nan,) * width
                             for raw in raws], dtype=float).reshape(-1, width)
        optional = [column(name, width) if present else None
                    for name, width, present in zip(names, (3, 3, 4), has, strict=True)]
        return cls([ns for _, ns in samples], column("angular_velocity", 3), *optional, frame, raws)
