"""Figures of the Kapitza analysis (:mod:`acrobot.analysis.kapitza`), data in, figure out.

- :func:`plot_effective_potential`: static potential ``U``, effective potential ``U_eff``
  (eq. 47) and the measured slow potential ``U_slow``, tangential and radial, with the
  predicted minimum and the simulated slow equilibrium marked.
- :func:`plot_fig2`: the paper's Fig. 2, θs against time with its slow part and the envelope
  points, and the θs spectrum with the fast and slow peaks marked.
- :func:`plot_pendulum_chart`: the classic Kapitza pendulum's stability chart with the
  thresholds of the three methods of :mod:`acrobot.analysis.kapitza.pendulum`.

Like :mod:`acrobot.viz.plots`: matplotlib only when called, new figures on an Agg canvas
outside pyplot, an optional ``ax``/``axes``, the figure returned.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from .plots import figure_of, new_figure, panel_axes

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from ..analysis.kapitza import DirectionResult, Fig2Data, KapitzaResult

__all__ = ["plot_effective_potential", "plot_fig2", "plot_pendulum_chart"]


def _relative(u: np.ndarray, j: int) -> np.ndarray:
    """``u - u[j]`` (or minus its first finite value when ``u[j]`` is NaN)."""
    ref = u[j] if np.isfinite(u[j]) else (u[np.isfinite(u)][0] if np.isfinite(u).any() else 0.0)
    return u - ref


def _draw_direction(ax: Axes, d: DirectionResult) -> None:
    scale = math.degrees(1.0) if d.unit == "rad" else 1.0
    xunit = "deg" if d.unit == "rad" else "m"
    ok = d.counts > 0
    X = d.X * scale
    j = int(np.argmin(np.abs(d.X - d.X_sim)))  # potentials shown relative to this bin
    ax.plot(X[ok], _relative(d.U, j)[ok], "-", color="0.5", label="U (gravity)")
    valid = np.isfinite(d.U_eff)
    ax.plot(X[valid], _relative(d.U_eff, j)[valid], "o-", color="C0", ms=3, label="U_eff (47)")
    sv = np.isfinite(d.U_slow)
    if sv.any():
        ax.plot(X[sv], _relative(d.U_slow, j)[sv], ":", color="C2", label="U_slow (measured)")
    if math.isfinite(d.X_min):
        k = int(np.nanargmin(np.where(valid, d.U_eff, np.nan)))
        ax.plot(
            [d.X_min * scale],
            [_relative(d.U_eff, j)[k]],
            "v",
            color="C3",
            ms=9,
            label=f"U_eff min {d.X_min * scale:.3g} {xunit}" + ("" if d.interior else " (edge)"),
        )
    ax.axvline(d.X_sim * scale, color="k", ls="--", lw=1, label=f"slow eq. {d.X_sim * scale:.3g}")
    label = "slow θs" if d.unit == "rad" else "slow rs"
    ax.set_xlabel(f"{label} [{xunit}]")
    ax.set_ylabel(f"{d.direction}: potential − value at slow eq. [J]")
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)


def plot_effective_potential(
    result: KapitzaResult, *, ax: Sequence[Axes] | None = None, title: str | None = None
) -> Figure:
    """Tangential and radial potentials of a :class:`~acrobot.analysis.kapitza.KapitzaResult`.

    Each panel shows, against the slow coordinate (θs in degrees, rs in metres) and relative to
    the bin of the simulated slow equilibrium: ``U`` (gravity), ``U_eff`` (eq. 47, valid bins),
    ``U_slow`` (potential of the measured slow force), the minimum of ``U_eff`` (triangle,
    "edge" when it is the first or last valid bin) and the simulated slow equilibrium (dashed).

    Parameters
    ----------
    result : KapitzaResult
    ax : (Axes, Axes), optional
        Tangential and radial axes; default a new figure with two panels.
    title : str, optional

    Returns
    -------
    Figure
    """
    if ax is None:
        fig = new_figure(figsize=(10, 4), layout="constrained")
        axes = fig.subplots(1, 2)
    else:
        axes = panel_axes(ax, 2, "direction (tangential, radial)")
        fig = figure_of(axes[0])
    _draw_direction(axes[0], result.tangential)
    _draw_direction(axes[1], result.radial)
    w = result.omega
    head = f"ω = {w:.4g} rad/s ({result.omega_source})" if math.isfinite(w) else "no fast ω"
    axes[0].set_title(f"tangential, {head}", fontsize=9)
    axes[1].set_title("radial", fontsize=9)
    if title:
        fig.suptitle(title, fontsize=10)
    return fig


def plot_fig2(
    data: Fig2Data, *, ax: Sequence[Axes] | None = None, title: str | None = None
) -> Figure:
    """The paper's Fig. 2: θs against time with its slow part, and the θs spectrum.

    Parameters
    ----------
    data : Fig2Data
        From :func:`~acrobot.analysis.kapitza.fig2.fig2_spectrum` or
        :func:`~acrobot.analysis.kapitza.fig2.spectrum_data`.
    ax : (Axes, Axes), optional
        Time and spectrum axes; default a new figure with two stacked panels.
    title : str, optional
        Figure title.

    Returns
    -------
    Figure
    """
    if ax is None:
        fig = new_figure(figsize=(9, 6), layout="constrained")
        ax_t, ax_f = fig.subplots(2, 1)
    else:
        ax_t, ax_f = panel_axes(ax, 2)
        fig = figure_of(ax_t)
    deg = math.degrees(1.0)
    ax_t.plot(data.t, data.theta_s * deg, lw=0.5, color="C0", label="θs")
    ax_t.plot(data.t, data.theta_s_slow * deg, lw=1.5, color="C1", label="slow part")
    env = data.envelope
    if len(env.t_peaks):
        idx = np.searchsorted(data.t, env.t_peaks).clip(0, data.t.size - 1)
        ax_t.plot(
            env.t_peaks,
            data.theta_s_slow[idx] * deg,
            "ks",
            ms=4,
            label=f"envelope, decay rate {env.decay_rate:.3g} 1/s",
        )
    ax_t.set_xlabel("t [s]")
    ax_t.set_ylabel("θs [deg]")
    ax_t.legend(fontsize=7)
    ax_t.grid(alpha=0.3)
    f, a = data.freq, data.amplitude * deg
    top = 4.0 * data.fast[0] if data.fast is not None else f[-1]
    keep = (f > 0) & (f <= min(top, f[-1]))
    ax_f.semilogy(f[keep], np.maximum(a[keep], 1e-12), lw=0.8, color="C0")
    for name, pk, c in (("fast", data.fast, "C3"), ("slow", data.slow, "C2")):
        if pk is not None:
            ax_f.plot(
                [pk[0]], [pk[1] * deg], "o", color=c, label=f"{name}: {pk[0]:.4g} Hz, "
                f"{pk[1] * deg:.3g}°"
            )  # fmt: skip
    ax_f.set_xlabel("frequency [Hz]")
    ax_f.set_ylabel("θs amplitude [deg]")
    ax_f.legend(fontsize=7)
    ax_f.grid(alpha=0.3, which="both")
    if title:
        fig.suptitle(title, fontsize=9)
    return fig


def plot_pendulum_chart(
    ratios: np.ndarray,
    omegas: np.ndarray,
    chart: np.ndarray,
    thresholds: Sequence[dict[str, float]],
    length: float,
    g: float,
    *,
    ax: Axes | None = None,
) -> Figure:
    """Stability chart of the classic Kapitza pendulum, the methods' thresholds on it.

    Parameters
    ----------
    ratios : ndarray, shape (n_r,)
        ``a / l`` of the chart.
    omegas : ndarray, shape (n_w,)
        ``ω`` of the chart [rad/s].
    chart : ndarray of bool, shape (n_r, n_w)
        Upright stable (:func:`~acrobot.analysis.kapitza.pendulum.stability_chart`), shaded.
    thresholds : sequence of dict
        One per ``a/l``: ``ratio`` and the threshold ``ω`` [rad/s] by ``floquet``,
        ``effective`` and ``simulate`` (NaN: not computed).
    length, g : float
        Rod length [m] and gravity [m/s²] of the textbook line ``a² ω² = 2 g l``.
    ax : Axes, optional
        Default a new 7.5 x 4.8 in figure.

    Returns
    -------
    Figure
    """
    if ax is None:
        fig = new_figure(figsize=(7.5, 4.8), layout="constrained")
        ax = fig.subplots()
    else:
        fig = figure_of(ax)
    ax.contourf(omegas, ratios, chart.astype(float), levels=[0.5, 1.5], colors=["#c7e9c0"])
    w_line = np.geomspace(omegas[0], omegas[-1], 200)
    ax.plot(
        w_line, np.sqrt(2 * g * length) / w_line / length, "k--", lw=1, label="textbook a²ω² = 2gl"
    )
    r = np.array([rec["ratio"] for rec in thresholds])
    for key, style, lab in (
        ("floquet", "C0-", "Floquet"),
        ("effective", "C1s", "effective (47)"),
        ("simulate", "C3^", "simulate"),
    ):
        w = np.array([rec[key] for rec in thresholds])
        ok = np.isfinite(w)
        ax.plot(w[ok], r[ok], style, ms=5, label=f"threshold: {lab}")
    ax.set_xscale("log")
    ax.set_xlabel("ω [rad/s]")
    ax.set_ylabel("a / l")
    ax.set_ylim(0, ratios[-1])
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7, title="shaded: Floquet-stable", title_fontsize=7)
    return fig
