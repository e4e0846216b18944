"""The sensor kernels' standard normal draws (gyro_sim_ros/sensor/_normal_kernel.py) are numpy's, bit for bit.

numpy's PCG64 (``np.random.default_rng``, the triad's Generators) is stepped in the kernel's
registers from the state words read through ``pcg64_state`` (G_PCG64); any other bit generator
goes through its own C functions. Either way the draws are ``Generator.standard_normal``'s and
the Generator's Python-side stream carries on after them as if numpy had drawn them. The rare
paths of the ziggurat (the tail at layer 0, the wedges) are counted by :func:`_ziggurat_paths`,
an independent walk of the raw 64-bit words (checked against numpy's draws itself).
"""

import ctypes
import math

import numpy as np
import pytest

pytest.importorskip("numba")

from numba.np.random._constants import (  # noqa: E402  numpy's ziggurat tables
    fi_double,
    ki_double,
    wi_double,
    ziggurat_nor_inv_r,
    ziggurat_nor_r,
)

from gyro_sim_ros.sensor._chain_kernel import bit_generator_pointers, pcg64_words_address  # noqa: E402
from gyro_sim_ros.sensor._kernel_layout import G_PCG64, N_BITGEN  # noqa: E402
from gyro_sim_ros.sensor._normal_kernel import SIGNED_WI, standard_normal_into  # noqa: E402

SEEDS = [0, 1, 7, 42, 2**32 + 5, 2**63 - 1, 123456789012345678901234567890]
SIZES = [1, 7, 516, 100_000]
OTHER_BIT_GENERATORS = [np.random.MT19937, np.random.PCG64DXSM, np.random.Philox, np.random.SFC64]
MASK64 = (1 << 64) - 1


def _kernel_normals(rng, size: int) -> np.ndarray:
    out = np.empty(size)
    standard_normal_into(bit_generator_pointers(rng).astype(np.int64), out)
    return out


def _ziggurat_paths(seed, size: int) -> tuple[np.ndarray, dict]:
    """Walk ``size`` normal draws of default_rng(seed) over its raw words: (the values, counts of each path).

    distributions.c's random_standard_normal written from its source with Python floats (the
    kernel's code is not used); ``next_double`` = (word >> 11) * 2**-53.
    """
    words = iter(np.random.default_rng(seed).bit_generator.random_raw(3 * size + 100).tolist())

    def double():
        return (next(words) >> 11) * 2.0 ** -53

    counts = {"fast": 0, "wedge accepted": 0, "wedge rejected": 0, "tail": 0, "tail retries": 0}
    values = np.empty(size)
    for i in range(size):
        while True:
            r = next(words)
            idx = r & 0xff
            rabs = (r >> 9) & 0x000fffffffffffff
            x = -(rabs * wi_double[idx]) if (r >> 8) & 1 else rabs * wi_double[idx]
            if rabs < ki_double[idx]:
                counts["fast"] += 1
                break
            if idx == 0:
                counts["tail"] += 1
                while True:
                    xx = -ziggurat_nor_inv_r * math.log1p(-double())
                    yy = -math.log1p(-double())
                    if yy + yy > xx * xx:
                        x = -(ziggurat_nor_r + xx) if (rabs >> 8) & 1 else ziggurat_nor_r + xx
                        break
                    counts["tail retries"] += 1
                break
            if (fi_double[idx - 1] - fi_double[idx]) * double() + fi_double[idx] < math.exp(-0.5 * x * x):
                counts["wedge accepted"] += 1
                break
            counts["wedge rejected"] += 1
        values[i] = x
    return values, counts


def test_signed_widths_give_numpys_negated_products():
    """The product rabs * SIGNED_WI[r & 0x1ff] is numpy's x = rabs * wi[idx], negated when bit 8 is set, to the bit.

    Every layer and both signs, rabs from 0 (x = -0.0 when negated) to 2**52 - 1 and random.
    """
    rabs = np.concatenate([[0, 1, 2, 2**52 - 1], np.random.default_rng(0).integers(0, 2**52, 2000)]).astype(np.uint64)
    for word_low in range(512):
        idx, negative = word_low & 0xff, word_low >> 8
        numpys = rabs * wi_double[idx]
        if negative:
            numpys = -numpys
        ours = rabs * SIGNED_WI[word_low]
        assert np.array_equal(ours.view(np.uint64), numpys.view(np.uint64)), word_low


