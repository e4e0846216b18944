"""``MotionEstimator.push_plain`` (the estimator on a block's arrays) against ``push`` one by one.

Bit for bit: the motions, which samples are accepted, the counts and the state afterwards
(checked through the samples that follow), for every message type, through the first sample,
restarts after gaps, clipped derivatives, every rejection reason, a zero quaternion, and blocks
cut anywhere; a mounting that is not the identity leaves everything to ``push``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from gyro_sim_ros.motion_input import GravityMode, MotionEstimator, MotionLimits, Mounting, Rejection, SampleBlock

FIELDS = ("velocity", "acceleration", "angular_velocity", "angular_acceleration", "gravity")


def _awkward_block(kind: str, n: int = 700, seed: int = 3) -> tuple[SampleBlock, np.ndarray]:
    """(SampleBlock, stamps [s]) of ``kind`` with every edge case of the screen and the filter."""
    rng = np.random.default_rng(seed)
    dt = np.full(n, 1e-3) * (1.0 + 0.01 * rng.normal(size=n))
    dt[[50, 300]] = [0.15, 0.4]                   # gaps > max_gap_s: restarts
    dt[120] = 3e-6                                # FLOOD
    dt[121] = 0.0                                 # DUPLICATE_STAMP
    dt[122] = -2e-3                               # OUT_OF_ORDER
    stamps = 1.0 + np.cumsum(dt)
    stamps[400] = -1.0                            # MISSING_STAMP
    w = np.cumsum(rng.normal(scale=0.05, size=(n, 3)), axis=0)
    w[200:203] += [[20.0, 0.0, 0.0], [-15.0, 3.0, 0.0], [0.0, 0.0, 30.0]]   # clipped d omega/dt
    w[300] += [10.0, 0.0, 0.0]                    # a jump across a gap (clipped if not restarted)
    w[250] = [150.0, 0.0, 0.0]                    # ABSURD_MAGNITUDE
    w[260] = [math.nan, 0.0, 0.0]                 # NON_FINITE
    v = 10.0 + np.cumsum(rng.normal(scale=0.2, size=(n, 3)), axis=0)
    v[210] += [2.0, 0.0, 0.0]                     # clipped dV/dt (2000 m/s^2 > 490)
    v[270] = [2000.0, 0.0, 0.0]                   # ABSURD_MAGNITUDE
    f = rng.normal(scale=3.0, size=(n, 3)) + [0.0, 0.0, 9.8]
    f[280] = [600.0, 0.0, 0.0]                    # ABSURD_MAGNITUDE
    q = rng.normal(size=(n, 4))
    q /= np.linalg.norm(q, axis=1)[:, None]
    q[290] *= 1.05                                # INVALID_ORIENTATION
    q[295] = 0.0                                  # no orientation (None)
    ns = [int(s * 1e9) for s in stamps]
    if kind == "twist":
        return SampleBlock(ns, w, linear_velocity=v, frame_id="base_link"), stamps
    if kind == "imu":
        return SampleBlock(ns, w, specific_force=f, orientation=q, frame_id="base_link"), stamps
    return SampleBlock(ns, w, linear_velocity=v, orientation=q, frame_id="/base_link"), stamps


def _one_by_one(estimator: MotionEstimator, block: SampleBlock, stamps: np.ndarray) -> list:
    out = []
    for i, t in enumerate(stamps.tolist()):
        result = estimator.push(block.raw(i), stamp_s=t)
        out.append(None if isinstance(result, Rejection) else
                   tuple(getattr(result.motion, name).tobytes() for name in FIELDS))
    return out


def _in_blocks(estimator: MotionEstimator, block: SampleBlock, stamps: np.ndarray, sizes) -> list:
    """push_plain on blocks of ``sizes`` (cut anywhere), ``push`` for each sample it leaves."""
    out: list = []
    at = 0
    for size in sizes:
        end = min(at + size, len(block))
        i = at
        while i < end:
            taken, motions = estimator.push_plain(stamps[i:end], block, i)
            for k in range(taken):
                out.append(tuple(getattr(motions, name)[k].tobytes() for name in FIELDS))
            i += taken
            if i < end:
                result = estimator.push(block.raw(i), stamp_s=float(stamps[i]))
                out.append(None if isinstance(result, Rejection) else
                           tuple(getattr(result.motion, name).tobytes() for name in FIELDS))
                i += 1
        at = end
    return out


def _state(estimator: MotionEstimator) -> tuple:
    return (estimator.counts, estimator.accepted, estimator.gap_count, estimator.saturated,
            estimator.last_stamp_s)


@pytest.mark.parametrize("kind", ["twist", "imu", "odometry"])
@pytest.mark.parametrize("gravity_mode", list(GravityMode))
@pytest.mark.parametrize("max_accel", [1.0e4, 20.0])       # 20 rad/s^2: most steps clipped
def test_push_plain_is_push_one_by_one_bit_for_bit(kind, gravity_mode, max_accel):
    block, stamps = _awkward_block(kind)
    limits = MotionLimits(max_angular_accel_rad_s2=max_accel)
    for cutoff in (20.0, math.inf):
        one = MotionEstimator(limits=limits, expected_frame_id="base_link", derivative_cutoff_hz=cutoff,
                              gravity_mode=gravity_mode)
        many = MotionEstimator(limits=limits, expected_frame_id="base_link", derivative_cutoff_hz=cutoff,
                               gravity_mode=gravity_mode)
        expected = _one_by_one(one, block, stamps)
        got = _in_blocks(many, block, stamps, (1, 2, 57, 150, 3, 1000))
        assert got == expected
        assert _state(many) == _state(one)
        assert one.saturated >= 2 and one.gap_count == 2 and one.rejected >= 6
        assert sum(r is None for r in expected) == one.rejected


def test_push_plain_takes_the_plain_samples_and_leaves_the_rest():
    block, stamps = _awkward_block("twist")
    estimator = MotionEstimator(expected_frame_id="base_link")
    taken, motions = estimator.push_plain(stamps, block, 0)
    assert taken == 120 and len(motions) == 120            # up to the FLOOD sample
    assert motions.angular_acceleration[0].tolist() == [0.0, 0.0, 0.0]     # the first: restarted
    assert estimator.push_plain(stamps[120:], block, 120) == (0, None)     # FLOOD: push's
    assert estimator.accepted == 120 and estimator.gap_count == 1
    other = MotionEstimator(expected_frame_id="other_frame")
    assert other.push_plain(stamps, block, 0) == (0, None)                  # FRAME_MISMATCH


def test_a_mounting_that_is_not_the_identity_is_left_to_push():
    block, stamps = _awkward_block("twist")
    estimator = MotionEstimator(mounting=Mounting(lever_arm_m=(0.1, 0.0, 0.0)))
    assert estimator.push_plain(stamps, block, 0) == (0, None)
    assert estimator.accepted == 0
