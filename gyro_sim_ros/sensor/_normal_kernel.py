"""Numba kernel of the sensor's standard normal draws: numpy's ziggurat on numpy's own bit generator state.

:func:`standard_normal_into` fills an array with what ``Generator.standard_normal(out.size)``
would draw, and moves the Generator's state on as numpy would, so its Python-side stream
continues where the kernel left it. The bit generator is given by the entries G_* of
``_kernel_layout`` (``_chain_kernel.bit_generator_pointers``):

* numpy's ``PCG64`` (``np.random.default_rng``, every Generator of the triad): G_PCG64 holds the
  address of its ``pcg64_random_t`` (128-bit state then increment, each as two uint64 words, low
  word first: numpy's native ``__uint128_t`` layout on x86-64, checked when the pointers are
  made). The kernel reads the state once per call, steps the LCG (state * MULT + inc mod 2**128)
  and its XSL-RR output in registers, and writes the state back at the end: no call per draw.
* any other bit generator (G_PCG64 = 0): each 64-bit word and double through the bit
  generator's own C functions (``next_uint64`` / ``next_double`` at the addresses numpy's
  ctypes interface gives), one indirect call per word.

Both run :func:`_ziggurat_normal`'s code, numpy's ``random_standard_normal``
(distributions.c) line by line but for a branch-free sign (the same doubles): the same numbers
in the same order. Not thread-safe against
other users of that Generator (the chain or the bias model owns it).
"""

from __future__ import annotations

import os

import numba
import numpy as np
from llvmlite import ir
from numba.core import types
from numba.extending import intrinsic
from numba.np.random._constants import fi_double, ki_double, wi_double, ziggurat_nor_inv_r, ziggurat_nor_r  # numpy's

from gyro_sim_ros.physics.backend import cached_dispatchers, refresh_stale_caches
from gyro_sim_ros.sensor._kernel_layout import G_NEXT_DOUBLE, G_NEXT_UINT64, G_PCG64, G_STATE

# PCG_DEFAULT_MULTIPLIER_128 of numpy's pcg64.h, as its high and low 64-bit words
PCG64_MULT_HIGH = np.uint64(2549297995355413924)
PCG64_MULT_LOW = np.uint64(4865540595714422341)
_WORD_MASK = np.uint64(63)
_DOUBLE_SCALE = 1.0 / 9007199254740992.0          # 2**-53: numpy's next_double of a 64-bit word
_SHIFT_DOUBLE = np.uint64(11)
_SHIFT_ROTATE = np.uint64(58)
#: numpy's ziggurat widths wi_double, then their negatives: entry ``r & 0x1ff`` of a 64-bit word
#: ``r`` is the signed width of its layer (bits 0-7) and sign (bit 8)
SIGNED_WI = np.concatenate([wi_double, -wi_double])


def _bit_generator_call(result):
    """Make an intrinsic calling ``result (*)(void *)`` at a runtime address (a bit generator's next_*)."""
    @intrinsic
    def call(typingctx, function, state):
        sig = result(types.int64, types.int64)

        def codegen(context, builder, signature, args):
            pointer = ir.IntType(8).as_pointer()
            returns = ir.IntType(64) if result is types.uint64 else ir.DoubleType()
            fn = builder.inttoptr(args[0], ir.FunctionType(returns, [pointer]).as_pointer())
            return builder.call(fn, [builder.inttoptr(args[1], pointer)])

        return sig, codegen
    return call


_next_uint64 = _bit_generator_call(types.uint64)
_next_double = _bit_generator_call(types.float64)


@intrinsic
def _load_word(typingctx, address):
    """Read the uint64 at ``address`` (int64)."""
    sig = types.uint64(types.int64)

    def codegen(context, builder, signature, args):
        word = ir.IntType(64)
        return builder.load(builder.inttoptr(args[0], word.as_pointer()), align=8)

    return sig, codegen


@intrinsic
def _store_word(typingctx, address, value):
    """Write the uint64 ``value`` at ``address`` (int64)."""
    sig = types.void(types.int64, types.uint64)

    def codegen(context, builder, signature, args):
        word = ir.IntType(64)
        builder.store(args[1], builder.inttoptr(args[0], word.as_pointer()), align=8)
        return context.get_dummy_value()

    return sig, codegen


@intrinsic
def _high_product(typingctx, a, b):
    """Return the high 64 bits of the 128-bit product of two uint64 (one ``mul`` on x86-64)."""
    sig = types.uint64(types.uint64, types.uint64)

    def codegen(context, builder, signature, args):
        wide = ir.IntType(128)
        product = builder.mul(builder.zext(args[0], wide), builder.zext(args[1], wide))
        return builder.trunc(builder.lshr(product, ir.Constant(wide, 64)), ir.IntType(64))

    return sig, codegen


