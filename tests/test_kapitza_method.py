"""The generalized Kapitza method (paper sec. III, eq. 29-47) and its validation on the classic
Kapitza pendulum (:mod:`acrobot.analysis.kapitza.method`, :mod:`~.kapitza.pendulum`)."""

from __future__ import annotations

import math
from functools import cache

import numpy as np
import pytest

from acrobot.analysis.kapitza.method import (
    FourierResult,
    dominant_frequencies,
    effective_potential,
    fourier_coefficients,
    split_slow_fast,
)
from acrobot.analysis.kapitza.pendulum import (
    pendulum_effective_potential,
    pendulum_is_stable,
    pendulum_monodromy,
    pendulum_stability_margin,
    pendulum_threshold_omega,
    stability_chart,
)

G = 9.81
L = 1.0


def textbook(length: float, amplitude: float, g: float = G) -> float:
    """First-order averaging threshold a^2 omega^2 = 2 g l."""
    return math.sqrt(2.0 * g * length) / amplitude


@cache
def threshold(ratio: float, method: str, length: float = L) -> float:
    return pendulum_threshold_omega(length, ratio * length, G, method=method)


# ------------------------------------------------------------------------------------------
# Fourier coefficients
# ------------------------------------------------------------------------------------------


def test_fourier_stationary_exact_with_unaligned_sampling() -> None:
    omega = 2.0 * math.pi * 5.0  # T = 0.2 s
    fs = 997.0  # 199.4 samples per period: windows never start on a sample
    t = np.arange(0.0, 4.0, 1.0 / fs)
    a_true = np.array([1.0, -0.4, 0.25])
    b_true = np.array([0.3, 0.7, -0.15])
    f = 0.5 + sum(
        a_true[k - 1] * np.cos(k * omega * t) + b_true[k - 1] * np.sin(k * omega * t)
        for k in (1, 2, 3)
    )
    f = f + 0.2 * np.cos(7 * omega * t)  # an out-of-band harmonic that must not leak
    period = 2.0 * math.pi / omega
    res = fourier_coefficients(t, f, omega, n_harmonics=3, window=3 * period, step=0.25)
    assert isinstance(res, FourierResult)
    n_win = res.t_centre.size
    assert n_win == int((t[-1] - 3 * period) // 0.25) + 1
    assert res.a.shape == (n_win, 3) and res.b.shape == (n_win, 3) and res.mean.shape == (n_win,)
    np.testing.assert_allclose(np.diff(res.t_centre), 0.25, rtol=1e-12)
    assert res.t_centre[0] == pytest.approx(t[0] + 1.5 * period)
    assert res.window == pytest.approx(3 * period)
    # Cubic-spline resampling error at ~200 samples/period is O((k omega dt)^4) ~ 1e-7 for the
    # k = 7 term and ~1e-10 for k <= 3; the aligned trapezoid rule is exact for harmonics.
    np.testing.assert_allclose(res.a, np.broadcast_to(a_true, res.a.shape), atol=1e-6)
    np.testing.assert_allclose(res.b, np.broadcast_to(b_true, res.b.shape), atol=1e-6)
    np.testing.assert_allclose(res.mean, 0.5, atol=1e-6)
    with pytest.raises(ValueError):
        res.a[0, 0] = 1.0  # frozen arrays


def test_fourier_recovers_slowly_varying_forcing() -> None:
    omega = 2.0 * math.pi * 5.0
    big_omega = omega / 500.0  # slow modulation
    fs = 1013.0
    t = np.arange(0.0, 30.0, 1.0 / fs)
    a0 = np.array([1.0, 0.5, -0.3])
    b0 = np.array([-0.6, 0.2, 0.4])

    def amp(t_: np.ndarray, k: int, base: np.ndarray, phase: float) -> np.ndarray:
        return base[k - 1] * (1.0 + 0.1 * np.sin(big_omega * t_ + phase * k))

    def mean_fn(t_: np.ndarray) -> np.ndarray:
        return 0.5 + 0.05 * np.sin(big_omega * t_)

    f = mean_fn(t) + sum(
        amp(t, k, a0, 0.3) * np.cos(k * omega * t) + amp(t, k, b0, 1.1) * np.sin(k * omega * t)
        for k in (1, 2, 3)
    )
    res = fourier_coefficients(t, f, omega, n_harmonics=3)  # one period, hop T/2
    tc = res.t_centre
    a_exp = np.stack([amp(tc, k, a0, 0.3) for k in (1, 2, 3)], axis=1)
    b_exp = np.stack([amp(tc, k, b0, 1.1) for k in (1, 2, 3)], axis=1)
    # Tolerance 1e-3: eq. 30-31 over one period of a non-stationary signal leak a linear trend
    # of a coefficient into the other quadrature by A'/(2 k omega) <= 1e-4 and a trend of the
    # mean into a_k, b_k by 2 c'/(k omega) <= 2e-4 (measured max error 4.0e-4); curvature adds
    # only (Omega T)^2 / 24 * 0.1 ~ 7e-7.
    np.testing.assert_allclose(res.a, a_exp, atol=1e-3)
    np.testing.assert_allclose(res.b, b_exp, atol=1e-3)
    np.testing.assert_allclose(res.mean, mean_fn(tc), atol=1e-3)
    assert res.t_centre.size > 200


def test_fourier_input_validation() -> None:
    t = np.linspace(0.0, 1.0, 1001)
    f = np.sin(2 * math.pi * 5 * t)
    omega = 2 * math.pi * 5
    with pytest.raises(ValueError, match="omega"):
        fourier_coefficients(t, f, 0.0)
    with pytest.raises(ValueError, match="integer number"):
        fourier_coefficients(t, f, omega, window=0.3)  # 1.5 periods
    with pytest.raises(ValueError, match="longer than the record"):
        fourier_coefficients(t, f, omega, window=2.0)
    with pytest.raises(ValueError, match="too coarse"):
        fourier_coefficients(t, f, omega, n_harmonics=200)
    with pytest.raises(ValueError, match="strictly increasing"):
        fourier_coefficients(t[::-1], f, omega)


# ------------------------------------------------------------------------------------------
# Dominant frequencies, slow/fast split
# ------------------------------------------------------------------------------------------


def test_dominant_frequencies_two_tones() -> None:
    fs = 200.0
    t = np.arange(0.0, 20.0, 1.0 / fs)
    y = (
        1.0 * np.sin(2 * math.pi * 3.7 * t + 0.4)
        + 0.35 * np.cos(2 * math.pi * 11.3 * t)
        + 0.2 * t  # trend, removed by detrend=True
        + 3.0
    )
    peaks = dominant_frequencies(t, y, n=2)
    assert len(peaks) == 2
    (f1, a1), (f2, a2) = peaks
    # Brief asks ~1 %; with a 0.05 Hz natural bin, 8x zero padding and log-parabolic
    # interpolation the method is far better (measured < 1e-4 relative), so 1 % is generous.
    assert f1 == pytest.approx(3.7, rel=1e-2)
    assert a1 == pytest.approx(1.0, rel=1e-2)
    assert f2 == pytest.approx(11.3, rel=1e-2)
    assert a2 == pytest.approx(0.35, rel=1e-2)
    # a much tighter check of the frequency, as the lead uses it to identify the fast period
    assert abs(f1 - 3.7) < 1e-3 and abs(f2 - 11.3) < 1e-3
    with pytest.raises(ValueError, match="uniformly"):
        dominant_frequencies(t**1.1, y)


def test_split_slow_fast_moving_average() -> None:
    omega = 2 * math.pi * 10.0
    period = 2 * math.pi / omega
    big = 0.5
    t = np.arange(0.0, 10.0, 1.0 / 1234.0)
    slow_true = 0.3 * np.sin(big * t) + 0.1 * t
    fast_true = 0.2 * np.cos(omega * t) + 0.05 * np.sin(2 * omega * t + 0.3)
    slow, fast = split_slow_fast(t, slow_true + fast_true, omega)
    np.testing.assert_allclose(slow + fast, slow_true + fast_true, rtol=0, atol=1e-12)
    inner = (t > t[0] + period) & (t < t[-1] - period)
    # A centred one-period average is exact for linear and T-periodic parts and multiplies a
    # slow sinusoid by sinc(Omega T / 2); the spline antiderivative error is ~1e-10.
    x = big * period / 2
    expected = 0.3 * np.sin(big * t) * math.sin(x) / x + 0.1 * t
    np.testing.assert_allclose(slow[inner], expected[inner], atol=1e-8)
    np.testing.assert_allclose(fast[inner], (slow_true + fast_true - expected)[inner], atol=1e-8)
    with pytest.raises(ValueError, match="unknown method"):
        split_slow_fast(t, slow_true, omega, method="lowpass")
    with pytest.raises(ValueError, match="omega"):
        split_slow_fast(t, slow_true, -1.0)


# ------------------------------------------------------------------------------------------
# Effective potential
# ------------------------------------------------------------------------------------------


def test_effective_potential_hand_computed() -> None:
    X = np.array([0.0, 0.5])
    U = np.array([1.0, -2.0])
    a = np.array([[2.0, 1.0], [0.0, 3.0]])
    b = np.array([[0.0, 2.0], [1.0, 0.0]])
    m, omega = 2.0, 0.5  # 1 / (4 m omega^2) = 0.5
    # row 0: 0.5 * ((4 + 0)/1 + (1 + 4)/4) = 2.625 ; row 1: 0.5 * ((0 + 1)/1 + (9 + 0)/4) = 1.625
    expected = np.array([1.0 + 2.625, -2.0 + 1.625])
    np.testing.assert_allclose(effective_potential(X, U, a, b, m, omega), expected, rtol=1e-14)
    with pytest.raises(ValueError, match="shape"):
        effective_potential(X, U, a[:1], b[:1], m, omega)
    with pytest.raises(ValueError, match="m must be"):
        effective_potential(X, U, a, b, 0.0, omega)


def test_pendulum_effective_potential_closed_form() -> None:
    m, length, amp, omega = 2.0, 0.7, 0.03, 60.0
    X, U, u_eff = pendulum_effective_potential(
        length, amp, omega, G, mass=m, x_grid=np.linspace(-3.0, 3.0, 25)
    )
    # eq. 47 with a_1 = -m a omega^2 sin X gives m g l cos X + m a^2 omega^2 sin^2 X / 4;
    # the numerical Fourier route is limited by spline/trapezoid error (~1e-10 relative).
    closed = m * G * length * np.cos(X) + m * amp**2 * omega**2 * np.sin(X) ** 2 / 4
    np.testing.assert_allclose(U, m * G * length * np.cos(X), rtol=1e-14)
    np.testing.assert_allclose(u_eff, closed, rtol=0, atol=1e-8 * m * G * length)


# ------------------------------------------------------------------------------------------
# Kapitza pendulum
# ------------------------------------------------------------------------------------------


@pytest.mark.parametrize("ratio", [0.01, 0.05, 0.1, 0.2])
def test_floquet_and_simulation_thresholds_agree(ratio: float) -> None:
    w_f = threshold(ratio, "floquet")
    w_s = threshold(ratio, "simulate")
    # 1 %: the simulation's bias from the finite run (100 sqrt(l/g)) and the 0.05 rad offset is
    # measured at +0.04..0.08 %; the multisection resolution is ~0.02 %.
    assert w_s == pytest.approx(w_f, rel=1e-2)
    assert w_s > textbook(L, ratio * L)  # both beat the first-order estimate


@pytest.mark.parametrize("ratio", [0.01, 0.02, 0.05])
def test_effective_threshold_close_to_floquet(ratio: float) -> None:
    w_e = threshold(ratio, "effective")
    w_f = threshold(ratio, "floquet")
    # Required: 5 % for a/l <= 0.05.  Eq. 47 is first-order averaging; its error is the Mathieu
    # correction 7/32 (a/l)^2 (5.5e-4 at a/l = 0.05), so it is also checked at that size.
    assert w_e == pytest.approx(w_f, rel=5e-2)
    assert (w_f - w_e) / w_f == pytest.approx(7.0 / 32.0 * ratio**2, rel=0.05, abs=2e-6)


@pytest.mark.parametrize(("length", "ratio"), [(1.0, 0.01), (0.5, 0.05), (2.0, 0.2)])
def test_effective_threshold_matches_textbook(length: float, ratio: float) -> None:
    w_e = threshold(ratio, "effective", length)
    # The effective method reproduces a^2 omega^2 = 2 g l; what is left is the 4th-order
    # finite difference on the 0.01 rad grid (~1e-9) and brentq's rtol (1e-7).
    assert w_e == pytest.approx(textbook(length, ratio * length), rel=1e-6)


@pytest.mark.parametrize("ratio", [0.01, 0.05, 0.1, 0.2])
def test_floquet_threshold_matches_mathieu_series(ratio: float) -> None:
    # Mathieu a_0 curve a = -q^2/2 + 7 q^4/128 - 29 q^6/2304 with a = -4 g/(l w^2), q = 2 a/l
    # gives w / w0 = (1 - 7/16 e^2 + 29/72 e^4)^(-1/2); the next term is O(e^6) ~ 6e-5 at 0.2.
    e = ratio
    series = (1.0 - 7.0 / 16.0 * e**2 + 29.0 / 72.0 * e**4) ** -0.5
    assert threshold(ratio, "floquet") / textbook(L, e * L) == pytest.approx(series, rel=5e-5)


def test_is_stable_brackets_threshold_all_methods() -> None:
    ratio = 0.1
    w_f = threshold(ratio, "floquet")
    for method in ("floquet", "effective", "simulate"):
        assert not pendulum_is_stable(L, ratio * L, 0.97 * w_f, G, method=method), method
        assert pendulum_is_stable(L, ratio * L, 1.03 * w_f, G, method=method), method
    # no vibration: the inverted pendulum falls
    assert not pendulum_is_stable(L, 0.0, 50.0, G, method="simulate")
    assert pendulum_stability_margin(L, 0.0, 50.0, G, method="effective") > 0.0


def test_monodromy_is_symplectic() -> None:
    M = pendulum_monodromy(0.8, 0.04, 120.0, G)
    assert M.shape == (2, 2)
    # Liouville: no damping term, so det M = 1 up to the integration tolerance (rtol 1e-10).
    assert np.linalg.det(M) == pytest.approx(1.0, abs=1e-8)
    margin = pendulum_stability_margin(0.8, 0.04, 120.0, G, method="floquet")
    assert margin == pytest.approx(abs(np.trace(M)) / 2 - 1, abs=1e-12)


@pytest.mark.parametrize("method", ["floquet", "effective", "simulate"])
def test_stability_chart_consistent_with_thresholds(method: str) -> None:
    ratios = np.array([0.1, 0.2])
    w0 = np.array([textbook(L, r * L) for r in ratios])
    factors = np.array([0.9, 0.98, 1.02, 1.1])
    chart = np.zeros((2, 4), dtype=bool)
    for i, r in enumerate(ratios):  # one chart row per ratio, omegas scaled by that ratio
        chart[i] = stability_chart([r], factors * w0[i], L, G, method=method)[0]
    th = np.array([threshold(float(r), method) for r in ratios])
    expected = (factors[None, :] * w0[:, None]) > th[:, None]
    np.testing.assert_array_equal(chart, expected)
    full = stability_chart(ratios, [10.0, 30.0, 60.0], L, G, method="floquet")
    assert full.shape == (2, 3) and full.dtype == bool


def test_pendulum_input_validation() -> None:
    with pytest.raises(ValueError, match="length"):
        pendulum_is_stable(0.0, 0.1, 50.0)
    with pytest.raises(ValueError, match="length"):
        pendulum_threshold_omega(-1.0, 0.1)
    with pytest.raises(ValueError, match="omega"):
        pendulum_is_stable(1.0, 0.1, 0.0)
    with pytest.raises(ValueError, match="omega"):
        stability_chart([0.1], [-3.0])
    with pytest.raises(ValueError, match="amplitude"):
        pendulum_threshold_omega(1.0, 0.0)
    with pytest.raises(ValueError, match="unknown method"):
        pendulum_is_stable(1.0, 0.1, 50.0, method="averaging")
    with pytest.raises(ValueError, match="unknown method"):
        pendulum_threshold_omega(1.0, 0.1, method="Floquet")
    with pytest.raises(ValueError, match="unknown method"):
        stability_chart([0.1], [50.0], method="nope")
    with pytest.raises(ValueError, match="continuous margin"):
        pendulum_stability_margin(1.0, 0.1, 50.0, method="simulate")
