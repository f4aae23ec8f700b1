r"""The generalized Kapitza method (paper sec. III, eq. 29-47) applied to simulated Acrobot runs.

The paper's last paragraphs of sec. III: "determine the torque about the base link ... for the
input defined in (26) and divide by the instantaneous length of the CoM, rs, to yield an
equivalent tangential and radial force at the CoM. Then ... apply the generalized Kapitza
method ... in both directions to yield tangential and radial effective potential functions",
the Fourier coefficients being taken "using the discrete Fourier series of the results of
numerical solution". This module makes each step explicit:

1. :func:`com_forces`: the equivalent tangential and radial forces at the CoM, ``F_t, F_r``.
2. :func:`kapitza_analysis`: the fast frequency ``ω`` (spectrum of θs, or θa's rotation rate
   for a helicopter run), the slow/fast split, the Fourier coefficients ``a_k, b_k`` of the
   fast part of each force over sliding one-period windows (eq. 29-31), binned by the slow
   coordinate, the effective potential (eq. 47) and its minimum against the slow equilibrium
   actually simulated.
3. :func:`kapitza_prediction_vs_convergence`: that prediction against convergence over a grid
   of initial states (confusion matrix).
4. :func:`fig2_spectrum`: the data of the paper's Fig. 2 (gains 200, 100, 0, 100 from
   θp = 28°, θa = 0): θs, its two dominant frequencies, the decay of the slow envelope.

Conventions are those of :mod:`acrobot.conventions` and :mod:`acrobot.com`: θs from the upward
vertical, counter-clockwise positive, CoM at ``rs (-sin θs, cos θs)``. Polar unit vectors
``e_r = (-sin θs, cos θs)`` (outward) and ``e_θ = (-cos θs, -sin θs)`` (direction of
increasing θs). Gravity ``(0, -ms g)`` has components ``-ms g cos θs`` along ``e_r`` and
``+ms g sin θs`` along ``e_θ``: its torque about the base on the CoM point is
``x Fy - y Fx = (-rs sin θs)(-ms g) = +ms g rs sin θs``, pushing the CoM away from upright.

The Kapitza model used in each direction (eq. 32), ``m ẍ = -dU/dx + F(x, t)``:

- **tangential**: coordinate the arc length ``s = r̄s X`` [m] with ``X`` the slow θs [rad] and
  ``r̄s`` the mean slow CoM radius of the analysed span, mass ``m = ms``, static potential
  ``U(X) = ms g r̄s cos X`` [J] (gravity: ``-dU/ds = ms g sin X``), force ``F = F_t``. The
  same ``U_eff`` follows from the angle form ``Is θ̈ = -dU/dθ + τ`` with ``Is = ms r̄s²`` and
  ``τ = r̄s F_t`` (the ``r̄s²`` cancel in eq. 47).
- **radial**: coordinate ``r`` [m] (``X`` the slow rs), mass ``m = ms``, static potential
  ``U(r) = ms g cos(θ̄s) r`` [J] (gravity only, ``θ̄s`` the mean slow θs), force ``F = F_r``.

``U`` is gravity alone in both directions, as in the paper's eq. (32) ("a time-independent
potential field U(x)"), whose force series (29) has no constant term: the paper treats the
whole control force as the periodic forcing. In a real run the control force also has a slow
part (the PD terms acting on the slow motion); it is *not* in eq. (47). It is kept here as the
bin-averaged slow force ``mean_force`` and its potential ``U_slow`` (see
:class:`DirectionResult`), so that one can see which of the two, the fast forcing or the slow
control force, holds the Acrobot up. Terms neglected by the constant-mass model: the
tangential Coriolis force ``-2 ms ṙs θ̇s`` and the centrifugal force ``ms rs θ̇s²`` (they
are neither in ``U`` nor in ``F``), and the variation of ``rs`` in ``s = rs X``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._jit import jit
from ..com import _com, _sip
from ..controllers.base import Saturated
from ..controllers.com_sip import VARIANTS, ComSip, _comsip
from ..criteria import ConvergenceCriterion
from ..dynamics import _accel
from ..params import AcrobotParams
from ..simulate import SimulationError, Trajectory
from .kapitza_core import (
    dominant_frequencies,
    effective_potential,
    fourier_coefficients,
    split_slow_fast,
)

__all__ = [
    "FORCE_KINDS",
    "FIG2_GAINS",
    "FIG2_X0_DEG",
    "DirectionResult",
    "KapitzaResult",
    "Fig2Data",
    "com_forces",
    "kapitza_analysis",
    "direction_potential",
    "kapitza_prediction_vs_convergence",
    "envelope_decay",
    "fig2_spectrum",
    "spectrum_data",
    "simulate_recorded",
    "select_peaks",
]

#: Readings of the equivalent CoM forces accepted by :func:`com_forces`.
FORCE_KINDS: tuple[str, ...] = ("realised", "commanded")
#: The paper's Fig. 2 gains (Kpθ, Kdθ, Kpr, Kdr), end of sec. II.
FIG2_GAINS: tuple[float, float, float, float] = (200.0, 100.0, 0.0, 100.0)
#: The paper's Fig. 2 initial state (θp, θa, θ̇p, θ̇a) [deg, deg/s].
FIG2_X0_DEG: tuple[float, float, float, float] = (28.0, 0.0, 0.0, 0.0)

_LP, _LA, _LCP, _LCA, _MP, _MA, _IP, _IA, _G = range(9)
_TWO_PI = 2.0 * math.pi
# Candidate spectral peaks examined when picking the fast and slow frequencies.
_N_PEAKS = 8
# "Minimum at upright" bound: the angle bound of the default ConvergenceCriterion [rad].
_DEFAULT_TOLERANCE = math.radians(2.0)


# ============================================================================ CoM forces
@jit
def _realised_forces(p, t, x, u, push):
    """F_t, F_r [N] at each sample: the base reaction (plus any push) on the CoM point."""
    n = x.shape[0]
    ft = np.empty(n)
    fr = np.empty(n)
    ms = p[_MP] + p[_MA]
    g = p[_G]
    for k in range(n):
        thp, tha, dthp, dtha = x[k, 0], x[k, 1], x[k, 2], x[k, 3]
        fx, fy = 0.0, 0.0
        if push[2] <= t[k] < push[3]:
            fx, fy = push[0], push[1]
        ddp, dda = _accel(p, thp, tha, dthp, dtha, u[k], fx, fy)  # (1)-(3)
        ths, rs, dths, drs, a_c, p_c, o_c, xc, yc, jxp, jxa, jyp, jya = _sip(
            p, thp, tha, dthp, dtha
        )  # (10)-(17)
        hx, hy = _com(p, thp, tha, dthp, dtha)[6:8]  # (12): J̇ q̇
        ddths = a_c * dda + p_c * ddp + o_c  # (17)
        dxc = jxp * dthp + jxa * dtha  # (11)
        dyc = jyp * dthp + jya * dtha  # (11)
        ddxc = jxp * ddp + jxa * dda + hx  # (12)
        ddyc = jyp * ddp + jya * dda + hy  # (12)
        ddrs = (dxc * dxc + dyc * dyc + xc * ddxc + yc * ddyc) / rs - drs * drs / rs
        # torque about the base beyond gravity, divided by rs: d/dt(ms rs² θ̇s)/rs - ms g s(θs)
        ft[k] = ms * (rs * ddths + 2.0 * drs * dths) - ms * g * math.sin(ths)
        fr[k] = ms * (ddrs - rs * dths * dths) + ms * g * math.cos(ths)
    return ft, fr


@jit
def _commanded_forces(p, kpt, kdt, kpr, kdr, variant, th_des, r_des, x):
    """F_t = (E + Ts)/rs and F_r = Rs + G [N] of the controller's own terms."""
    n = x.shape[0]
    ft = np.empty(n)
    fr = np.empty(n)
    for k in range(n):
        thp, tha, dthp, dtha = x[k, 0], x[k, 1], x[k, 2], x[k, 3]
        ts, rs_f, e, gg = _comsip(
            p, kpt, kdt, kpr, kdr, variant, th_des, r_des, thp, tha, dthp, dtha
        )[3:7]  # (27): Ts, (28): Rs, (25): E, (22): G, per variant
        rs = _sip(p, thp, tha, dthp, dtha)[1]  # (10)-(11)
        ft[k] = (e + ts) / rs  # (18): Is θ̈s,des / rs
        fr[k] = rs_f + gg  # (21)-(22): magnitude of the virtual radial force
    return ft, fr


