"""The generalized Kapitza effective-potential method (paper sec. III, eq. 29-47).

A particle of mass ``m`` obeys ``m x'' = -dU/dx + F(x, t)`` with ``F`` periodic in ``t`` at the
fundamental angular frequency ``omega`` (eq. 32).  Writing ``F`` as a Fourier series with
coefficients ``a_k(x)``, ``b_k(x)`` (eq. 29-31) and averaging over the fast motion gives the slow
motion ``m X'' = -dU_eff/dX`` with the effective potential (eq. 47)::

    U_eff(X) = U(X) + 1 / (4 m omega**2) * sum_k (a_k(X)**2 + b_k(X)**2) / k**2

This module holds the signal-processing pieces needed to apply the method to *sampled* forcing:
windowed Fourier coefficients (:func:`fourier_coefficients`), dominant frequencies
(:func:`dominant_frequencies`, :func:`select_peaks`, :func:`amplitude_spectrum`), the slow/fast
split (:func:`split_slow_fast`, eq. 33) and the effective potential itself
(:func:`effective_potential`, eq. 47). Its validation on the classic Kapitza pendulum is
:mod:`acrobot.analysis.kapitza.pendulum`; its application to the Acrobot,
:mod:`acrobot.analysis.kapitza.acrobot`. The reading is ``docs/reading.md`` ("The Kapitza
argument").

It depends only on numpy and scipy.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.interpolate import CubicSpline

from ...records import Record

__all__ = [
    "FourierResult",
    "amplitude_spectrum",
    "dominant_frequencies",
    "effective_potential",
    "fourier_coefficients",
    "select_peaks",
    "split_slow_fast",
]

# Relative tolerance used to decide that a requested window is an integer number of periods.
_PERIOD_RTOL = 1e-6

# --------------------------------------------------------------------------------------------
# Signal processing
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True, repr=False)
class FourierResult(Record):
    """Sliding-window Fourier coefficients of a sampled signal (eq. 30-31).

    Attributes
    ----------
    t_centre : ndarray, shape (n_win,)
        Centre time of each window [s].
    mean : ndarray, shape (n_win,)
        Window mean of the signal, ``(1/W) int f dt`` (equals ``a_0 / 2``), in signal units.
    a : ndarray, shape (n_win, K)
        Cosine coefficients ``a_k``, ``k = 1..K``, in signal units.
    b : ndarray, shape (n_win, K)
        Sine coefficients ``b_k``, ``k = 1..K``, in signal units.
    omega : float
        Fundamental angular frequency [rad/s].
    window : float
        Window length [s]; an integer number of periods ``2 pi / omega``.
    """

    t_centre: NDArray[np.float64]
    mean: NDArray[np.float64]
    a: NDArray[np.float64]
    b: NDArray[np.float64]
    omega: float
    window: float

    @property
    def n_harmonics(self) -> int:
        """Number of harmonics ``K``."""
        return int(self.a.shape[1])

    @property
    def amplitude(self) -> NDArray[np.float64]:
        """Harmonic amplitudes ``sqrt(a_k**2 + b_k**2)``, shape (n_win, K)."""
        return np.hypot(self.a, self.b)


def _frozen(x: NDArray[np.float64]) -> NDArray[np.float64]:
    x = np.ascontiguousarray(x, dtype=float)
    x.setflags(write=False)
    return x


def _positive(name: str, value: float) -> float:
    value = float(value)
    if not math.isfinite(value) or value <= 0.0:
        raise ValueError(f"{name} must be a finite positive number, got {value!r}")
    return value


def _nonnegative(name: str, value: float) -> float:
    value = float(value)
    if not math.isfinite(value) or value < 0.0:
        raise ValueError(f"{name} must be a finite non-negative number, got {value!r}")
    return value


def _time_signal(t: ArrayLike, y: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    if t.ndim != 1 or y.ndim != 1:
        raise ValueError(f"t and the signal must be 1-D, got shapes {t.shape} and {y.shape}")
    if t.shape != y.shape:
        raise ValueError(f"t and the signal must have the same shape, got {t.shape} and {y.shape}")
    if t.size < 4:
        raise ValueError(f"need at least 4 samples, got {t.size}")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(y))):
        raise ValueError("t and the signal must be finite")
    if np.any(np.diff(t) <= 0.0):
        raise ValueError("t must be strictly increasing")
    return t, y


def fourier_coefficients(
    t: ArrayLike,
    f: ArrayLike,
    omega: float,
    n_harmonics: int = 5,
    window: float | None = None,
    step: float | None = None,
) -> FourierResult:
    """Sliding-window Fourier coefficients ``a_k``, ``b_k`` of a sampled signal (eq. 30-31).

    For each window ``[c - W/2, c + W/2]`` of length ``W = n T`` (``T = 2 pi / omega``, ``n`` a
    positive integer)::

        a_k = (2/W) int f(t) cos(k omega t) dt,   b_k = (2/W) int f(t) sin(k omega t) dt,
        mean = (1/W) int f(t) dt

    The phase is referenced to absolute time ``t`` (so ``f = mean + sum_k a_k cos(k omega t) +
    b_k sin(k omega t)``, as in eq. 29).  For ``n = 1`` this is exactly eq. 30-31; for ``n > 1``
    it is their average over ``n`` consecutive periods.

    Quadrature: the samples are interpolated with a cubic spline (error O(dt**4)) onto a grid that
    is aligned with the window, i.e. spans *exactly* ``n`` periods with both endpoints included
    and at least the native sampling density, and the integrals are evaluated with the trapezoid
    rule on that grid.  For periodic integrands the trapezoid rule over a whole number of periods
    is spectrally accurate, so the result is limited only by the interpolation error (~1e-6
    relative at 100 samples per period of the highest harmonic present).

    Parameters
    ----------
    t : array_like, shape (n_t,)
        Sample times [s], strictly increasing (normally uniform).
    f : array_like, shape (n_t,)
        Signal samples (any unit).
    omega : float
        Fundamental angular frequency [rad/s], > 0.
    n_harmonics : int, optional
        Number of harmonics ``K`` (``k = 1..K``), >= 1.
    window : float, optional
        Window length [s]; must be an integer number of periods (relative tolerance 1e-6).
        Default: one period.
    step : float, optional
        Hop between consecutive window centres [s], > 0.  Default ``window / 2``.

    Returns
    -------
    FourierResult
        ``t_centre`` (n_win,), ``mean`` (n_win,), ``a`` (n_win, K), ``b`` (n_win, K), ``omega``,
        ``window``.  Windows lie entirely inside ``[t[0], t[-1]]``; the first starts at ``t[0]``.

    Raises
    ------
    ValueError
        On non-positive ``omega``/``step``, a window that is not an integer number of periods or
        longer than the record, or sampling too coarse for the highest harmonic (Nyquist).
    """
    t, f = _time_signal(t, f)
    omega = _positive("omega", omega)
    if int(n_harmonics) != n_harmonics or n_harmonics < 1:
        raise ValueError(f"n_harmonics must be a positive integer, got {n_harmonics!r}")
    n_harmonics = int(n_harmonics)
    period = 2.0 * math.pi / omega
    if window is None:
        n_periods = 1
    else:
        window = _positive("window", window)
        ratio = window / period
        n_periods = round(ratio)
        if n_periods < 1 or abs(ratio - n_periods) > _PERIOD_RTOL * max(ratio, 1.0):
            raise ValueError(
                f"window must be an integer number of fast periods 2*pi/omega = {period:.6g} s, "
                f"got {window:.6g} s ({ratio:.6g} periods)"
            )
    width = n_periods * period
    step = width / 2.0 if step is None else _positive("step", step)
    span = t[-1] - t[0]
    if width > span * (1.0 + 1e-12):
        raise ValueError(
            f"window ({width:.6g} s = {n_periods} period(s)) is longer than the record "
            f"({span:.6g} s)"
        )
    dt = float(np.median(np.diff(t)))
    samples_per_period = period / dt
    if samples_per_period <= 2.0 * n_harmonics:
        raise ValueError(
            f"sampling too coarse: {samples_per_period:.3g} samples per period cannot resolve "
            f"harmonic {n_harmonics} (need > {2 * n_harmonics})"
        )

    n_win = int(math.floor((span - width) / step * (1.0 + 1e-12))) + 1
    centres = t[0] + width / 2.0 + step * np.arange(n_win)
    # Aligned quadrature grid: n_periods * m intervals per window, endpoints included.
    m = max(int(math.ceil(samples_per_period)), 4 * (n_harmonics + 1))
    n_int = n_periods * m
    offsets = np.linspace(-width / 2.0, width / 2.0, n_int + 1)
    weights = np.full(n_int + 1, 1.0 / n_int)  # trapezoid weights divided by W
    weights[0] = weights[-1] = 0.5 / n_int

    spline = CubicSpline(t, f)
    k = np.arange(1, n_harmonics + 1)
    a = np.empty((n_win, n_harmonics))
    b = np.empty((n_win, n_harmonics))
    mean = np.empty(n_win)
    chunk = max(1, 2_000_000 // ((n_int + 1) * n_harmonics))  # bound the temporary arrays
    for s0 in range(0, n_win, chunk):
        sl = slice(s0, min(s0 + chunk, n_win))
        tq = centres[sl, None] + offsets[None, :]  # (n_chunk, n_int + 1)
        np.clip(tq, t[0], t[-1], out=tq)  # guard against round-off at the record ends
        wf = spline(tq) * weights[None, :]
        phase = omega * tq[:, :, None] * k[None, None, :]  # (n_chunk, n_int + 1, K)
        a[sl] = 2.0 * np.einsum("wq,wqk->wk", wf, np.cos(phase))
        b[sl] = 2.0 * np.einsum("wq,wqk->wk", wf, np.sin(phase))
        mean[sl] = wf.sum(axis=1)
    return FourierResult(
        t_centre=_frozen(centres),
        mean=_frozen(mean),
        a=_frozen(a),
        b=_frozen(b),
        omega=omega,
        window=width,
    )


def dominant_frequencies(
    t: ArrayLike, y: ArrayLike, n: int = 2, detrend: bool = True
) -> list[tuple[float, float]]:
    """The ``n`` strongest spectral peaks of a uniformly sampled signal.

    Method: optional removal of the least-squares linear trend, a Hann window, an FFT zero-padded
    to at least 8x the next power of two of the record length, then, for each peak, quadratic
    (parabolic) interpolation of the *log*-magnitude through the peak bin and its two neighbours
    (exact for a Gaussian lobe and very accurate for the Hann main lobe).  The amplitude is
    ``2 |X(f_peak)| / sum(w)``, i.e. the amplitude of a sinusoid ``A sin(2 pi f t + p)``.
    After a peak is taken, its neighbourhood of +-3 natural frequency bins (the Hann main lobe is
    +-2 bins wide) is suppressed before the next one is searched.  Only interior local maxima
    count, so a zero-frequency (DC) component is never reported.

    Accuracy: frequency to a small fraction of a natural bin ``1/(N dt)`` and amplitude to well
    below 1 % for tones separated by more than ~4 bins with comparable amplitudes (measured:
    ~1e-6 relative for clean tones).  If ``n`` exceeds the number of real tones, Hann side lobes
    (-31 dB and lower, beyond the suppressed neighbourhood) may be returned as weak peaks.

    Parameters
    ----------
    t : array_like, shape (n_t,)
        Uniform sample times [s] (relative spacing deviation <= 1e-6).
    y : array_like, shape (n_t,)
        Signal samples (any unit).
    n : int, optional
        Number of peaks wanted, >= 1.
    detrend : bool, optional
        Remove the linear trend first (default True).

    Returns
    -------
    list of (float, float)
        ``(frequency [Hz], amplitude [signal units])``, strongest first; fewer than ``n`` entries
        if the spectrum has fewer distinct peaks.
    """
    t, y = _time_signal(t, y)
    if int(n) != n or n < 1:
        raise ValueError(f"n must be a positive integer, got {n!r}")
    dts = np.diff(t)
    dt = float(np.mean(dts))
    if np.max(np.abs(dts - dt)) > 1e-6 * dt:
        raise ValueError("dominant_frequencies needs uniformly sampled data")
    n_t = t.size
    y = y - np.mean(y)
    if detrend:
        tc = t - np.mean(t)
        y = y - tc * (np.dot(tc, y) / np.dot(tc, tc))
    w = np.hanning(n_t)
    n_fft = 8 * (1 << int(math.ceil(math.log2(n_t))))
    mag = np.abs(np.fft.rfft(y * w, n=n_fft))  # type: ignore[operator, unused-ignore]  # y: an array by now
    pad = n_fft / n_t  # padded bins per natural bin
    half_width = int(math.ceil(3.0 * pad))
    tiny = np.finfo(float).tiny
    logmag = np.log(mag + tiny)
    # interior local maxima of the spectrum
    is_peak = np.zeros(mag.size, dtype=bool)
    is_peak[1:-1] = (mag[1:-1] >= mag[:-2]) & (mag[1:-1] > mag[2:]) & (mag[1:-1] > 0.0)
    available = mag.copy()
    available[~is_peak] = -1.0
    peaks: list[tuple[float, float]] = []
    while len(peaks) < n:
        i = int(np.argmax(available))
        if available[i] <= 0.0:
            break
        lm, l0, lp = logmag[i - 1], logmag[i], logmag[i + 1]
        denom = lm - 2.0 * l0 + lp
        delta = 0.0 if denom == 0.0 else 0.5 * (lm - lp) / denom
        delta = float(np.clip(delta, -0.5, 0.5))
        peak_log = l0 - 0.25 * (lm - lp) * delta
        freq = (i + delta) / (n_fft * dt)
        amp = 2.0 * math.exp(peak_log) / float(np.sum(w))
        peaks.append((float(freq), float(amp)))
        available[max(i - half_width, 0) : i + half_width + 1] = -1.0
    return peaks


def split_slow_fast(
    t: ArrayLike, y: ArrayLike, omega: float, method: str = "moving_average"
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Split a signal into a slow part ``X`` and a fast part ``xi = y - X`` (eq. 33).

    ``method="moving_average"`` (the only one): ``X(t) = (1/T) int_{t-T/2}^{t+T/2} y dt'`` with
    ``T = 2 pi / omega`` exactly one fast period, computed from the antiderivative of a cubic
    spline through the samples (no rounding of ``T`` to a whole number of samples).  It removes
    any stationary ``T``-periodic component completely and attenuates a slow sinusoid of angular
    frequency ``Omega`` only by ``sinc(Omega T / 2) ~ 1 - (Omega T)**2 / 24``.  Within ``T/2`` of
    either end of the record the window is shifted inside the record (not centred there).

    Parameters
    ----------
    t : array_like, shape (n_t,)
        Sample times [s], strictly increasing, spanning at least one period.
    y : array_like, shape (n_t,)
        Signal samples.
    omega : float
        Fast angular frequency [rad/s], > 0.
    method : str, optional
        ``"moving_average"``.

    Returns
    -------
    slow, fast : ndarray, shape (n_t,)
        ``slow + fast == y``.
    """
    t, y = _time_signal(t, y)
    omega = _positive("omega", omega)
    if method != "moving_average":
        raise ValueError(f"unknown method {method!r}; expected 'moving_average'")
    period = 2.0 * math.pi / omega
    if t[-1] - t[0] < period:
        raise ValueError(
            f"record ({t[-1] - t[0]:.6g} s) is shorter than one fast period ({period:.6g} s)"
        )
    anti = CubicSpline(t, y).antiderivative()
    centre = np.clip(t, t[0] + period / 2.0, t[-1] - period / 2.0)
    lo = np.maximum(centre - period / 2.0, t[0])
    hi = np.minimum(centre + period / 2.0, t[-1])
    slow = (anti(hi) - anti(lo)) / period
    return slow, y - slow


