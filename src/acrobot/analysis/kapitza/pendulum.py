"""The classic Kapitza pendulum: a validation of the method of :mod:`.method` (eq. 47).

The effective-potential threshold of the inverted pendulum on a vertically vibrated pivot is
compared with the exact linear (Floquet) boundary and with brute-force simulation, by three
methods (:data:`PENDULUM_METHODS`): ``"effective"`` (eq. 47 on the sampled pivot forcing, with
the project's own :func:`~acrobot.analysis.kapitza.method.fourier_coefficients`),
``"floquet"`` (monodromy of the Mathieu equation) and ``"simulate"`` (the nonlinear pendulum).

It depends only on numpy and scipy.

Kapitza pendulum conventions
----------------------------
A rigid massless rod of length ``l`` [m] carries a point mass ``m`` [kg].  The pivot moves
vertically, ``y_p(t) = a cos(omega t)`` [m], so its acceleration is
``y_p''(t) = -a omega**2 cos(omega t)``.  ``phi`` [rad] is the rod angle measured from the
*upright* vertical.  In the pivot frame gravity is replaced by ``g + y_p''`` (the inertial force
``-m y_p''`` acts along the vertical), and its component along the direction of increasing ``phi``
is ``m (g + y_p'') sin(phi)``, hence::

    l phi'' = (g + y_p'') sin(phi) = (g - a omega**2 cos(omega t)) sin(phi)

i.e. ``phi'' = (g - a omega**2 cos(omega t)) / l * sin(phi)``.  Without vibration (``a = 0``) the
upright ``phi = 0`` is unstable (``phi'' = g/l phi``).  The closed-form first-order averaging
result is that it becomes stable when ``a**2 omega**2 > 2 g l``; the exact (Floquet / Mathieu)
boundary lies slightly higher, ``omega_c = sqrt(2 g l)/a * (1 + 7/32 (a/l)**2 + O((a/l)**4))``.

In dimensionless time ``tau = omega t`` the linearised equation is the Mathieu-type equation
``d2phi/dtau2 = (alpha - eps cos(tau)) phi`` with ``alpha = g / (l omega**2)`` and ``eps = a / l``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from .method import _nonnegative, _positive, effective_potential, fourier_coefficients

__all__ = [
    "PENDULUM_METHODS",
    "pendulum_effective_potential",
    "pendulum_is_stable",
    "pendulum_monodromy",
    "pendulum_stability_margin",
    "pendulum_threshold_omega",
    "stability_chart",
]

#: Methods accepted by the pendulum stability functions.
PENDULUM_METHODS: tuple[str, ...] = ("effective", "floquet", "simulate")

# Defaults of the "simulate" method (see ``pendulum_is_stable``).
_SIM_OFFSET = 0.05  # initial angle from upright [rad]
_SIM_LIMIT = 0.5  # |phi| above this counts as "fell" [rad]
_SIM_MIN_PERIODS = 200  # at least this many forcing periods
_SIM_SLOW_TIMES = 100.0  # and at least this many slow time units sqrt(l/g)
_SIM_STEPS_PER_PERIOD = 32  # fixed RK4 steps per forcing period

# Defaults of the "effective" method.
_EFF_X_STEP = 0.01  # spacing of the slow-angle grid [rad]
_EFF_X_HALF_POINTS = 5  # grid is X = _EFF_X_STEP * (-5 .. 5)
_EFF_PERIODS = 4  # forcing periods sampled at each X
_EFF_SAMPLES_PER_PERIOD = 256
_EFF_HARMONICS = 5


def _check_pendulum(length: float, amplitude: float, omega: float, g: float) -> None:
    _positive("length", length)
    _nonnegative("amplitude", amplitude)
    _positive("omega", omega)
    _positive("g", g)


def _check_method(method: str) -> None:
    if method not in PENDULUM_METHODS:
        raise ValueError(f"unknown method {method!r}; expected one of {PENDULUM_METHODS}")


def _floquet_traces(alpha: NDArray[np.float64], eps: float) -> NDArray[np.float64]:
    """Trace of the monodromy of ``y'' = (alpha - eps cos tau) y`` over ``tau in [0, 2 pi]``.

    Vectorised over ``alpha`` (one solve_ivp call, DOP853, rtol 1e-10, atol 1e-12).  The trace is
    invariant under the time rescaling, so it equals the trace in physical time.
    """
    return np.array([np.trace(m) for m in _monodromies_tau(alpha, eps)])


def _monodromies_tau(alpha: NDArray[np.float64], eps: float) -> NDArray[np.float64]:
    alpha = np.atleast_1d(np.asarray(alpha, dtype=float))
    n = alpha.size
    y0 = np.zeros((n, 4))
    y0[:, 0] = 1.0  # solution 1: y(0)=1, y'(0)=0
    y0[:, 3] = 1.0  # solution 2: y(0)=0, y'(0)=1

    def rhs(tau: float, y: NDArray[np.float64]) -> NDArray[np.float64]:
        y = y.reshape(n, 4)
        c = alpha - eps * math.cos(tau)
        out = np.empty_like(y)
        out[:, 0] = y[:, 1]
        out[:, 1] = c * y[:, 0]
        out[:, 2] = y[:, 3]
        out[:, 3] = c * y[:, 2]
        return out.ravel()

    sol = solve_ivp(rhs, (0.0, 2.0 * math.pi), y0.ravel(), method="DOP853", rtol=1e-10, atol=1e-12)
    if not sol.success:  # pragma: no cover - DOP853 on a smooth linear ODE does not fail
        raise RuntimeError(f"monodromy integration failed: {sol.message}")
    yT = sol.y[:, -1].reshape(n, 4)
    # columns are the two fundamental solutions: [[y1, y2], [y1', y2']]
    return np.stack(
        [np.stack([yT[:, 0], yT[:, 2]], axis=1), np.stack([yT[:, 1], yT[:, 3]], axis=1)], axis=1
    )


def pendulum_monodromy(
    length: float, amplitude: float, omega: float, g: float = 9.81
) -> NDArray[np.float64]:
    """Monodromy matrix of the linearised inverted Kapitza pendulum over one forcing period.

    Linearised equation ``phi'' = (g - a omega**2 cos(omega t)) / l * phi`` integrated over
    ``t in [0, 2 pi / omega]`` with solve_ivp (DOP853, rtol 1e-10, atol 1e-12).

    Parameters
    ----------
    length : float
        Rod length ``l`` [m], > 0.
    amplitude : float
        Pivot amplitude ``a`` [m], >= 0.
    omega : float
        Pivot angular frequency [rad/s], > 0.
    g : float, optional
        Gravitational acceleration [m/s^2], > 0.

    Returns
    -------
    ndarray, shape (2, 2)
        ``M`` with ``(phi, phi_dot)(T) = M @ (phi, phi_dot)(0)``; phi in [rad], phi_dot in
        [rad/s].  ``det M = 1`` (no damping); the upright is stable iff ``|trace M| < 2``.
    """
    _check_pendulum(length, amplitude, omega, g)
    m_tau = _monodromies_tau(np.array([g / (length * omega**2)]), amplitude / length)[0]
    scale = np.diag([1.0, omega])  # (phi, dphi/dtau) -> (phi, dphi/dt)
    return scale @ m_tau @ np.linalg.inv(scale)


def _simulate_stable(
    length: float,
    amplitude: float,
    omegas: NDArray[np.float64],
    g: float,
    offset: float = _SIM_OFFSET,
    limit: float = _SIM_LIMIT,
    steps_per_period: int = _SIM_STEPS_PER_PERIOD,
) -> NDArray[np.bool_]:
    """Batch nonlinear simulation; True where ``|phi|`` stays below ``limit``.

    Integrates ``d2phi/dtau2 = (alpha - eps cos tau) sin(phi)`` (``tau = omega t``) with a
    fixed-step classical RK4, ``steps_per_period`` steps per forcing period, from
    ``phi = offset``, ``phi' = 0`` at ``t = 0`` for ``max(200, ceil(100 sqrt(l/g) / T))`` whole
    periods.  The step is the same in ``tau`` for every omega, so each result is independent of
    the others in the batch.
    """
    omegas = np.atleast_1d(np.asarray(omegas, dtype=float))
    eps = amplitude / length
    slow_time = _SIM_SLOW_TIMES * math.sqrt(length / g)
    n_periods = np.maximum(_SIM_MIN_PERIODS, np.ceil(slow_time * omegas / (2.0 * math.pi)))
    n_periods = n_periods.astype(int)
    stable = np.ones(omegas.size, dtype=bool)
    h = 2.0 * math.pi / steps_per_period
    # cos(tau) at the RK4 nodes of one period (the forcing is 2 pi periodic in tau)
    cos_full = np.cos(h * np.arange(steps_per_period + 1))
    cos_half = np.cos(h * (np.arange(steps_per_period) + 0.5))

    idx = np.arange(omegas.size)  # active pendulums
    alpha = g / (length * omegas**2)
    phi = np.full(omegas.size, float(offset))
    vel = np.zeros(omegas.size)
    h2, h6 = 0.5 * h, h / 6.0
    period = 0
    while idx.size:
        peak = np.abs(phi)
        c_full = alpha[None, :] - eps * cos_full[:, None]  # (steps + 1, n_active)
        c_half = alpha[None, :] - eps * cos_half[:, None]
        for j in range(steps_per_period):
            ch = c_half[j]
            a1 = c_full[j] * np.sin(phi)
            v2 = vel + h2 * a1
            a2 = ch * np.sin(phi + h2 * vel)
            v3 = vel + h2 * a2
            a3 = ch * np.sin(phi + h2 * v2)
            v4 = vel + h * a3
            a4 = c_full[j + 1] * np.sin(phi + h * v3)
            phi = phi + h6 * (vel + 2.0 * v2 + 2.0 * v3 + v4)
            vel = vel + h6 * (a1 + 2.0 * a2 + 2.0 * a3 + a4)
            np.maximum(peak, np.abs(phi), out=peak)
        period += 1
        fell = peak >= limit
        stable[idx[fell]] = False
        keep = ~fell & (n_periods[idx] > period)
        if not np.all(keep):
            idx, alpha, phi, vel = idx[keep], alpha[keep], phi[keep], vel[keep]
    return stable


def pendulum_effective_potential(
    length: float,
    amplitude: float,
    omega: float,
    g: float = 9.81,
    mass: float = 1.0,
    x_grid: ArrayLike | None = None,
    n_periods: int = _EFF_PERIODS,
    samples_per_period: int = _EFF_SAMPLES_PER_PERIOD,
    n_harmonics: int = _EFF_HARMONICS,
    pivot_acceleration: Callable[[NDArray[np.float64]], NDArray[np.float64]] | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Effective potential of the inverted Kapitza pendulum from sampled forcing (eq. 29-47).

    Coordinate: tangential arc length ``s = l X`` [m] of the bob, with ``X`` the angle from
    upright [rad] and mass ``m`` [kg] (equivalently angle with inertia ``m l**2``; the potentials
    are the same functions of ``X``).  Static potential ``U(X) = m g l cos(X)`` [J] (gravity).
    For each ``X`` of the grid the total tangential force on the bob in the pivot frame,
    ``F_tot(X, t) = m (g + y_p''(t)) sin(X)`` [N], is sampled over ``n_periods`` forcing periods;
    :func:`fourier_coefficients` extracts ``a_k(X)``, ``b_k(X)`` (the window mean, the gravity
    part ``m g sin X = -dU/ds``, is the slow force already contained in ``U``), and
    :func:`effective_potential` applies eq. 47 with mass ``m``.

    For the sinusoidal pivot ``a_1 = -m a omega**2 sin X`` and the result is
    ``U_eff = m g l cos X + m a**2 omega**2 sin(X)**2 / 4``.

    Parameters
    ----------
    length, amplitude, omega, g
        ``l`` [m] > 0, ``a`` [m] >= 0, pivot angular frequency [rad/s] > 0, gravity [m/s^2] > 0.
    mass : float, optional
        Bob mass [kg], > 0.
    x_grid : array_like, shape (n,), optional
        Slow angles [rad].  Default ``0.01 * arange(-5, 6)``.
    n_periods, samples_per_period, n_harmonics : int, optional
        Sampling of the forcing at each ``X`` and number of harmonics kept.
    pivot_acceleration : callable, optional
        ``y_p''(t)`` [m/s^2] for an array of times; default ``-a omega**2 cos(omega t)``.  Must be
        ``2 pi / omega`` periodic for eq. 47 to apply.

    Returns
    -------
    X : ndarray, shape (n,)
        Slow angles [rad].
    U : ndarray, shape (n,)
        ``m g l cos X`` [J].
    U_eff : ndarray, shape (n,)
        Effective potential [J].
    """
    _check_pendulum(length, amplitude, omega, g)
    mass = _positive("mass", mass)
    if x_grid is None:
        x_grid = _EFF_X_STEP * np.arange(-_EFF_X_HALF_POINTS, _EFF_X_HALF_POINTS + 1)
    X = np.asarray(x_grid, dtype=float)
    if X.ndim != 1 or X.size < 1:
        raise ValueError("x_grid must be a non-empty 1-D array")
    period = 2.0 * math.pi / omega
    t = np.linspace(0.0, n_periods * period, n_periods * samples_per_period + 1)
    if pivot_acceleration is None:
        acc = -amplitude * omega**2 * np.cos(omega * t)
    else:
        acc = np.asarray(pivot_acceleration(t), dtype=float)
    a = np.empty((X.size, n_harmonics))
    b = np.empty((X.size, n_harmonics))
    for i, x in enumerate(X):
        force = mass * (g + acc) * math.sin(x)  # tangential force in the pivot frame [N]
        res = fourier_coefficients(
            t, force, omega, n_harmonics=n_harmonics, window=n_periods * period
        )
        a[i] = res.a.mean(axis=0)
        b[i] = res.b.mean(axis=0)
    U = mass * g * length * np.cos(X)
    return X, U, effective_potential(length * X, U, a, b, mass, omega)


