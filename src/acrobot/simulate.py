"""Closed-loop simulation of the Acrobot: :func:`simulate` returns a :class:`Trajectory`.

Two integrators:

- ``method="rk4"``: classical fixed-step RK4, the step of :mod:`acrobot.integrate`. With
  ``zoh=True`` (default) the controller is evaluated once per step at ``(t_k, x_k)`` and its
  torque held over the step (zero-order hold, as a sampled digital controller would:
  :func:`~acrobot.integrate.rk4_hold_step`); with ``zoh=False`` it is re-evaluated at every
  RK4 stage (the continuous-time closed loop: :func:`~acrobot.integrate.rk4_step_reevaluated`).
- ``method="adaptive"``: :func:`scipy.integrate.solve_ivp` (DOP853) on the continuous closed
  loop, the integration split at the push window's edges.

A push is a force ``(Fx, Fy)`` [N] at the distal tip over ``[t_start, t_end)``, applied as
``J_tipᵀ F``. Under ``rk4`` it is held over each step like the torque: on for the steps
with ``t_start <= t_k < t_end``, which is exact when the window's edges lie on the step
grid (evaluating it at each stage instead would make a window edge an O(dt) error even on
the grid). ``adaptive`` integrates it exactly, stopping at the window's edges.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .com import sip_state
from .controllers.base import Controller, control_period, reset_controller
from .dynamics import _accel, total_energy
from .integrate import rk4_hold_step, rk4_step_reevaluated, state_ok, steps
from .kernels import controller_spec, simulate_row
from .params import AcrobotParams
from .records import Record

__all__ = ["Push", "Trajectory", "SimulationError", "simulate", "METHODS"]

METHODS = ("rk4", "adaptive")
#: Joint rates beyond this [rad/s] count as a blow-up.
RUNAWAY_RATE = 1e5


class SimulationError(RuntimeError):
    """The state became non-finite or ran away, or the integrator failed."""

    def __init__(self, message: str, t: float, x: np.ndarray) -> None:
        super().__init__(f"{message} at t = {t:.6g} s, state = {np.array2string(np.asarray(x))}")
        self.t = t
        self.x = np.asarray(x)


@dataclass(frozen=True)
class Push:
    """A force at the distal tip over a time window.

    Parameters
    ----------
    fx, fy : float
        Force components [N] in the base frame (x right, y up).
    t_start, t_end : float
        Window [s], ``t_start < t_end``; active for ``t_start <= t < t_end``.
    """

    fx: float
    fy: float
    t_start: float
    t_end: float

    def __post_init__(self) -> None:
        vals = [float(getattr(self, k)) for k in ("fx", "fy", "t_start", "t_end")]
        if not all(math.isfinite(v) for v in vals):
            raise ValueError("push values must be finite")
        if not vals[2] < vals[3]:
            raise ValueError(f"push window must have t_start < t_end, got {vals[2]}, {vals[3]}")
        for k, v in zip(("fx", "fy", "t_start", "t_end"), vals, strict=True):
            object.__setattr__(self, k, v)

    @classmethod
    def coerce(cls, push: Push | tuple | list | None) -> Push | None:
        """Accept a :class:`Push`, a 4-tuple ``(Fx, Fy, t_start, t_end)`` or ``None``."""
        if push is None or isinstance(push, Push):
            return push
        vals = tuple(push)
        if len(vals) != 4:
            raise ValueError("push must be (Fx, Fy, t_start, t_end)")
        return cls(*vals)

    def force(self, t: float) -> tuple[float, float]:
        """Force (Fx, Fy) [N] at time ``t`` [s]."""
        if self.t_start <= t < self.t_end:
            return self.fx, self.fy
        return 0.0, 0.0


@dataclass(repr=False)
class Trajectory(Record):
    """A simulated run.

    Attributes
    ----------
    t : ndarray, shape (n,)
        Sample times [s].
    x : ndarray, shape (n, 4)
        States (θp, θa, θ̇p, θ̇a) [rad, rad/s].
    u : ndarray, shape (n,)
        Elbow torque [N m]; ``u[k]`` is the torque applied from ``t[k]`` (held over the step
        under the zero-order hold).
    params : AcrobotParams
        The plant.
    info : dict
        How it was made (controller, method, dt, push, torque limit).
    """

    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    params: AcrobotParams
    info: dict[str, Any] = field(default_factory=dict)

    @property
    def sip(self) -> np.ndarray:
        """``(θs, rs, θ̇s, ṙs)`` at each sample, shape (n, 4)."""
        return sip_state(self.params, self.x)

    @property
    def theta_s(self) -> np.ndarray:
        """CoM angle θs [rad], shape (n,)."""
        return self.sip[:, 0]

    @property
    def r_s(self) -> np.ndarray:
        """CoM radius rs [m], shape (n,)."""
        return self.sip[:, 1]

    @property
    def energy(self) -> np.ndarray:
        """Total mechanical energy [J], shape (n,)."""
        return np.asarray(total_energy(self.params, self.x))

    @property
    def push(self) -> Push | None:
        """The push of the run, if any."""
        p = self.info.get("push")
        return None if p is None else Push(*p)

    def _summary_lines(self) -> list[str]:
        n = self.t.size
        if n == 0:
            return ["no samples"]
        how = ", ".join(f"{k} {self.info[k]}" for k in ("method", "dt") if k in self.info)
        deg = np.degrees(self.x[-1, :2])
        lim = self.info.get("torque_limit")
        return [
            f"{n} samples, t {self.t[0]:g}..{self.t[-1]:g} s" + (f", {how}" if how else ""),
            f"final θp {deg[0]:.4g}°, θa {deg[1]:.4g}°, rates ({self.x[-1, 2]:.3g}, "
            f"{self.x[-1, 3]:.3g}) rad/s",
            f"peak |τa| {np.nanmax(np.abs(self.u)):.4g} N m"
            + (f" (limit {lim:g} N m)" if isinstance(lim, int | float) else ""),
        ]

    # ------------------------------------------------------------------ io
    def save(self, path: str | Path) -> Path:
        """Write to ``.npz`` or ``.csv`` (chosen by the suffix); returns the path."""
        path = Path(path)
        meta = json.dumps({"params": self.params.to_dict(), "info": self.info})
        if path.suffix == ".npz":
            np.savez(path, t=self.t, x=self.x, u=self.u, meta=np.array(meta))
        elif path.suffix == ".csv":
            data = np.column_stack([self.t, self.x, self.u])
            header = f"meta={meta}\nt,theta_p,theta_a,dtheta_p,dtheta_a,tau_a"
            np.savetxt(path, data, delimiter=",", header=header, comments="# ", fmt="%.17g")
        else:
            raise ValueError(f"unknown trajectory format {path.suffix!r} (use .npz or .csv)")
        return path

    @classmethod
    def load(cls, path: str | Path) -> Trajectory:
        """Read a trajectory written by :meth:`save`.

        Raises
        ------
        ValueError
            A missing, empty or malformed file, with a message naming the file and the
            line (CSV) or the entry (NPZ) at fault.
        """
        path = Path(path)
        if not path.is_file():
            raise ValueError(f"trajectory file not found: {path}")
        if path.suffix not in (".npz", ".csv"):
            raise ValueError(f"unknown trajectory format {path.suffix!r} (use .npz or .csv)")
        if path.stat().st_size == 0:
            raise ValueError(f"malformed trajectory file {path}: empty file")
        t, x, u, meta = _read_npz(path) if path.suffix == ".npz" else _read_csv(path)
        try:
            t, x, u = (np.asarray(a, dtype=float) for a in (t, x, u))
            if x.ndim != 2 or x.shape[1] != 4 or t.shape != (x.shape[0],) or u.shape != t.shape:
                raise ValueError(f"shapes t {t.shape}, x {x.shape}, u {u.shape} do not match")
            params = AcrobotParams(**meta["params"])
            return cls(t=t, x=x, u=u, params=params, info=meta["info"])
        except (KeyError, TypeError, ValueError) as e:
            raise ValueError(f"malformed trajectory file {path}: {e}") from None


_NOT_SAVED = "not a trajectory written by Trajectory.save / acrobot simulate --save"


def _read_npz(path: Path) -> tuple:
    import zipfile

    if not zipfile.is_zipfile(path):
        raise ValueError(f"malformed trajectory file {path}: not an .npz archive ({_NOT_SAVED})")
    try:
        with np.load(path, allow_pickle=False) as z:
            missing = [k for k in ("t", "x", "u", "meta") if k not in z.files]
            if missing:
                raise ValueError(
                    f"malformed trajectory file {path}: no entry {', '.join(missing)} "
                    f"({_NOT_SAVED})"
                )
            t, x, u, meta_text = z["t"], z["x"], z["u"], str(z["meta"])
    except (OSError, EOFError, zipfile.BadZipFile) as e:
        raise ValueError(
            f"malformed trajectory file {path}: unreadable .npz archive: {e}"
        ) from None
    except ValueError as e:
        if str(e).startswith("malformed"):
            raise
        raise ValueError(
            f"malformed trajectory file {path}: unreadable .npz entry ({_NOT_SAVED})"
        ) from None
    try:
        meta = json.loads(meta_text)
    except ValueError:
        raise ValueError(
            f"malformed trajectory file {path}: entry meta is not JSON ({_NOT_SAVED})"
        ) from None
    return t, x, u, meta


def _read_csv(path: Path) -> tuple:
    try:
        with path.open(encoding="utf-8") as f:
            first = f.readline()
    except (OSError, UnicodeDecodeError) as e:
        raise ValueError(f"malformed trajectory file {path}: unreadable text: {e}") from None
    head, sep, meta_text = first.partition("meta=")
    if not sep or head.strip() != "#":
        raise ValueError(
            f"malformed trajectory file {path}, line 1: no '# meta=' header ({_NOT_SAVED})"
        )
    try:
        meta = json.loads(meta_text)
    except ValueError as e:
        raise ValueError(
            f"malformed trajectory file {path}, line 1: the meta header is not JSON: {e}"
        ) from None
    try:
        d = np.loadtxt(path, delimiter=",", comments="#", ndmin=2, encoding="utf-8")
    except (ValueError, UnicodeDecodeError) as e:
        raise ValueError(f"malformed trajectory file {path}: {e}") from None
    if d.shape[0] == 0 or d.shape[1] != 6:
        raise ValueError(
            f"malformed trajectory file {path}: expected rows of 6 columns "
            f"t,theta_p,theta_a,dtheta_p,dtheta_a,tau_a, got shape {d.shape}"
        )
    return d[:, 0], d[:, 1:5], d[:, 5], meta


# ------------------------------------------------------------------------- simulation
def _check_inputs(x0, t_final, dt, method) -> np.ndarray:
    x0 = np.asarray(x0, dtype=float)
    if x0.shape != (4,):
        raise ValueError(f"x0 must have 4 entries (θp, θa, θ̇p, θ̇a), got shape {x0.shape}")
    if not np.all(np.isfinite(x0)):
        raise ValueError(f"x0 must be finite, got {x0}")
    if not (math.isfinite(t_final) and t_final > 0):
        raise ValueError(f"t_final must be positive, got {t_final}")
    if not (math.isfinite(dt) and dt > 0):
        raise ValueError(f"dt must be positive, got {dt}")
    if method not in METHODS:
        raise ValueError(f"unknown method {method!r} (choose from {', '.join(METHODS)})")
    return x0


def _check_state(t: float, x: np.ndarray) -> None:
    if state_ok(x[0], x[1], x[2], x[3], RUNAWAY_RATE):
        return
    if not np.all(np.isfinite(x)):
        raise SimulationError("non-finite state", t, x)
    if abs(x[2]) > RUNAWAY_RATE or abs(x[3]) > RUNAWAY_RATE:
        raise SimulationError("runaway state (joint rate above 1e5 rad/s)", t, x)


def simulate(
    params: AcrobotParams,
    controller: Controller | None,
    x0: np.ndarray,
    t_final: float,
    dt: float = 1e-3,
    method: str = "rk4",
    push: Push | tuple | None = None,
    torque_limit: float | None = None,
    *,
    zoh: bool = True,
    rtol: float = 1e-10,
    atol: float = 1e-10,
    engine: str = "python",
) -> Trajectory:
    """Simulate the closed loop from ``x0`` for ``t_final`` seconds.

    Parameters
    ----------
    params : AcrobotParams
        The plant.
    controller : callable ``(t, x) -> τa`` or None
        Elbow torque [N m]; ``None`` for passive motion.
    x0 : array_like, shape (4,)
        Initial state [rad, rad/s].
    t_final : float
        Duration [s].
    dt : float
        Step of ``rk4``, and the output sampling of ``adaptive`` [s].
    method : {"rk4", "adaptive"}
    push : Push or (Fx, Fy, t_start, t_end), optional
        Force at the tip [N] over a window [s].
    torque_limit : float, optional
        Clip the torque to ``[-limit, limit]`` [N m].
    zoh : bool
        ``rk4`` only: hold the torque over each step (True) or re-evaluate at every stage.
    rtol, atol : float
        ``adaptive`` only: tolerances of ``solve_ivp``.
    engine : {"python", "compiled", "auto"}
        ``rk4`` with ``zoh=True`` only: ``"compiled"`` runs the compiled kernel of
        :func:`acrobot.batch.simulate_many` (a built-in controller with ``kernel_spec()``, a
        user's :class:`~acrobot.controllers.Compiled`, or None; same results); ``"auto"``
        uses it when possible; ``"python"`` (default) is the reference step loop.

    Returns
    -------
    Trajectory

    Raises
    ------
    ValueError
        Bad arguments.
    SimulationError
        Non-finite or runaway state, or integrator failure; names the time and the state.
    """
    x0 = _check_inputs(x0, float(t_final), float(dt), method)
    push = Push.coerce(push)
    if torque_limit is not None and not (float(torque_limit) > 0):
        raise ValueError(f"torque limit must be positive, got {torque_limit}")
    lim = math.inf if torque_limit is None else float(torque_limit)
    p = params.plant_array()
    n = steps(t_final, dt)
    if n < 1:
        raise ValueError(f"t_final = {t_final} is shorter than one step dt = {dt}")
    if engine not in ("python", "compiled", "auto"):
        raise ValueError(f"unknown engine {engine!r} (choose from python, compiled, auto)")
    period = control_period(controller)
    if period > 1 and not (method == "rk4" and zoh):
        raise ValueError(f"a control period of {period} steps needs method='rk4', zoh=True")
    spec = None
    if engine != "python" and method == "rk4" and zoh:
        spec = controller_spec(controller)
    if engine == "compiled" and spec is None:
        raise ValueError(
            "engine='compiled' needs method='rk4', zoh=True and a built-in controller "
            "(one with kernel_spec()) or None"
        )

    def torque(t: float, x: np.ndarray) -> float:
        if controller is None:
            return 0.0
        u = float(controller(t, x))
        return min(max(u, -lim), lim)

    t = np.arange(n + 1) * dt
    state = None
    if spec is not None:
        xs, us, k_fail, x_bad, state = simulate_row(p, spec, x0, n, dt, push, lim, RUNAWAY_RATE)
        if k_fail >= 0:
            _check_state(float(t[k_fail]), x_bad)  # raises the reference path's error
    else:
        reset_controller(controller)  # a stateful controller starts from its state0
        if method == "rk4":
            xs, us = _rk4_loop(p, torque, x0, t, dt, push, zoh, period)
        else:
            xs, us = _adaptive_loop(p, torque, x0, t, dt, push, rtol, atol)
    info = {
        "controller": repr(controller),
        "method": method,
        "dt": float(dt),
        "zoh": bool(zoh),
        "push": None if push is None else [push.fx, push.fy, push.t_start, push.t_end],
        "torque_limit": None if torque_limit is None else lim,
    }
    if period > 1:
        info["control_period"] = period
    if state is not None and state.size:
        info["controller_state"] = state.tolist()  # the compiled engine's, at the end
    return Trajectory(t=t, x=xs, u=us, params=params, info=info)


def _rk4_loop(p, torque, x0, t, dt, push, zoh, period=1) -> tuple[np.ndarray, np.ndarray]:
    """:func:`simulate`'s reference RK4 loop: states (n + 1, 4) and torques (n + 1,) at the
    samples ``t``; the torque and the push held over each step (``zoh``) or the torque
    re-evaluated at every stage. The controller runs at the steps ``0, period, ...`` (its
    torque held in between; ``period > 1`` with ``zoh`` only)."""
    n = t.size - 1
    xs = np.empty((n + 1, 4))
    us = np.empty(n + 1)
    xs[0] = x0
    x = x0.copy()
    u = 0.0
    for k in range(n):
        tk = t[k]
        fx, fy = (0.0, 0.0) if push is None else push.force(tk)  # held over the step
        if k % period == 0:
            u = torque(tk, x)
        if zoh:
            x = np.array(rk4_hold_step(p, x[0], x[1], x[2], x[3], 0.0, u, fx, fy, dt))
        else:
            x = rk4_step_reevaluated(p, x, tk, dt, u, torque, fx, fy)
        us[k] = u
        _check_state(t[k + 1], x)
        xs[k + 1] = x
    us[n] = torque(t[n], xs[n]) if n % period == 0 else u
    return xs, us


def _adaptive_loop(p, torque, x0, t, dt, push, rtol, atol) -> tuple[np.ndarray, np.ndarray]:
    """:func:`simulate`'s ``adaptive`` method: ``solve_ivp`` (DOP853) segment by segment
    between the push's edges, sampled at ``t``; states (n + 1, 4) and torques (n + 1,)."""
    from scipy.integrate import solve_ivp  # lazily: keeps `import acrobot` fast

    n = t.size - 1
    xs = np.empty((n + 1, 4))
    us = np.empty(n + 1)
    xs[0] = x0

    def rhs(t: float, x: np.ndarray, u: float):
        fx, fy = (0.0, 0.0) if push is None else push.force(t)
        ddp, dda = _accel(p, x[0], x[1], x[2], x[3], u, fx, fy)
        return np.array([x[2], x[3], ddp, dda])

    edges = [0.0, float(t[-1])]
    if push is not None:
        edges += [e for e in (push.t_start, push.t_end) if 0.0 < e < t[-1]]
    edges = sorted(set(edges))
    x = x0.copy()

    def fun(tt, xx):
        _check_state(tt, xx)  # stop a blow-up at once, not after the segment
        return rhs(tt, xx, torque(tt, xx))

    for a, b in zip(edges[:-1], edges[1:], strict=True):
        # samples in (a, b]; the one at a is already set. Sample times within rounding
        # of an edge are clipped into the span, and the edge itself is always evaluated
        # so that the next segment starts from the state at b.
        sel = np.flatnonzero((t > a + 1e-9 * dt) & (t <= b + 1e-9 * dt))
        t_eval = np.clip(t[sel], a, b)
        if t_eval.size == 0 or t_eval[-1] < b:
            t_eval = np.append(t_eval, b)
        sol = solve_ivp(fun, (a, b), x, method="DOP853", t_eval=t_eval,
                        rtol=rtol, atol=atol)  # fmt: skip
        if sol.status != 0:
            t_fail = float(sol.t[-1]) if sol.t.size else a
            raise SimulationError(f"integrator failed ({sol.message})", t_fail, x)
        xs[sel] = sol.y.T[: sel.size]
        x = sol.y[:, -1].copy()
    for k in range(n + 1):
        us[k] = torque(t[k], xs[k])
    return xs, us