# --------------------------------------------------------------------------------------------
# Effective potential
# --------------------------------------------------------------------------------------------


def effective_potential(
    X: ArrayLike, U: ArrayLike, a: ArrayLike, b: ArrayLike, m: float, omega: float
) -> NDArray[np.float64]:
    """Effective potential of the generalized Kapitza method (eq. 47).

    ``U_eff(X) = U(X) + 1/(4 m omega**2) * sum_{k=1}^{K} (a_k(X)**2 + b_k(X)**2) / k**2``

    Parameters
    ----------
    X : array_like, shape (n,)
        Slow coordinate grid (only its shape is used; unit of the coordinate, e.g. [m]).
    U : array_like, shape (n,)
        Static potential on the grid [J].
    a, b : array_like, shape (n, K) or (n,)
        Fourier coefficients of the fast force ``F(X, t)`` (eq. 29) [N]; column ``k-1`` is
        harmonic ``k``.  1-D input is treated as ``K = 1``.
    m : float
        Mass (inertia) conjugate to the coordinate [kg], > 0.
    omega : float
        Fundamental angular frequency of the forcing [rad/s], > 0.

    Returns
    -------
    ndarray, shape (n,)
        ``U_eff`` [J].
    """
    X = np.asarray(X, dtype=float)
    U = np.asarray(U, dtype=float)
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    m = _positive("m", m)
    omega = _positive("omega", omega)
    if X.ndim != 1 or U.shape != X.shape:
        raise ValueError(f"X and U must be 1-D of equal length, got {X.shape} and {U.shape}")
    if a.ndim == 1:
        a = a[:, None]
    if b.ndim == 1:
        b = b[:, None]
    if a.ndim != 2 or a.shape != b.shape or a.shape[0] != X.size:
        raise ValueError(
            f"a and b must have shape (n, K) with n = {X.size}, got {a.shape} and {b.shape}"
        )
    k = np.arange(1, a.shape[1] + 1, dtype=float)
    return U + np.sum((a**2 + b**2) / k**2, axis=1) / (4.0 * m * omega**2)  # eq. (47)