def _effective_margin(length: float, amplitude: float, omega: float, g: float) -> float:
    """``d2 U_eff / ds2`` at ``X = 0`` for unit mass [J/m^2 per kg] (> 0: local minimum).

    Fourth-order central difference ``(-U2 + 16 U1 - 30 U0 + 16 U-1 - U-2) / (12 h**2)`` on the
    grid of :func:`pendulum_effective_potential` (``h = 0.01 rad``, ``s = l X``).
    """
    X, _, u_eff = pendulum_effective_potential(length, amplitude, omega, g)
    i0 = int(np.argmin(np.abs(X)))
    h = X[i0 + 1] - X[i0]
    u = u_eff[i0 - 2 : i0 + 3]
    d2 = (-u[0] + 16.0 * u[1] - 30.0 * u[2] + 16.0 * u[3] - u[4]) / (12.0 * h**2)
    return float(d2 / length**2)


def pendulum_stability_margin(
    length: float, amplitude: float, omega: float, g: float = 9.81, method: str = "floquet"
) -> float:
    """Continuous stability margin of the upright pendulum; negative means stable.

    * ``"floquet"``: ``|trace M| / 2 - 1`` of the monodromy matrix (dimensionless).  With no
      damping ``det M = 1`` and the Floquet multipliers are on the unit circle iff
      ``|trace M| < 2``.
    * ``"effective"``: ``-d2 U_eff / ds2`` at ``X = 0`` per unit mass [1/s^2] (eq. 47 built from
      the sampled forcing, see :func:`pendulum_effective_potential`).

    ``"simulate"`` has no continuous margin and raises ValueError.
    """
    _check_method(method)
    _check_pendulum(length, amplitude, omega, g)
    if method == "floquet":
        trace = _floquet_traces(np.array([g / (length * omega**2)]), amplitude / length)[0]
        return float(abs(trace) / 2.0 - 1.0)
    if method == "effective":
        return -_effective_margin(length, amplitude, omega, g)
    raise ValueError("method 'simulate' has no continuous margin; use pendulum_is_stable")