def test_default_rng_takes_the_register_path():
    """default_rng's PCG64 gets its state words' address (the inlined generator), others 0."""
    pointers = bit_generator_pointers(np.random.default_rng(3))
    assert pointers.shape == (N_BITGEN,) and pointers[G_PCG64] != 0
    for bit_generator in OTHER_BIT_GENERATORS:
        assert bit_generator_pointers(np.random.Generator(bit_generator(3)))[G_PCG64] == 0, bit_generator


def test_pcg64_state_words_layout():
    """The words at pcg64_words_address are state low, state high, increment low, increment high."""
    bit_generator = np.random.PCG64(0)
    state, inc = (0x0123456789abcdef << 64) | 0xfedcba9876543210, (0x1111222233334444 << 64) | 0x5555666677778889
    bit_generator.state = {"bit_generator": "PCG64", "state": {"state": state, "inc": inc},
                           "has_uint32": 0, "uinteger": 0}
    words = tuple((ctypes.c_uint64 * 4).from_address(pcg64_words_address(bit_generator)))
    assert words == (state & MASK64, state >> 64, inc & MASK64, inc >> 64)


class _SubclassedPCG64(np.random.PCG64):
    pass


def test_pcg64_words_address_only_for_numpys_pcg64():
    assert pcg64_words_address(np.random.PCG64DXSM(1)) == 0
    assert pcg64_words_address(_SubclassedPCG64(1)) == 0
    assert pcg64_words_address(np.random.MT19937(1)) == 0


@pytest.mark.parametrize("size", SIZES)
@pytest.mark.parametrize("seed", SEEDS)
def test_kernel_draws_are_default_rngs(seed, size):
    """The kernel's draws == default_rng(seed).standard_normal(size), and the stream continues after them."""
    ours, theirs = np.random.default_rng(seed), np.random.default_rng(seed)
    assert np.array_equal(_kernel_normals(ours, size), theirs.standard_normal(size))
    assert ours.bit_generator.state == theirs.bit_generator.state
    # the Generator's own draws go on from the state the kernel wrote back
    assert np.array_equal(ours.standard_normal(5), theirs.standard_normal(5))
    assert np.array_equal(ours.random(3), theirs.random(3))
    assert np.array_equal(ours.integers(0, 2**62, 3), theirs.integers(0, 2**62, 3))


def test_kernel_and_python_draws_interleave_into_one_stream():
    """Kernel, Python, kernel, kernel (empty), Python: one Generator's stream, in order."""
    rng = np.random.default_rng(2024)
    drawn = np.concatenate([_kernel_normals(rng, 516), rng.standard_normal(3), _kernel_normals(rng, 7),
                            _kernel_normals(rng, 0), rng.standard_normal(2)])
    assert np.array_equal(drawn, np.random.default_rng(2024).standard_normal(516 + 3 + 7 + 2))


@pytest.mark.parametrize("seed", [5, 99])
def test_the_ziggurats_rare_paths_are_drawn_and_match(seed):
    """100 000 draws cross the tail and both wedge outcomes (counted): still numpy's values, in order."""
    size = 100_000
    walked, counts = _ziggurat_paths(seed, size)
    assert np.array_equal(walked, np.random.default_rng(seed).standard_normal(size))     # the walk is numpy's
    # ~26 tail and ~700 wedge draws are expected per 100 000 (P(idx 0) (1 - ki[0] / 2**52) = 2.6e-4)
    assert counts["tail"] >= 5 and counts["wedge accepted"] >= 100 and counts["wedge rejected"] >= 5, counts
    assert np.array_equal(_kernel_normals(np.random.default_rng(seed), size), walked)


def test_a_retried_tail_is_drawn_right():
    """A seed whose stream retries the tail's acceptance loop: the kernel follows it."""
    seed = next(s for s in range(200) if _ziggurat_paths(s, 20_000)[1]["tail retries"])
    assert np.array_equal(_kernel_normals(np.random.default_rng(seed), 20_000),
                          np.random.default_rng(seed).standard_normal(20_000))


@pytest.mark.parametrize("bit_generator", OTHER_BIT_GENERATORS + [_SubclassedPCG64])
def test_other_bit_generators_through_their_pointers(bit_generator):
    """Bit generators other than numpy's PCG64 are drawn through their C functions: the same values and state."""
    ours, theirs = np.random.Generator(bit_generator(11)), np.random.Generator(bit_generator(11))
    for size in (1, 516, 100_000):
        assert np.array_equal(_kernel_normals(ours, size), theirs.standard_normal(size))
    assert np.array_equal(ours.standard_normal(4), theirs.standard_normal(4))