def select_peaks(
    peaks: list[tuple[float, float]], separation: float = 3.0
) -> tuple[tuple[float, float] | None, tuple[float, float] | None]:
    """Pick the fast and the slow peak from a list of spectral peaks (strongest first).

    Rule: the strongest peak, and the strongest other peak whose frequency differs from it by
    at least the factor ``separation`` (so a second harmonic, or a neighbouring lobe of the
    same component, is not taken for the other time scale). The higher of the two is the fast
    one. With no such partner the single strongest peak is returned as fast, slow is None.

    Parameters
    ----------
    peaks : list of (frequency [Hz], amplitude)
        As returned by :func:`dominant_frequencies`.
    separation : float
        Minimum frequency ratio, > 1.

    Returns
    -------
    fast, slow : (frequency, amplitude) or None
    """
    if not separation > 1.0:
        raise ValueError(f"separation must be > 1, got {separation}")
    if not peaks:
        return None, None
    f1 = peaks[0]
    for p in peaks[1:]:
        lo, hi = sorted((p[0], f1[0]))
        if lo > 0.0 and hi / lo >= separation:
            return (p, f1) if p[0] > f1[0] else (f1, p)
    return f1, None


def amplitude_spectrum(
    t: NDArray[np.float64], y: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """One-sided amplitude spectrum (frequency [Hz], amplitude) with the normalisation of
    ``dominant_frequencies``: mean and linear trend removed, Hann window, 4x zero padding,
    amplitude ``2 |X| / Σ w`` (a sinusoid's amplitude at its peak)."""
    dt = float(np.mean(np.diff(t)))
    tc = t - t.mean()
    yd = y - y.mean()
    yd = yd - tc * (np.dot(tc, yd) / np.dot(tc, tc))
    w = np.hanning(t.size)
    n_fft = 4 * (1 << int(math.ceil(math.log2(t.size))))
    amp = 2.0 * np.abs(np.fft.rfft(yd * w, n=n_fft)) / float(np.sum(w))
    return np.fft.rfftfreq(n_fft, dt).astype(np.float64, copy=False), amp