def pendulum_is_stable(
    length: float, amplitude: float, omega: float, g: float = 9.81, method: str = "floquet"
) -> bool:
    """Whether the upright inverted Kapitza pendulum is stable.

    Equation ``phi'' = (g - a omega**2 cos(omega t)) / l * sin(phi)`` (``phi`` from upright, pivot
    ``y_p = a cos(omega t)``; see the module docstring for the derivation).

    Methods
    -------
    ``"floquet"``
        Linear stability: all Floquet multipliers on/inside the unit circle, i.e.
        ``|trace M| / 2 - 1 <= 0`` for the monodromy ``M`` (:func:`pendulum_monodromy`).
    ``"effective"``
        Generalized Kapitza method: ``U_eff`` (eq. 47) built from the Fourier coefficients of the
        sampled pivot forcing on a grid of slow angles has a local minimum at ``X = 0``
        (4th-order finite-difference second derivative > 0).
    ``"simulate"``
        Nonlinear pendulum from ``phi = 0.05 rad`` at rest, fixed-step RK4 with 32 steps per
        period for ``max(200 periods, 100 sqrt(l/g))`` (about 32 s for ``l = 1 m``); stable if
        ``|phi|`` stays below 0.5 rad.  Cost grows like ``l/a``: about 1 s at ``a/l = 0.01``.

    Parameters
    ----------
    length : float
        Rod length [m], > 0.
    amplitude : float
        Pivot amplitude [m], >= 0.
    omega : float
        Pivot angular frequency [rad/s], > 0.
    g : float, optional
        Gravitational acceleration [m/s^2], > 0.
    method : {"floquet", "effective", "simulate"}, optional

    Returns
    -------
    bool
    """
    _check_method(method)
    _check_pendulum(length, amplitude, omega, g)
    if method == "simulate":
        return bool(_simulate_stable(length, amplitude, np.array([omega]), g)[0])
    return pendulum_stability_margin(length, amplitude, omega, g, method) <= 0.0