def _unwrap_comsip(controller: Any) -> ComSip:
    inner = controller
    while isinstance(inner, Saturated):
        inner = inner.inner
    if not isinstance(inner, ComSip):
        raise ValueError(
            f"kind='commanded' needs the ComSip controller of the run, got {controller!r}"
        )
    return inner


def com_forces(
    traj: Trajectory, controller: Any = None, kind: str = "realised"
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    r"""Equivalent tangential and radial forces at the CoM, ``(F_t, F_r)`` [N], shape (n,).

    Two readings of the paper's "torque about the base link ... for the input defined in (26)
    ... divided by the instantaneous length of the CoM, rs":

    ``"realised"``
        The force the rest of the world exerts on the CoM point beyond gravity, i.e. what
        produces the CoM's actual polar motion. With ``Ls = ms rs² θ̇s`` the angular momentum
        of the CoM point about the base,

        ``τ_base = dLs/dt - ms g rs s(θs)``,  ``F_t = τ_base / rs = ms (rs θ̈s + 2 ṙs θ̇s) -
        ms g s(θs)``,  ``F_r = ms (r̈s - rs θ̇s²) + ms g c(θs)``.

        The accelerations come from the dynamics, not from finite differences: ``q̈`` from the
        forward dynamics with the trajectory's own torque ``u[k]`` (the torque applied from
        ``t[k]``, so these are the right-hand limits under the zero-order hold), θ̈s from
        eq. (17) and r̈s from eq. (12), ``r̈s = (|ẋc|² + xc ẍc + yc ÿc)/rs - ṙs²/rs``.
        By Newton (``ms a_c = F_base + ms g + F_push``) these are the base reaction (plus the
        tip push, if the run has one) projected on ``e_θ`` and ``e_r``. As ``τp = 0``, the
        total angular momentum about the base changes only by the gravity torque, so
        ``τ_base = -dH_rel/dt``: the tangential force at the CoM is the rate at which the
        links' angular momentum *about the CoM* is given up (the spinning active link acting
        as a reaction wheel).
    ``"commanded"``
        The controller's own virtual forces: ``F_t = (E + Ts) / rs = Is θ̈s,des / rs`` (eq. 18)
        and ``F_r = Rs + G`` (the magnitude of the radial virtual force of eq. 21-22), with
        ``Ts, Rs`` from eq. (27)-(28) and ``E, G`` of the controller's variant (docs/reading.md),
        evaluated on the controller's model ``controller.params``. Needs ``controller``, the
        :class:`~acrobot.controllers.ComSip` of the run (or a ``Saturated`` around it).

    Parameters
    ----------
    traj : Trajectory
        The run, ``n`` samples.
    controller : ComSip, optional
        Only for ``kind="commanded"``.
    kind : {"realised", "commanded"}

    Returns
    -------
    F_t, F_r : ndarray, shape (n,)
        Tangential force along ``e_θ`` (direction of increasing θs) and radial force along
        ``e_r`` (outward) [N].
    """
    if kind not in FORCE_KINDS:
        raise ValueError(f"unknown force kind {kind!r} (choose from {', '.join(FORCE_KINDS)})")
    x = np.ascontiguousarray(traj.x, dtype=float)
    if x.ndim != 2 or x.shape[1] != 4 or x.shape[0] < 1:
        raise ValueError(f"trajectory states must have shape (n, 4), got {x.shape}")
    if not np.all(np.isfinite(x)):
        raise ValueError("trajectory states must be finite (a diverged run?)")
    if kind == "realised":
        u = np.ascontiguousarray(traj.u, dtype=float)
        t = np.ascontiguousarray(traj.t, dtype=float)
        if u.shape != (x.shape[0],) or t.shape != (x.shape[0],):
            raise ValueError("trajectory t, x and u must have the same number of samples")
        push = traj.push
        pa = (
            np.array([0.0, 0.0, math.inf, math.inf])
            if push is None
            else np.array([push.fx, push.fy, push.t_start, push.t_end])
        )
        return _realised_forces(traj.params.as_array(), t, x, u, pa)
    if controller is None:
        raise ValueError("kind='commanded' needs the controller of the run")
    c = _unwrap_comsip(controller)
    return _commanded_forces(
        c.params.as_array(), *c.gains, VARIANTS[c.variant], c.theta_des, c.r_des, x
    )


# ============================================================================ analysis
@dataclass(frozen=True)
class DirectionResult:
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


@dataclass(frozen=True)
class KapitzaResult:
    """Outcome of :func:`kapitza_analysis`.

    Attributes
    ----------
    t : ndarray, shape (n,)
        Sample times [s].
    theta_s, theta_s_slow : ndarray, shape (n,)
        CoM angle (unwrapped) and its slow part [rad].
    r_s, r_s_slow : ndarray, shape (n,)
        CoM radius and its slow part [m].
    F_t, F_r : ndarray, shape (n,)
        Equivalent CoM forces of :func:`com_forces` [N].
    kind : str
        Force reading, ``"realised"`` or ``"commanded"``.
    t_start : float
        Start of the analysed span (``t[0] + transient``) [s].
    omega : float
        Fast angular frequency used [rad/s] (NaN if none was found).
    omega_source : str
        ``"given"``, ``"theta_s spectrum"`` or ``"theta_a rotation"``.
    fast_frequency, fast_amplitude : float
        Fast peak of the θs spectrum [Hz], [rad] (NaN if none).
    slow_frequency, slow_amplitude : float
        Slow peak of the θs spectrum [Hz], [rad] (NaN if none).
    peaks : list of (float, float)
        The θs spectral peaks examined, (frequency [Hz], amplitude [rad]), strongest first.
    helicopter : bool
        θa swept more than 2π over the analysed span.
    theta_a_rate : float
        Mean rotation rate of θa over the last half of the analysed span [Hz] (signed).
    omega0 : float
        Gravity rate of the SIP ``sqrt(g / r̄s)`` [rad/s].
    fast_prominence : float
        Fast peak amplitude over the median θs spectrum in ``[f/2, 2f]`` (NaN if no peak).
    fast_forcing : bool
        A clear fast forcing exists (the rule of :func:`kapitza_analysis`).
    window, step : float
        Fourier window (one fast period) and hop [s] (NaN if no ``ω``).
    n_harmonics : int
    tangential, radial : DirectionResult
    predicted_stable : bool
        The rule of :func:`kapitza_analysis`.
    tolerance : float
        ``|X_min|`` bound of that rule [rad].
    """

    t: NDArray[np.float64]
    theta_s: NDArray[np.float64]
    theta_s_slow: NDArray[np.float64]
    r_s: NDArray[np.float64]
    r_s_slow: NDArray[np.float64]
    F_t: NDArray[np.float64]
    F_r: NDArray[np.float64]
    kind: str
    t_start: float
    omega: float
    omega_source: str
    fast_frequency: float
    fast_amplitude: float
    slow_frequency: float
    slow_amplitude: float
    peaks: list[tuple[float, float]]
    helicopter: bool
    theta_a_rate: float
    omega0: float
    fast_prominence: float
    fast_forcing: bool
    window: float
    step: float
    n_harmonics: int
    tangential: DirectionResult
    radial: DirectionResult
    predicted_stable: bool
    tolerance: float

    def summary(self) -> dict[str, float | bool | str]:
        """The headline numbers, flat (angles in degrees, frequencies in Hz)."""
        tg, rd = self.tangential, self.radial
        return {
            "omega_rad_s": self.omega,
            "omega_source": self.omega_source,
            "fast_hz": self.fast_frequency,
            "fast_amp_deg": math.degrees(self.fast_amplitude),
            "slow_hz": self.slow_frequency,
            "slow_amp_deg": math.degrees(self.slow_amplitude),
            "fast_forcing": self.fast_forcing,
            "tangential_min_deg": math.degrees(tg.X_min),
            "tangential_interior": tg.interior,
            "tangential_slow_min_deg": math.degrees(tg.X_min_slow),
            "tangential_sim_deg": math.degrees(tg.X_sim),
            "radial_min_m": rd.X_min,
            "radial_interior": rd.interior,
            "radial_slow_min_m": rd.X_min_slow,
            "radial_sim_m": rd.X_sim,
            "predicted_stable": self.predicted_stable,
        }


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
        As returned by :func:`~acrobot.analysis.kapitza_core.dominant_frequencies`.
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
            raise ValueError(f"bins must be a positive integer or an array of edges, got {bins}")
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


def kapitza_analysis(
    traj: Trajectory,
    n_harmonics: int = 5,
    omega: float | None = None,
    *,
    kind: str = "realised",
    controller: Any = None,
    transient: float = 0.0,
    bins: int | ArrayLike = 16,
    tail: float = 0.25,
    step_fraction: float = 0.25,
    separation: float = 3.0,
    fast_ratio: float = 3.0,
    min_amplitude: float = 1e-3,
    min_prominence: float = 5.0,
    min_count: int = 2,
    tolerance: float = _DEFAULT_TOLERANCE,
    fit_range: float = math.radians(10.0),
    fit_range_r: float = 0.1,
) -> KapitzaResult:
    r"""Tangential and radial effective potentials (eq. 29-47) of a simulated run.

    Steps:

    1. Forces ``F_t, F_r`` by :func:`com_forces` (``kind``, ``controller``).
    2. Fast angular frequency ``ω``: given, or by this rule. If the run helicopters (θa, unwrapped,
       sweeps more than 2π over the analysed span) ``ω`` is θa's mean rotation rate over the
       last half of the span (the fan's period is the forcing period); otherwise ``ω = 2π f``
       with ``f`` the fast peak of the θs spectrum (``dominant_frequencies`` on the unwrapped
       θs, :func:`select_peaks`: the higher of the two dominant peaks at least ``separation``
       apart in frequency). The θs peaks are reported in both cases.
    3. Split (eq. 33): slow part = moving average over exactly one fast period
       (:func:`~acrobot.analysis.kapitza_core.split_slow_fast`); fast part = the rest.
       Applied to θs, rs, ``F_t`` and ``F_r``.
    4. Fourier coefficients ``a_k, b_k`` (eq. 30-31) of the fast force over sliding windows of
       one fast period, hop ``step_fraction`` periods, inside the analysed span. Each window's
       slow coordinate is the slow θs (tangential) or slow rs (radial) at its centre (= the
       window mean). The windows are binned by it (``bins``: a count of equal bins over the
       visited range, or edges) and averaged (:class:`DirectionResult`).
    5. ``U_eff = U + (1/(4 ms ω²)) Σ_k (a_k² + b_k²)/k²`` (eq. 47, via
       :func:`~acrobot.analysis.kapitza_core.effective_potential`) with the coordinates and
       ``U`` of the module docstring; its lowest bin is the predicted equilibrium, compared
       with the simulated slow equilibrium (mean slow coordinate over the last ``tail``
       fraction of the run).

    Prediction rule (``predicted_stable``): there is a clear fast forcing (``ω >= fast_ratio
    ω0``, ``ω0 = sqrt(g / r̄s)``, and a fast θs line of amplitude at least ``min_amplitude``
    and prominence at least ``min_prominence``; for a helicopter run the θa rotation counts
    as the forcing), and the tangential ``U_eff`` has an
    interior minimum with ``|X_min| < tolerance``. Without fast forcing ``U_eff = U`` (the
    inverted pendulum's gravity potential, a maximum at upright), so the prediction is
    "unstable", always.

    Parameters
    ----------
    traj : Trajectory
        Uniformly sampled run (``dominant_frequencies`` needs uniform samples).
    n_harmonics : int
        Harmonics ``K`` kept, >= 1.
    omega : float, optional
        Fast angular frequency [rad/s]; default the rule of step 2.
    kind : {"realised", "commanded"}
        Force reading, :func:`com_forces`.
    controller : ComSip, optional
        Needed for ``kind="commanded"``.
    transient : float
        Seconds skipped at the start (spectrum, windows, means) [s], >= 0.
    bins : int or array_like
        Number of bins or bin edges (in rad for tangential; the radial direction uses the same
        count, or 16 when edges are given).
    tail : float
        Fraction of the run (at its end) over which the simulated slow equilibrium is taken.
    step_fraction : float
        Window hop as a fraction of the fast period, in (0, 1].
    separation, fast_ratio : float
        See steps 2 and the rule.
    min_amplitude : float
        Smallest fast θs amplitude [rad] that counts as a fast forcing (default 1e-3 rad).
    min_prominence : float
        Smallest ratio of the fast peak's amplitude to the median of the θs amplitude spectrum
        over ``[f/2, 2f]``: a clear line, not one lobe of a broad-band (bursty) spectrum.
    min_count : int
        Bins with fewer windows are left out (NaN).
    tolerance : float
        ``|X_min|`` bound for "minimum at upright" [rad]; default 2°, the angle bound of
        :class:`~acrobot.criteria.ConvergenceCriterion`.
    fit_range, fit_range_r : float
        Half-widths around the simulated equilibrium of the stiffness fits [rad], [m].

    Returns
    -------
    KapitzaResult

    Raises
    ------
    ValueError
        Bad arguments, non-finite or too short a trajectory, or a window longer than the span.
    """
    if int(n_harmonics) != n_harmonics or n_harmonics < 1:
        raise ValueError(f"n_harmonics must be a positive integer, got {n_harmonics!r}")
    n_harmonics = int(n_harmonics)
    if not (math.isfinite(transient) and transient >= 0):
        raise ValueError(f"transient must be finite and >= 0, got {transient}")
    if not 0.0 < tail <= 1.0:
        raise ValueError(f"tail must be in (0, 1], got {tail}")
    if not 0.0 < step_fraction <= 1.0:
        raise ValueError(f"step_fraction must be in (0, 1], got {step_fraction}")
    t = np.asarray(traj.t, dtype=float)
    x = np.asarray(traj.x, dtype=float)
    if t.ndim != 1 or t.size < 8:
        raise ValueError(f"the trajectory needs at least 8 samples, got {t.size}")
    F_t, F_r = com_forces(traj, controller, kind)  # validates x
    params = traj.params
    sip = traj.sip
    theta_s = np.unwrap(sip[:, 0])
    r_s = sip[:, 1]
    t_start = float(t[0] + transient)
    span = t >= t_start - 1e-9 * max(abs(t_start), 1.0)
    if span.sum() < 8 or t[-1] - t_start <= 0:
        raise ValueError(f"transient {transient} s leaves too little of the run")
    ts, ths_a = t[span], theta_s[span]
    r_bar = float(np.mean(r_s[span]))
    omega0 = math.sqrt(params.g / r_bar)

    # -- step 2: frequencies
    peaks = dominant_frequencies(ts, ths_a, n=_N_PEAKS)
    fast, slow = select_peaks(peaks, separation)
    tha = x[span, 1]
    helicopter = bool(np.ptp(tha) > _TWO_PI)
    half = ts >= ts[0] + 0.5 * (ts[-1] - ts[0])
    th_half, t_half = tha[half], ts[half]
    theta_a_rate = (
        float((th_half[-1] - th_half[0]) / (t_half[-1] - t_half[0]) / _TWO_PI)
        if t_half.size > 1 and t_half[-1] > t_half[0]
        else 0.0
    )
    if omega is not None:
        w = float(omega)
        if not (math.isfinite(w) and w > 0):
            raise ValueError(f"omega must be positive, got {omega}")
        source = "given"
    elif helicopter and theta_a_rate != 0.0:
        w, source = _TWO_PI * abs(theta_a_rate), "theta_a rotation"
    elif fast is not None:
        w, source = _TWO_PI * fast[0], "theta_s spectrum"
    else:
        w, source = math.nan, "none"
    fast_amp = math.nan if fast is None else fast[1]
    prominence = math.nan
    if fast is not None:
        freq, amp = _amplitude_spectrum(ts, ths_a)
        band = (freq >= 0.5 * fast[0]) & (freq <= 2.0 * fast[0])
        floor = float(np.median(amp[band])) if band.any() else 0.0
        prominence = fast_amp / floor if floor > 0 else math.inf
    fast_forcing = bool(
        math.isfinite(w)
        and w >= fast_ratio * omega0
        and (
            helicopter
            or (
                math.isfinite(fast_amp)
                and fast_amp >= min_amplitude
                and prominence >= min_prominence
            )
        )
    )

    # -- steps 3-5
    usable = math.isfinite(w) and (ts[-1] - ts[0]) >= _TWO_PI / w
    w_use = w if usable else math.nan
    ths_slow = split_slow_fast(t, theta_s, w)[0] if usable else theta_s.copy()  # (33)
    rs_slow = split_slow_fast(t, r_s, w)[0] if usable else r_s.copy()  # (33)
    tail_sel = t >= t[-1] - tail * (t[-1] - t[0]) - 1e-12
    x_sim_t = float(np.mean(ths_slow[tail_sel]))
    x_sim_r = float(np.mean(rs_slow[tail_sel]))
    th_bar = float(np.mean(ths_slow[span]))
    ms, g = params.ms, params.g
    common = {
        "omega": w_use,
        "t_start": t_start,
        "mass": ms,
        "n_harmonics": n_harmonics,
        "step_fraction": step_fraction,
        "min_count": min_count,
    }
    tangential = direction_potential(
        t,
        theta_s,
        F_t,
        direction="tangential",
        unit="rad",
        scale=r_bar,
        static=lambda X: ms * g * r_bar * np.cos(X),  # U = ms g r̄s cos X, -dU/ds = ms g s(X)
        static_d2=-ms * g * math.cos(x_sim_t) / r_bar,
        # slow tangential force: the slow torque about the base over r̄s (DirectionResult)
        slow_force=(split_slow_fast(t, r_s * F_t, w)[0] if usable else r_s * F_t) / r_bar,
        bins=bins,
        x_sim=x_sim_t,
        fit_range=fit_range,
        **common,
    )
    radial = direction_potential(
        t,
        r_s,
        F_r,
        direction="radial",
        unit="m",
        scale=1.0,
        static=lambda X: ms * g * math.cos(th_bar) * np.asarray(X),  # U = ms g c(θ̄s) r
        static_d2=0.0,
        bins=bins if np.ndim(bins) == 0 else 16,
        x_sim=x_sim_r,
        fit_range=fit_range_r,
        **common,
    )
    period = _TWO_PI / w if usable else math.nan
    step = step_fraction * period
    predicted = bool(
        fast_forcing
        and tangential.interior
        and math.isfinite(tangential.X_min)
        and abs(tangential.X_min) < tolerance
    )
    return KapitzaResult(
        t=t,
        theta_s=theta_s,
        theta_s_slow=ths_slow,
        r_s=r_s,
        r_s_slow=rs_slow,
        F_t=F_t,
        F_r=F_r,
        kind=kind,
        t_start=t_start,
        omega=w,
        omega_source=source,
        fast_frequency=math.nan if fast is None else fast[0],
        fast_amplitude=fast_amp,
        slow_frequency=math.nan if slow is None else slow[0],
        slow_amplitude=math.nan if slow is None else slow[1],
        peaks=peaks,
        helicopter=helicopter,
        theta_a_rate=theta_a_rate,
        omega0=omega0,
        fast_prominence=prominence,
        fast_forcing=fast_forcing,
        window=period,
        step=step,
        n_harmonics=n_harmonics,
        tangential=tangential,
        radial=radial,
        predicted_stable=predicted,
        tolerance=float(tolerance),
    )


# ============================================================================ simulation helpers
def simulate_recorded(
    params: AcrobotParams,
    controller: Any,
    x0: ArrayLike,
    t_final: float,
    dt: float = 1e-4,
    record_every: int = 10,
) -> Trajectory:
    """One compiled RK4 run (zero-order hold) kept every ``record_every`` steps, as a Trajectory.

    :func:`acrobot.batch.simulate_many` with one row: the fine step needed by the fast
    "fan" motion (the paper's Fig. 2 case is numerically unstable at ``dt = 1e-3`` s in the
    literal variant) without storing every step. ``u[k]`` is still the torque applied from
    ``t[k]``, so :func:`com_forces` is exact at the kept samples.

    Parameters
    ----------
    params : AcrobotParams
    controller : Controller or None
    x0 : array_like, shape (4,)
        Initial state [rad, rad/s].
    t_final, dt : float
        Duration and RK4 step [s].
    record_every : int
        Keep every this-many steps (sampling ``record_every * dt``).

    Returns
    -------
    Trajectory

    Raises
    ------
    SimulationError
        The run diverged.
    """
    from ..batch import simulate_many  # the batch engine depends on simulate, not on analysis

    x0 = np.asarray(x0, dtype=float)
    if x0.shape != (4,):
        raise ValueError(f"x0 must have 4 entries (θp, θa, θ̇p, θ̇a), got shape {x0.shape}")
    res = simulate_many(params, controller, x0[None, :], t_final, dt, record_every=record_every)
    if res.diverged[0]:
        raise SimulationError("the run diverged", float(res.t_diverged[0]), res.x_final[0])
    info = {
        "controller": repr(controller),
        "method": "rk4",
        "dt": float(dt),
        "zoh": True,
        "push": None,
        "torque_limit": None,
        "record_every": int(record_every),
    }
    return Trajectory(t=res.t_rec.copy(), x=res.x[0].copy(), u=res.u[0].copy(), params=params,
                      info=info)  # fmt: skip


# ============================================================================ Fig. 2
def envelope_decay(
    t: ArrayLike, slow: ArrayLike, period: float, tail: float = 0.25, min_lobe: float = 2.0
) -> dict[str, Any]:
    """Exponential rate of the envelope of a slow signal about its final value.

    Method: ``d = slow - ref`` with ``ref`` the mean over the last ``tail`` fraction; the
    record is cut at the sign changes of ``d`` into lobes (half cycles of the slow motion);
    lobes shorter than ``min_lobe`` fast periods are ripple left over by the split and are
    dropped; each remaining lobe gives one envelope point, its largest ``|d|`` and its time.
    A least-squares line through ``(t_i, ln |d|_i)`` gives ``ln |d| = c + λ t``; the decay
    rate is ``-λ`` (positive: the envelope decays). The slow frequency is
    ``1 / (2 × mean lobe duration)`` over the lobes kept, the first excluded (it starts at an
    arbitrary phase).

    Parameters
    ----------
    t : array_like, shape (n,)
        Times [s].
    slow : array_like, shape (n,)
        Slow signal (e.g. slow θs [rad]).
    period : float
        Fast period [s], > 0.
    tail : float
        Fraction of the record giving the final value.
    min_lobe : float
        Shortest lobe kept, in fast periods.

    Returns
    -------
    dict
        ``ref``, ``t_peaks`` (m,), ``peaks`` (m,) [signal units, > 0], ``decay_rate`` [1/s]
        (NaN with fewer than 2 points), ``decays`` (bool), ``lobe_frequency`` [Hz] (NaN
        with fewer than 2 lobes after the first), ``natural_rate2`` [1/s²]: ``(2π f)² + rate²``,
        the ``k/m`` of the damped oscillator ``m ẍ + c ẋ + k x = 0`` with that frequency and
        decay (times ``ms``: the slow stiffness the motion itself shows).
    """
    t = np.asarray(t, dtype=float)
    y = np.asarray(slow, dtype=float)
    if t.shape != y.shape or t.ndim != 1 or t.size < 4:
        raise ValueError("t and slow must be 1-D of equal length >= 4")
    if not (math.isfinite(period) and period > 0):
        raise ValueError(f"period must be positive, got {period}")
    ref = float(np.mean(y[t >= t[-1] - tail * (t[-1] - t[0]) - 1e-12]))
    d = y - ref
    sign = np.sign(d)
    cuts = np.flatnonzero(sign[1:] * sign[:-1] < 0) + 1
    bounds = np.concatenate([[0], cuts, [t.size]])
    tp, pk, lobes = [], [], []
    for i0, i1 in zip(bounds[:-1], bounds[1:], strict=True):
        dur = t[i1 - 1] - t[i0]
        if i1 - i0 < 2 or dur < min_lobe * period:
            continue
        j = i0 + int(np.argmax(np.abs(d[i0:i1])))
        if abs(d[j]) > 0.0:
            tp.append(float(t[j]))
            pk.append(float(abs(d[j])))
            lobes.append((float(dur), i0 > 0 and i1 < t.size))  # (duration, complete lobe)
    rate = math.nan
    if len(tp) >= 2:
        lam = np.polyfit(np.asarray(tp), np.log(np.asarray(pk)), 1)[0]
        rate = float(-lam)
    full = [dur for dur, complete in lobes if complete]
    freq = 1.0 / (2.0 * float(np.mean(full))) if len(full) >= 2 else math.nan
    return {
        "natural_rate2": (_TWO_PI * freq) ** 2 + rate**2,
        "ref": ref,
        "t_peaks": np.asarray(tp),
        "peaks": np.asarray(pk),
        "decay_rate": rate,
        "decays": bool(math.isfinite(rate) and rate > 0.0),
        "lobe_frequency": freq,
    }


def _amplitude_spectrum(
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
    return np.fft.rfftfreq(n_fft, dt), amp


@dataclass(frozen=True)
class Fig2Data:
    """Data of the paper's Fig. 2 (:func:`fig2_spectrum`).

    Attributes
    ----------
    t, theta_s, theta_s_slow : ndarray, shape (n,)
        Times [s], CoM angle (unwrapped) and its slow part (one-fast-period moving average)
        [rad].
    freq, amplitude : ndarray, shape (n_f,)
        Amplitude spectrum of θs (Hz, rad).
    peaks : list of (float, float)
        Spectral peaks examined (Hz, rad), strongest first.
    fast, slow : (float, float) or None
        Fast (spinning active joint) and slow (whole body) peaks (Hz, rad).
    theta_a_rate : float
        Mean θa rotation rate over the last half [Hz].
    envelope : dict
        :func:`envelope_decay` of the slow part (``decay_rate`` [1/s], positive: decays).
    analysis : KapitzaResult
        :func:`kapitza_analysis` of the same run.
    traj : Trajectory
    info : dict
        Gains, variant, x0 [deg], dt, record_every, t_final.
    """

    t: NDArray[np.float64]
    theta_s: NDArray[np.float64]
    theta_s_slow: NDArray[np.float64]
    freq: NDArray[np.float64]
    amplitude: NDArray[np.float64]
    peaks: list[tuple[float, float]]
    fast: tuple[float, float] | None
    slow: tuple[float, float] | None
    theta_a_rate: float
    envelope: dict[str, Any]
    analysis: KapitzaResult
    traj: Trajectory
    info: dict[str, Any]


def fig2_spectrum(
    params: AcrobotParams | None = None,
    t_final: float = 30.0,
    *,
    gains: tuple[float, float, float, float] = FIG2_GAINS,
    variant: str = "literal",
    x0_deg: ArrayLike = FIG2_X0_DEG,
    dt: float = 1e-4,
    record_every: int = 10,
    n_harmonics: int = 5,
    separation: float = 3.0,
) -> Fig2Data:
    """The paper's Fig. 2 case: θs, its two dominant frequencies, the decay of the slow part.

    Defaults: paper parameters, gains ``(Kpθ, Kdθ, Kpr, Kdr) = (200, 100, 0, 100)`` (end of
    sec. II), ``θp = 28°, θa = 0`` at rest, literal variant, RK4 at ``dt = 1e-4`` s (at
    ``1e-3`` s this run blows up after ~9 s; the fast frequency changes by ~1 % from 1e-4 to
    2e-5 s, the zero-order hold being first order in ``dt``), kept every 1 ms.

    The fast and slow frequencies are the two dominant θs peaks (:func:`select_peaks`); the
    envelope is :func:`envelope_decay` of the slow part (split at the fast period ``ω`` of
    :func:`kapitza_analysis`).

    Parameters
    ----------
    params : AcrobotParams, optional
        Default the paper's.
    t_final : float
        Duration [s].
    gains, variant, x0_deg
        Controller gains, E/G variant, initial state [deg, deg/s].
    dt, record_every
        RK4 step [s] and decimation of the record.
    n_harmonics, separation
        Passed to :func:`kapitza_analysis`.

    Returns
    -------
    Fig2Data
    """
    params = AcrobotParams.paper() if params is None else params
    ctrl = ComSip(params, gains=tuple(gains), variant=variant)
    x0 = np.radians(np.asarray(x0_deg, dtype=float))
    traj = simulate_recorded(params, ctrl, x0, t_final, dt, record_every)
    info = {
        "gains": tuple(float(g) for g in gains),
        "variant": variant,
        "x0_deg": tuple(float(v) for v in np.asarray(x0_deg, dtype=float)),
        "dt": float(dt),
        "record_every": int(record_every),
        "t_final": float(t_final),
    }
    return spectrum_data(traj, n_harmonics, separation=separation, info=info)


def spectrum_data(
    traj: Trajectory,
    n_harmonics: int = 5,
    *,
    separation: float = 3.0,
    info: dict[str, Any] | None = None,
    **analysis_kwargs: Any,
) -> Fig2Data:
    """:class:`Fig2Data` of any run: θs spectrum, fast/slow peaks, envelope decay, analysis.

    Parameters
    ----------
    traj : Trajectory
        Uniformly sampled run.
    n_harmonics, separation
        Passed to :func:`kapitza_analysis`, with ``analysis_kwargs``.
    info : dict, optional
        Stored as ``Fig2Data.info``.
    """
    res = kapitza_analysis(traj, n_harmonics, separation=separation, **analysis_kwargs)
    fast, slow = select_peaks(res.peaks, separation)
    span = res.t >= res.t_start - 1e-12
    freq, amp = _amplitude_spectrum(res.t[span], res.theta_s[span])
    if math.isfinite(res.omega) and math.isfinite(res.window):
        env = envelope_decay(res.t[span], res.theta_s_slow[span], res.window)
    else:
        env = {"ref": math.nan, "t_peaks": np.empty(0), "peaks": np.empty(0),
               "decay_rate": math.nan, "decays": False, "lobe_frequency": math.nan,
               "natural_rate2": math.nan}  # fmt: skip
    return Fig2Data(
        t=res.t,
        theta_s=res.theta_s,
        theta_s_slow=res.theta_s_slow,
        freq=freq,
        amplitude=amp,
        peaks=res.peaks,
        fast=fast,
        slow=slow,
        theta_a_rate=res.theta_a_rate,
        envelope=env,
        analysis=res,
        traj=traj,
        info={} if info is None else dict(info),
    )


# ============================================================================ basin grid
def kapitza_prediction_vs_convergence(
    params: AcrobotParams,
    controller: Any,
    x0s: ArrayLike,
    t_final: float,
    dt: float = 1e-3,
    record_every: int = 1,
    *,
    criterion: ConvergenceCriterion | None = None,
    workers: int | None = None,
    **analysis_kwargs: Any,
) -> dict[str, Any]:
    """Kapitza prediction (tangential ``U_eff`` minimum at upright) against convergence.

    Every row of ``x0s`` is simulated by :func:`acrobot.batch.simulate_many` with recording,
    analysed by :func:`kapitza_analysis` (``analysis_kwargs`` passed on), and

    - predicted = ``KapitzaResult.predicted_stable``: a clear fast forcing and an interior
      tangential ``U_eff`` minimum with ``|X_min| < tolerance``. A row without a clear fast
      forcing is "no fast forcing": ``U_eff = U``, a maximum at upright, predicted unstable.
      A diverged row, or one the analysis cannot handle, is predicted unstable too;
    - actual = converged, by ``criterion`` (default :class:`ConvergenceCriterion`).

    Positive = stable. TP: predicted and converged; FP: predicted, not converged; FN:
    converged, not predicted; TN: neither. A second matrix takes as actual the paper's
    *dynamic* balance of the CoM instead: the simulated slow θs equilibrium (unwrapped, so a
    whole-body rotation fails) within ``tolerance`` of upright, whether or not the joints
    come to rest (a "fan" run keeps its elbow spinning and never meets the criterion).

    Parameters
    ----------
    params : AcrobotParams
    controller : Controller
    x0s : array_like, shape (N, 4)
        Initial states [rad, rad/s].
    t_final, dt : float
        Duration and RK4 step [s].
    record_every : int
        Decimation of the recorded samples analysed.
    criterion : ConvergenceCriterion, optional
    workers : int, optional
        Threads of the batch engine.
    **analysis_kwargs
        Keyword arguments of :func:`kapitza_analysis`.

    Returns
    -------
    dict
        ``x0s`` (N, 4); ``predicted``, ``converged``, ``fast_forcing``, ``diverged`` (N,) bool;
        ``status`` (N,) str (``"ok"``, ``"no fast forcing"``, ``"diverged"``,
        ``"analysis failed: ..."``); ``x_min``, ``x_sim`` (N,) tangential predicted and
        simulated slow equilibria [rad]; ``omega`` (N,) [rad/s]; ``slow_upright`` (N,) bool;
        ``confusion`` (actual = converged) and ``confusion_slow`` (actual = slow_upright),
        dicts ``TP, FP, FN, TN`` of ints summing to N; ``elapsed`` [s] of the simulation.
    """
    from ..batch import simulate_many

    x0s = np.asarray(x0s, dtype=float)
    res = simulate_many(
        params, controller, x0s, t_final, dt, criterion=criterion, record_every=record_every,
        workers=workers,
    )  # fmt: skip
    n = len(res)
    predicted = np.zeros(n, dtype=bool)
    fast = np.zeros(n, dtype=bool)
    x_min = np.full(n, np.nan)
    x_sim = np.full(n, np.nan)
    omega = np.full(n, np.nan)
    status = np.empty(n, dtype=object)
    for i in range(n):
        if res.diverged[i]:
            status[i] = "diverged"
            continue
        traj = Trajectory(t=res.t_rec, x=res.x[i], u=res.u[i], params=params, info={})
        try:
            kr = kapitza_analysis(traj, **analysis_kwargs)
        except ValueError as e:
            status[i] = f"analysis failed: {e}"
            continue
        predicted[i] = kr.predicted_stable
        fast[i] = kr.fast_forcing
        x_min[i] = kr.tangential.X_min
        x_sim[i] = kr.tangential.X_sim
        omega[i] = kr.omega
        status[i] = "ok" if kr.fast_forcing else "no fast forcing"
    conv = np.asarray(res.converged, dtype=bool)
    tol = float(analysis_kwargs.get("tolerance", _DEFAULT_TOLERANCE))
    slow_upright = np.isfinite(x_sim) & (np.abs(np.nan_to_num(x_sim, nan=np.inf)) < tol)

    def matrix(actual: NDArray[np.bool_]) -> dict[str, int]:
        return {
            "TP": int(np.sum(predicted & actual)),
            "FP": int(np.sum(predicted & ~actual)),
            "FN": int(np.sum(~predicted & actual)),
            "TN": int(np.sum(~predicted & ~actual)),
        }

    return {
        "x0s": x0s,
        "predicted": predicted,
        "converged": conv,
        "fast_forcing": fast,
        "diverged": np.asarray(res.diverged, dtype=bool),
        "status": status,
        "x_min": x_min,
        "x_sim": x_sim,
        "omega": omega,
        "slow_upright": slow_upright,
        "confusion": matrix(conv),
        "confusion_slow": matrix(slow_upright),
        "elapsed": float(res.info.get("elapsed", math.nan)),
    }
