r"""The effective potential (eq. 47) of one coordinate of any sampled run.

:func:`direction_potential` is the core of the Acrobot's Kapitza analysis
(:func:`~acrobot.analysis.kapitza.acrobot.kapitza_analysis`), usable on any system
``m ẍ = -dU/dx + F(x, t)`` sampled in time: split the coordinate and the force at the fast
period (eq. 33), take the Fourier coefficients of the fast force over sliding one-period
windows (eq. 30-31), bin the windows by the slow coordinate and form ``U_eff`` per bin (eq. 47,
:func:`~acrobot.analysis.kapitza.method.effective_potential`). The result is a
:class:`DirectionResult`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ...records import Record
from .method import effective_potential, fourier_coefficients, split_slow_fast

__all__ = ["DirectionResult", "direction_potential"]

_TWO_PI = 2.0 * math.pi


@dataclass(frozen=True, repr=False)
class DirectionResult(Record):
    """Kapitza analysis of one direction (tangential or radial), on bins of the slow coordinate.

    Attributes
    ----------
    direction : str
        ``"tangential"`` or ``"radial"``.
    unit : str
        Unit of ``X``: ``"rad"`` (slow θs) or ``"m"`` (slow rs).
    scale : float
        Metres of the Kapitza coordinate per unit of ``X``: ``r̄s`` (arc length ``s = r̄s X``)
        for tangential, 1 for radial.
    mass : float
        Mass of the Kapitza model ``ms`` [kg].
    edges : ndarray, shape (n_bins + 1,)
        Bin edges in ``X``.
    X : ndarray, shape (n_bins,)
        Mean slow coordinate of the windows in each bin (the bin centre if empty).
    counts : ndarray of int, shape (n_bins,)
        Windows in each bin. Bins with fewer than ``min_count`` windows are NaN below.
    a, b : ndarray, shape (n_bins, K)
        Bin means of the Fourier coefficients of the fast force (eq. 30-31) [N].
    power : ndarray, shape (n_bins, K)
        Bin means of ``a_k² + b_k²`` [N²]; this phase-independent power is what eq. (47) uses
        (the fast phase drifts against absolute time, so averaging ``a_k`` themselves would
        cancel them).
    mean_force : ndarray, shape (n_bins,)
        Bin mean of the slow (one-period mean) force [N]. Radial: the slow part of ``F_r``.
        Tangential: the slow part of the torque about the base ``rs F_t``, divided by
        ``r̄s``: the slow torque balance ``d L̄s/dt = slow(rs F_t) + slow(ms g rs s(θs))`` is
        exact, whereas the slow part of ``F_t`` itself is offset by the correlation of the
        fast parts of ``rs`` and ``F_t`` (about -7 N in the Fig. 2 case).
    U : ndarray, shape (n_bins,)
        Static potential (gravity) [J].
    U_pond : ndarray, shape (n_bins,)
        Ponderomotive term ``(1/(4 m ω²)) Σ_k power_k / k²`` of eq. (47) [J].
    U_eff : ndarray, shape (n_bins,)
        ``U + U_pond`` (eq. 47) [J].
    U_slow : ndarray, shape (n_bins,)
        Potential of the measured slow force plus gravity, ``U - scale ∫ mean_force dX`` [J]
        (zero at the first valid bin). A diagnostic, not eq. (47): the measured slow force
        along the trajectory already contains the averaged fast effects, so its minimum is
        where the slow motion is held, by whatever mechanism. Only bins the slow motion
        dwells in are meaningful: in a bin it crosses once (a transient), the mean force is
        mostly the slow inertia and damping, not a force derived from a potential.
    X_min : float
        Predicted equilibrium: ``X`` of the lowest valid bin of ``U_eff`` (NaN if none).
    interior : bool
        The minimum is not at the first or last valid bin (a true minimum, not the edge of the
        range the slow motion visited).
    X_min_slow : float
        ``X`` of the lowest valid bin of ``U_slow``.
    X_sim : float
        Simulated slow equilibrium: mean slow coordinate over the tail of the run.
    stiffness : dict of str to float
        Local stiffnesses at ``X_sim`` along the Kapitza coordinate [N/m], from least-squares
        fits within the fit range: ``"static"`` (``d²U/dx²`` at ``X_sim``, exact),
        ``"ponderomotive"`` (2 × the quadratic coefficient of ``U_pond`` fitted over the valid
        bins, weights √count) and ``"effective"`` (their sum, the curvature of ``U_eff``).
        Positive is restoring. NaN with fewer than 3 valid bins in range.
    """

    direction: str
    unit: str
    scale: float
    mass: float
    edges: NDArray[np.float64]
    X: NDArray[np.float64]
    counts: NDArray[np.int64]
    a: NDArray[np.float64]
    b: NDArray[np.float64]
    power: NDArray[np.float64]
    mean_force: NDArray[np.float64]
    U: NDArray[np.float64]
    U_pond: NDArray[np.float64]
    U_eff: NDArray[np.float64]
    U_slow: NDArray[np.float64]
    X_min: float
    interior: bool
    X_min_slow: float
    X_sim: float
    stiffness: dict[str, float] = field(default_factory=dict)


def _bin_direction(
    *,
    direction: str,
    unit: str,
    scale: float,
    mass: float,
    omega: float,
    x_win: NDArray[np.float64],
    a: NDArray[np.float64],
    b: NDArray[np.float64],
    mean_force: NDArray[np.float64],
    static: Any,
    static_d2: float,
    bins: int | ArrayLike,
    min_count: int,
    x_sim: float,
    fit_range: float,
    n_harmonics: int,
) -> DirectionResult:
    """Bin the windows by their slow coordinate and build U, U_eff, U_slow (eq. 47)."""
    if np.ndim(bins) == 0:
        n_bins = int(bins)  # type: ignore[arg-type]
        if n_bins < 1:
            raise ValueError(f"bins must be a positive integer or an array of edges, got {bins!r}")
        if x_win.size:
            lo, hi = float(np.min(x_win)), float(np.max(x_win))
        else:
            lo, hi = x_sim - 1.0, x_sim + 1.0
        if hi <= lo:
            half = 1e-3 * max(abs(lo), 1.0)
            lo, hi = lo - half, hi + half
        edges = np.linspace(lo, hi, n_bins + 1)
    else:
        edges = np.asarray(bins, dtype=float)
        if edges.ndim != 1 or edges.size < 2 or np.any(np.diff(edges) <= 0):
            raise ValueError("bin edges must be a strictly increasing 1-D array of >= 2 values")
    n_bins = edges.size - 1
    idx = np.clip(np.searchsorted(edges, x_win, side="right") - 1, 0, n_bins - 1)
    inside = (x_win >= edges[0]) & (x_win <= edges[-1])
    idx, xw, aw, bw = idx[inside], x_win[inside], a[inside], b[inside]
    fw = mean_force[inside]
    counts = np.bincount(idx, minlength=n_bins).astype(np.int64)
    valid = counts >= max(int(min_count), 1)
    k = n_harmonics
    centres = 0.5 * (edges[:-1] + edges[1:])
    X = centres.copy()
    A = np.full((n_bins, k), np.nan)
    B = np.full((n_bins, k), np.nan)
    Pw = np.full((n_bins, k), np.nan)
    F = np.full(n_bins, np.nan)
    for j in np.flatnonzero(counts > 0):
        sel = idx == j
        X[j] = float(np.mean(xw[sel]))
        if valid[j]:
            A[j] = aw[sel].mean(axis=0)
            B[j] = bw[sel].mean(axis=0)
            Pw[j] = (aw[sel] ** 2 + bw[sel] ** 2).mean(axis=0)
            F[j] = float(np.mean(fw[sel]))
    U = np.asarray(static(X), dtype=float)
    U_eff = np.full(n_bins, np.nan)
    U_pond = np.full(n_bins, np.nan)
    if valid.any():
        U_eff[valid] = effective_potential(
            X[valid], U[valid], np.sqrt(Pw[valid]), np.zeros_like(Pw[valid]), mass, omega
        )  # (47)
        U_pond[valid] = U_eff[valid] - U[valid]
    # potential of the measured slow force plus gravity: U_slow = U - scale ∫ F dX
    U_slow = np.full(n_bins, np.nan)
    vi = np.flatnonzero(valid)
    if vi.size:
        xs = X[vi]
        work = np.concatenate([[0.0], np.cumsum(0.5 * (F[vi][1:] + F[vi][:-1]) * np.diff(xs))])
        U_slow[vi] = U[vi] - U[vi[0]] - scale * work

    def argmin_valid(u: NDArray[np.float64]) -> tuple[float, bool]:
        if vi.size == 0:
            return math.nan, False
        j = int(vi[np.argmin(u[vi])])
        return float(X[j]), bool(vi.size >= 3 and j not in (vi[0], vi[-1]))

    x_min, interior = argmin_valid(U_eff)
    x_min_slow, _ = argmin_valid(U_slow)
    stiff = {"static": float(static_d2), "ponderomotive": math.nan}
    near = vi[np.abs(X[vi] - x_sim) <= fit_range] if vi.size else vi
    if near.size >= 3:
        s = scale * (X[near] - x_sim)
        c2 = np.polyfit(s, U_pond[near], 2, w=np.sqrt(counts[near]))[0]
        stiff["ponderomotive"] = float(2.0 * c2)
    stiff["effective"] = stiff["static"] + stiff["ponderomotive"]
    return DirectionResult(
        direction=direction,
        unit=unit,
        scale=float(scale),
        mass=float(mass),
        edges=edges,
        X=X,
        counts=counts,
        a=A,
        b=B,
        power=Pw,
        mean_force=F,
        U=U,
        U_pond=U_pond,
        U_eff=U_eff,
        U_slow=U_slow,
        X_min=x_min,
        interior=interior,
        X_min_slow=x_min_slow,
        X_sim=float(x_sim),
        stiffness=stiff,
    )


def direction_potential(
    t: ArrayLike,
    coordinate: ArrayLike,
    force: ArrayLike,
    omega: float,
    *,
    mass: float,
    static: Any,
    scale: float = 1.0,
    static_d2: float = math.nan,
    slow_force: ArrayLike | None = None,
    t_start: float | None = None,
    n_harmonics: int = 5,
    bins: int | ArrayLike = 16,
    step_fraction: float = 0.25,
    min_count: int = 2,
    x_sim: float | None = None,
    tail: float = 0.25,
    fit_range: float = math.inf,
    direction: str = "",
    unit: str = "",
) -> DirectionResult:
    """Effective potential (eq. 47) of one coordinate of any sampled run.

    The core of :func:`kapitza_analysis`, usable on any system ``m ẍ = -dU/dx + F(x, t)``:
    the coordinate and the force are split at the fast period ``2π/ω`` (one-period moving
    average, eq. 33), the Fourier coefficients of the fast force (eq. 30-31) are taken over
    sliding one-period windows inside ``[t_start, t[-1]]``, each window is assigned the slow
    coordinate at its centre, the windows are binned and ``U_eff = U + (1/(4 m ω²))
    Σ_k (a_k² + b_k²)/k²`` is formed per bin (:class:`DirectionResult`).

    Parameters
    ----------
    t : array_like, shape (n,)
        Sample times [s], strictly increasing.
    coordinate : array_like, shape (n,)
        The coordinate ``X`` (its slow part is binned) in the unit of ``unit``.
    force : array_like, shape (n,)
        Force along the Kapitza coordinate ``scale × X`` [N], gravity (``U``) excluded.
    omega : float
        Fast angular frequency [rad/s]; NaN: no windows (all bins empty).
    mass : float
        Mass conjugate to ``scale × X`` [kg].
    static : callable
        ``U(X)`` [J] on an array of ``X``.
    scale : float
        Metres per unit of ``X``.
    static_d2 : float
        ``d²U/dx²`` at the simulated equilibrium along ``scale × X`` [N/m] (reported only).
    slow_force : array_like, shape (n,), optional
        The slow force to bin as ``mean_force``; default the slow part of ``force``.
    t_start : float, optional
        Start of the analysed span [s]; default ``t[0]``.
    n_harmonics, bins, step_fraction, min_count
        As in :func:`kapitza_analysis`.
    x_sim : float, optional
        Simulated slow equilibrium; default the mean slow coordinate over the last ``tail``.
    tail : float
        Fraction of the record for the default ``x_sim``.
    fit_range : float
        Half-width (in ``X``) of the stiffness fit around ``x_sim``.
    direction, unit : str
        Labels.

    Returns
    -------
    DirectionResult
    """
    t = np.asarray(t, dtype=float)
    xc = np.asarray(coordinate, dtype=float)
    f = np.asarray(force, dtype=float)
    if not (t.ndim == 1 and xc.shape == t.shape and f.shape == t.shape):
        raise ValueError("t, coordinate and force must be 1-D of the same length")
    t0 = float(t[0]) if t_start is None else float(t_start)
    span = t >= t0 - 1e-9 * max(abs(t0), 1.0)
    ts = t[span]
    usable = bool(math.isfinite(omega) and ts.size >= 4 and ts[-1] - ts[0] >= _TWO_PI / omega)
    if usable:
        period = _TWO_PI / omega
        x_slow = split_slow_fast(t, xc, omega)[0]  # (33)
        f_slow, f_fast = split_slow_fast(t, f, omega)  # (33)
        fc = fourier_coefficients(
            ts, f_fast[span], omega, n_harmonics, window=period, step=step_fraction * period
        )  # (30)-(31)
        centres, a, b = np.asarray(fc.t_centre), np.asarray(fc.a), np.asarray(fc.b)
    else:
        x_slow, f_slow = xc.copy(), f.copy()
        centres = np.empty(0)
        a = b = np.empty((0, n_harmonics))
    fs = f_slow if slow_force is None else np.asarray(slow_force, dtype=float)
    if x_sim is None:
        x_sim = float(np.mean(x_slow[t >= t[-1] - tail * (t[-1] - t[0]) - 1e-12]))
    return _bin_direction(
        direction=direction,
        unit=unit,
        scale=scale,
        mass=mass,
        omega=omega if usable else 1.0,  # any positive value: there are no windows then
        x_win=np.interp(centres, t, x_slow),
        a=a,
        b=b,
        mean_force=np.interp(centres, t, fs),
        static=static,
        static_d2=static_d2,
        bins=bins,
        min_count=min_count,
        x_sim=float(x_sim),
        fit_range=fit_range,
        n_harmonics=n_harmonics,
    )