def _textbook_omega(length: float, amplitude: float, g: float) -> float:
    return math.sqrt(2.0 * g * length) / amplitude


def pendulum_threshold_omega(
    length: float,
    amplitude: float,
    g: float = 9.81,
    method: str = "floquet",
    rtol: float = 1e-7,
) -> float:
    """Lowest pivot angular frequency that makes the upright pendulum stable [rad/s].

    * ``"floquet"`` / ``"effective"``: bracket the sign change of the continuous margin of
      :func:`pendulum_stability_margin` around the textbook value ``sqrt(2 g l) / a`` (expanding
      the bracket geometrically if needed), then ``scipy.optimize.brentq`` to relative
      tolerance ``rtol``.
    * ``"simulate"``: the boolean of the nonlinear simulation is bisected by *multisection*:
      48 frequencies across the bracket ``[0.8, 1.25] x sqrt(2 g l)/a`` are simulated together
      (vectorised), the first stable one and its unstable predecessor form the new bracket, and a
      second round of 48 refines it (final resolution ~0.02 %, returned as the bracket midpoint).
      The bracket is widened if the transition lies outside it.  The result carries the
      method's own bias (finite duration, finite initial offset), measured at +0.04..0.08 %.

    Only the lowest stability boundary is returned.  For ``a / l`` above ~0.45 the stable window
    is also bounded above (the upright destabilises again at high omega, Mathieu ``q = 2 a / l``
    beyond 0.908); for still larger ``a / l`` it closes and a ValueError is raised when no stable
    frequency is found.

    Parameters
    ----------
    length : float
        Rod length [m], > 0.
    amplitude : float
        Pivot amplitude [m], > 0.
    g : float, optional
        Gravitational acceleration [m/s^2], > 0.
    method : {"floquet", "effective", "simulate"}, optional
    rtol : float, optional
        Relative tolerance of brentq (not used by ``"simulate"``).

    Returns
    -------
    float
        Threshold angular frequency [rad/s].
    """
    _check_method(method)
    length = _positive("length", length)
    amplitude = _positive("amplitude", amplitude)
    g = _positive("g", g)
    w0 = _textbook_omega(length, amplitude, g)
    if method == "simulate":
        return _simulate_threshold(length, amplitude, g, w0)

    def margin(w: float) -> float:
        return pendulum_stability_margin(length, amplitude, w, g, method)

    lo, hi = 0.8 * w0, 1.25 * w0
    for _ in range(8):
        if margin(lo) > 0.0:
            break
        lo *= 0.5
    else:  # pragma: no cover - the upright is unstable for low enough omega
        raise ValueError("could not find an unstable lower bracket")
    for _ in range(8):
        if margin(hi) < 0.0:
            break
        hi *= 1.5
    else:
        raise ValueError(
            f"no stable frequency found up to {hi:.6g} rad/s for a/l = {amplitude / length:.4g}"
        )
    return float(brentq(margin, lo, hi, xtol=1e-12, rtol=rtol))


