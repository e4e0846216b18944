"""The inlined hypot and complex modulus of the kernels (``physics/_hypot_kernel.py``).

They must give libm's ``hypot`` bit for bit (numba's ``math.hypot`` and ``abs(complex)`` call
it; the kernels' seeded outputs, the golden files, were made with it): compared on millions
of arguments of every magnitude ratio and exponent (the inline common case, the libm
fallback for huge, tiny, zero and non-finite ones, the glibc bounds 2^+-511 and the inline
bounds 2^+-400 on both sides), and against the exact modulus in the cases where it is a
known float (Pythagorean triples, |z| of a real or imaginary z).
"""

import math

import numpy as np
import pytest


def hypot_module_or_skip():
    return pytest.importorskip("gyro_sim_ros.physics._hypot_kernel", reason="numba is not installed")


def _libm_mismatches(x: np.ndarray, y: np.ndarray) -> int:
    numba = pytest.importorskip("numba")
    module = hypot_module_or_skip()
    inline = module.hypot
    cabs = module.cabs

    @numba.njit
    def count(x, y):
        bad = 0
        for i in range(x.shape[0]):
            libm = math.hypot(x[i], y[i])           # numba: libm's hypot
            for value in (inline(x[i], y[i]), inline(y[i], x[i]), cabs(complex(x[i], y[i]))):
                if not (value == libm or (value != value and libm != libm)):
                    bad += 1
        return bad

    return count(x, y)


def _arguments(rng: np.random.Generator, n: int, low: int, high: int, spread: float) -> tuple[np.ndarray, np.ndarray]:
    """N pairs: exponents in [low, high], the second within +-spread binades of the first, random signs."""
    e1 = rng.integers(low, high, n)
    e2 = np.clip(e1 + np.round(rng.uniform(-spread, spread, n)).astype(int), -1074, 1023)
    x = np.ldexp(rng.uniform(0.5, 1.0, n), e1) * rng.choice([-1.0, 1.0], n)
    y = np.ldexp(rng.uniform(0.5, 1.0, n), e2) * rng.choice([-1.0, 1.0], n)
    return x, y


def test_hypot_is_libms_bit_for_bit_on_ordinary_arguments():
    rng = np.random.default_rng(1)
    x, y = _arguments(rng, 2_000_000, -60, 60, 30)              # the kernels' range, all ratios
    assert _libm_mismatches(x, y) == 0
    x = rng.normal(size=1_000_000)
    y = x * (1.0 + 1e-9 * rng.normal(size=x.size))               # |x| ~ |y|: the h <= 2 ay branch
    assert _libm_mismatches(x, y) == 0


@pytest.mark.slow
def test_hypot_is_libms_bit_for_bit_over_the_whole_exponent_range():
    rng = np.random.default_rng(2)
    for low, high, spread in ((-1074, 1024, 80), (-420, -380, 10), (380, 420, 10), (-530, -490, 10),
                              (490, 530, 10), (-1074, -1000, 60)):
        x, y = _arguments(rng, 2_000_000, low, high, spread)
        assert _libm_mismatches(x, y) == 0, (low, high)


def test_hypot_special_values_are_libms():
    special = np.array([0.0, -0.0, np.inf, -np.inf, np.nan, 5e-324, 1e-310, 2.0 ** -511, 2.0 ** -400,
                        2.0 ** -399, 2.0 ** 400, 2.0 ** 401, 2.0 ** 511, 2.0 ** 512, 1.7e308, 1.0, -3.0])
    x, y = np.meshgrid(special, special)
    assert _libm_mismatches(x.ravel(), y.ravel()) == 0


def test_hypot_exact_cases():
    module = hypot_module_or_skip()
    for a, b, c in ((3.0, 4.0, 5.0), (5.0, 12.0, 13.0), (20.0, 21.0, 29.0), (1e-5 * 3, 1e-5 * 4, None)):
        value = module.hypot(a, b)
        assert value == (c if c is not None else math.hypot(a, b))
    assert module.cabs(complex(-2.5, 0.0)) == 2.5
    assert module.cabs(complex(0.0, -7.25e-9)) == 7.25e-9
    assert module.hypot(1.0, 1e-20) == 1.0                      # ay <= ax 2^-54: ax + ay
    assert math.isinf(module.hypot(np.inf, np.nan)) and math.isnan(module.hypot(np.nan, 1.0))


def test_hypot_lanes_is_hypot_bit_for_bit():
    """The branch-free lane form (the closed form's vector roots): hypot's bits, its irregular lanes counted."""
    numba = pytest.importorskip("numba")
    module = hypot_module_or_skip()
    hypot_lanes, inline = module.hypot_lanes, module.hypot

    @numba.njit(error_model="numpy")
    def lanes_and_scalar(x, y, out):
        irregular = hypot_lanes(x, y, out, x.shape[0])
        bad = 0
        for i in range(x.shape[0]):
            value = inline(x[i], y[i])
            if not (out[i] == value or (out[i] != out[i] and value != value)):
                bad += 1
        return irregular, bad

    rng = np.random.default_rng(3)
    x, y = _arguments(rng, 400_000, -60, 60, 30)
    irregular, bad = lanes_and_scalar(x, y, np.empty_like(x))
    assert (irregular, bad) == (0, 0)
    special = np.array([0.0, -0.0, np.inf, np.nan, 5e-324, 2.0 ** -401, 2.0 ** -400, 2.0 ** 400, 2.0 ** 401, 1.0, -3.0])
    sx, sy = np.meshgrid(special, special)
    x = np.concatenate([sx.ravel(), _arguments(rng, 100_000, -1074, 1024, 80)[0]])
    y = np.concatenate([sy.ravel(), _arguments(rng, 100_000, -1074, 1024, 80)[1]])
    hi, lo = np.maximum(np.abs(x), np.abs(y)), np.minimum(np.abs(x), np.abs(y))
    with np.errstate(invalid="ignore"):
        common = (hi <= 2.0 ** 400) & ((lo >= 2.0 ** -400) | (lo == 0.0))
    irregular, bad = lanes_and_scalar(x, y, np.empty_like(x))
    assert bad == 0
    assert irregular == int((~common).sum()) > 0