@numba.njit(inline="always")
def _pcg64_next64(source):
    """Step numpy's PCG64 and return (its next 64-bit output, the new source).

    ``source`` = (state low, state high, increment low, increment high) uint64 words.
    pcg64.h: state = state * MULT + inc (mod 2**128), then XSL-RR: rotr64(high ^ low, high >> 58).
    """
    low, high, inc_low, inc_high = source
    product_low = low * PCG64_MULT_LOW
    product_high = _high_product(low, PCG64_MULT_LOW) + low * PCG64_MULT_HIGH + high * PCG64_MULT_LOW
    new_low = product_low + inc_low
    carry = np.uint64(1) if new_low < product_low else np.uint64(0)
    new_high = product_high + inc_high + carry
    folded = new_high ^ new_low
    rotation = new_high >> _SHIFT_ROTATE
    word = (folded >> rotation) | (folded << ((np.uint64(64) - rotation) & _WORD_MASK))
    return word, (new_low, new_high, inc_low, inc_high)


@numba.njit(inline="always")
def _pcg64_next_double(source):
    """Return (numpy's pcg64_next_double, the new source): the top 53 bits of next64 times 2**-53."""
    word, source = _pcg64_next64(source)
    return float(word >> _SHIFT_DOUBLE) * _DOUBLE_SCALE, source


@numba.njit(inline="always")
def _pointer_next64(source):
    """Return (the bit generator's next_uint64, ``source``).

    ``source`` = the addresses (next_uint64, next_double, state) of the bit generator's C interface.
    """
    return _next_uint64(source[0], source[2]), source


@numba.njit(inline="always")
def _pointer_next_double(source):
    """Return (the bit generator's next_double, ``source``), as :func:`_pointer_next64`."""
    return _next_double(source[1], source[2]), source


def _ziggurat_normal(next64, next_double):
    """Make numpy's ``random_standard_normal`` drawing from ``next64`` / ``next_double``.

    Each takes a source (a tuple: the generator's state or addresses) and returns (the draw,
    the new source); the made function does the same with the normal draw. distributions.c's
    ziggurat line by line but for the sign: numpy negates ``rabs * wi[idx]`` when bit 8 of the
    word is set, here ``rabs`` is multiplied by ``-wi[idx]`` (:data:`SIGNED_WI`, the same
    double: IEEE-754 rounds a product's magnitude whatever its sign), with no branch on a
    random bit (which took ~half of the draw's time, mispredicted every other draw). Inlined
    into the caller's loop (numba IR inlining): as a call it took ~2x as long per draw.
    """
    @numba.njit(inline="always")
    def standard_normal(source):
        while True:
            r, source = next64(source)
            idx = r & np.uint64(0xff)
            rabs = (r >> np.uint64(9)) & np.uint64(0x000fffffffffffff)
            x = rabs * SIGNED_WI[r & np.uint64(0x1ff)]      # numpy: rabs * wi[idx], negated if bit 8
            if rabs < ki_double[idx]:
                return x, source                     # 99.3 % of the time
            if idx == 0:
                while True:
                    u, source = next_double(source)
                    xx = -ziggurat_nor_inv_r * np.log1p(-u)
                    u, source = next_double(source)
                    yy = -np.log1p(-u)
                    if yy + yy > xx * xx:
                        if (rabs >> np.uint64(8)) & np.uint64(1):
                            return -(ziggurat_nor_r + xx), source
                        return ziggurat_nor_r + xx, source
            else:
                u, source = next_double(source)
                if (fi_double[idx - 1] - fi_double[idx]) * u + fi_double[idx] < np.exp(-0.5 * x * x):
                    return x, source
    return standard_normal


_pcg64_normal = _ziggurat_normal(_pcg64_next64, _pcg64_next_double)
_pointer_normal = _ziggurat_normal(_pointer_next64, _pointer_next_double)


@numba.njit
def _pcg64_fill(words, out):
    """out[:] = normal draws of the PCG64 whose state words are at address ``words`` (read once, written back)."""
    source = (_load_word(words), _load_word(words + 8), _load_word(words + 16), _load_word(words + 24))
    for i in range(out.shape[0]):
        x, source = _pcg64_normal(source)
        out[i] = x
    _store_word(words, source[0])
    _store_word(words + 8, source[1])


@numba.njit
def _pointer_fill(addresses, out):
    """out[:] = normal draws through the bit generator's C functions, ``addresses`` as :func:`_pointer_next64`."""
    for i in range(out.shape[0]):
        x, addresses = _pointer_normal(addresses)
        out[i] = x


@numba.njit(cache=True)
def standard_normal_into(bitgen, out):
    """out[:] = ``Generator.standard_normal(out.size)`` of the bit generator ``bitgen`` (G_* entries).

    PCG64 (G_PCG64 != 0): its state read once, stepped in registers, written back at the end.
    Each path is a function of its own, so that its loop keeps its state in registers.
    """
    if bitgen[G_PCG64] != 0:
        _pcg64_fill(bitgen[G_PCG64], out)
    else:
        _pointer_fill((bitgen[G_NEXT_UINT64], bitgen[G_NEXT_DOUBLE], bitgen[G_STATE]), out)


# numba's cache does not follow the constants compiled in from other files
refresh_stale_caches(__name__.rsplit(".", 1)[-1], cached_dispatchers(globals()),
                     [os.path.join(os.path.dirname(__file__), "_kernel_layout.py")])