def _simulate_threshold(length: float, amplitude: float, g: float, w0: float) -> float:
    n_grid = 48
    lo, hi = 0.8 * w0, 1.25 * w0
    rounds, expansions = 0, 0
    while rounds < 2:
        grid = np.linspace(lo, hi, n_grid)
        stable = _simulate_stable(length, amplitude, grid, g)
        if not stable[-1] or stable[0]:
            # the boundary is outside the bracket: widen it (only in the first round)
            expansions += 1
            if rounds > 0 or expansions > 4:
                raise ValueError(
                    f"simulation: no unstable-to-stable transition found in [{lo:.6g}, "
                    f"{hi:.6g}] rad/s for a/l = {amplitude / length:.4g}"
                )
            lo, hi = (lo * 0.7, hi) if stable[0] else (lo, hi * 1.5)
            continue
        j = int(np.argmax(stable))  # first stable frequency
        lo, hi = grid[j - 1], grid[j]
        rounds += 1
    return 0.5 * (lo + hi)


def stability_chart(
    ratios: Sequence[float] | ArrayLike,
    omegas: Sequence[float] | ArrayLike,
    length: float = 1.0,
    g: float = 9.81,
    method: str = "floquet",
) -> NDArray[np.bool_]:
    """Stability of the upright pendulum over a grid of ``a / l`` and ``omega`` (data only).

    Parameters
    ----------
    ratios : array_like, shape (n_r,)
        Amplitude ratios ``a / l`` (dimensionless, >= 0).
    omegas : array_like, shape (n_w,)
        Pivot angular frequencies [rad/s], > 0.
    length : float, optional
        Rod length [m], > 0; ``a = ratio * length``.
    g : float, optional
        Gravitational acceleration [m/s^2], > 0.
    method : {"floquet", "effective", "simulate"}, optional
        As in :func:`pendulum_is_stable`; ``"floquet"`` and ``"simulate"`` are vectorised over
        ``omegas``.

    Returns
    -------
    ndarray of bool, shape (n_r, n_w)
        ``True`` where the upright is stable.
    """
    _check_method(method)
    length = _positive("length", length)
    g = _positive("g", g)
    ratios = np.atleast_1d(np.asarray(ratios, dtype=float))
    omegas = np.atleast_1d(np.asarray(omegas, dtype=float))
    if ratios.ndim != 1 or omegas.ndim != 1:
        raise ValueError("ratios and omegas must be 1-D")
    for r in ratios:
        _nonnegative("ratio a/l", r)
    for w in omegas:
        _positive("omega", w)
    out = np.zeros((ratios.size, omegas.size), dtype=bool)
    for i, r in enumerate(ratios):
        if method == "floquet":
            traces = _floquet_traces(g / (length * omegas**2), float(r))
            out[i] = np.abs(traces) / 2.0 - 1.0 <= 0.0
        elif method == "simulate":
            out[i] = _simulate_stable(length, r * length, omegas, g)
        else:
            out[i] = [pendulum_is_stable(length, r * length, w, g, method) for w in omegas]
    return out
