"""Error bounds of the vectorisable trigonometry of :mod:`acrobot.batch._fastmath`.

Reference: numpy's ``longdouble`` functions (x87 80-bit ``sinl``/``cosl``/``atan2l``, a
64-bit significand), i.e. the true value to about 2⁻¹¹ ulp of a double, so the measured
error is the functions' own, in ulps of the correctly rounded double result. The bound
stated by the module is 2 ulp (measured: ≈ 1.56 ulp for sincos, ≈ 1.5 for atan2); the float64
libm (``numpy.sin``) is checked too, to ``2 + 1`` ulp (libm's own error, < 1 ulp).
"""

from __future__ import annotations

import numpy as np
import pytest
from numba import njit

from acrobot.batch._fastmath import FASTMATH, atan2, sincos, wrap

pytestmark = pytest.mark.skipif(
    np.finfo(np.longdouble).nmant < 63, reason="needs an 80-bit long double reference"
)
BOUND = 2.0  # [ulp], the module's stated bound
N_ARGS = 10_000_000


@njit(fastmath=set(FASTMATH), error_model="numpy")
def _sincos_many(x, s, c):
    for i in range(x.size):
        s[i], c[i] = sincos(x[i])


@njit(fastmath=set(FASTMATH), error_model="numpy")
def _atan2_many(y, x, out):
    for i in range(x.size):
        out[i] = atan2(y[i], x[i])


@njit(fastmath=set(FASTMATH), error_model="numpy")
def _wrap_many(x, out):
    for i in range(x.size):
        out[i] = wrap(x[i])


def _ulps(value: np.ndarray, ref: np.ndarray) -> np.ndarray:
    """|value - ref| in ulps of the double nearest to ``ref`` (long double)."""
    ulp = np.spacing(np.abs(ref.astype(np.float64))).astype(np.longdouble)
    return np.abs((value.astype(np.longdouble) - ref) / ulp).astype(np.float64)


def _arguments(rng: np.random.Generator) -> np.ndarray:
    """10⁷ angles [rad] over the range the batch state reaches: mostly |x| < 20 (a balancing
    or swinging run), a tenth out to 1e4 (helicoptering rows), a tenth out to 2²⁰ π/2 (the
    bound of the stated range), and a tenth within 1e-6 of a multiple of π/2 (where the
    reduction loses most)."""
    m = N_ARGS // 10
    near = (rng.integers(-20000, 20000, m) * (np.pi / 2)) + rng.uniform(-1e-6, 1e-6, m)
    return np.concatenate(
        [
            rng.uniform(-20.0, 20.0, N_ARGS - 3 * m),
            rng.uniform(-1e4, 1e4, m),
            rng.uniform(-(2.0**20) * np.pi / 2, 2.0**20 * np.pi / 2, m),
            near,
        ]
    )


def test_sincos_within_two_ulp_over_ten_million_arguments():
    x = _arguments(np.random.default_rng(12))
    s = np.empty_like(x)
    c = np.empty_like(x)
    _sincos_many(x, s, c)
    xl = x.astype(np.longdouble)
    es = _ulps(s, np.sin(xl))
    ec = _ulps(c, np.cos(xl))
    assert es.max() <= BOUND, f"sin: {es.max():.3f} ulp at x = {x[es.argmax()]!r}"
    assert ec.max() <= BOUND, f"cos: {ec.max():.3f} ulp at x = {x[ec.argmax()]!r}"
    # against the float64 libm as well (its own error is below 1 ulp)
    assert _ulps(s, np.sin(x).astype(np.longdouble)).max() <= BOUND + 1.0
    assert _ulps(c, np.cos(x).astype(np.longdouble)).max() <= BOUND + 1.0


def test_sincos_special_values():
    x = np.array([0.0, -0.0, np.pi / 2, np.pi, -np.pi, 1e-300, np.inf, -np.inf, np.nan])
    s = np.empty_like(x)
    c = np.empty_like(x)
    _sincos_many(x, s, c)
    np.testing.assert_allclose(s[:6], np.sin(x[:6]), rtol=3e-16, atol=1e-300)
    np.testing.assert_allclose(c[:6], np.cos(x[:6]), rtol=3e-16, atol=1e-300)
    assert np.isnan(s[6:]).all() and np.isnan(c[6:]).all()  # a diverged state stays NaN


def test_atan2_within_two_ulp_on_all_quadrants():
    rng = np.random.default_rng(3)
    m = 2_000_000
    y = rng.standard_normal(m) * 10.0 ** rng.uniform(-6, 6, m)
    x = rng.standard_normal(m) * 10.0 ** rng.uniform(-6, 6, m)
    # the CoM of a balancing run: x_c small, y_c ≈ 1 m (θs near 0), and the axes
    y = np.concatenate([y, rng.uniform(-0.05, 0.05, m), [1.0, -1.0, 0.0, 0.0]])
    x = np.concatenate([x, rng.uniform(0.9, 1.1, m), [0.0, 0.0, 1.0, -1.0]])
    out = np.empty_like(x)
    _atan2_many(y, x, out)
    e = _ulps(out, np.arctan2(y.astype(np.longdouble), x.astype(np.longdouble)))
    assert e.max() <= BOUND, f"atan2: {e.max():.3f} ulp at {(y[e.argmax()], x[e.argmax()])}"


def test_wrap_is_the_remainder_to_one_ulp():
    rng = np.random.default_rng(4)
    x = np.concatenate([rng.uniform(-20, 20, 500_000), rng.uniform(-1e5, 1e5, 500_000)])
    out = np.empty_like(x)
    _wrap_many(x, out)
    two_pi = 2 * np.pi * np.longdouble(1)  # 2π to 64 bits
    xl = x.astype(np.longdouble)
    ref = xl - two_pi * np.round(xl / two_pi)
    assert np.all(np.abs(out) <= np.pi + 1e-15)
    err = np.abs(out.astype(np.longdouble) - ref).astype(np.float64)
    assert np.all(err <= np.spacing(np.abs(x)) + np.spacing(np.pi))  # remainder to an ulp of x
