r"""Balance controllers side by side on the same initial-condition set and plant.

:func:`compare_controllers` runs every controller from every row of one set of initial
states (the same plant, step, duration and :class:`~acrobot.criteria.ConvergenceCriterion`)
and returns a :class:`CompareResult`: per row and controller the outcome and its costs, and
per controller one summary line. :func:`compare_grid` does the same on a grid of initial
angles (θp × θa, endpoints **included**, at given initial rates) and keeps the grid, so that
:func:`acrobot.viz.compare.plot_compare_basins` can draw one basin map per controller.

Per row (compiled, :mod:`acrobot.batch.metrics`: the batch engine's RK4 + zero-order hold,
states identical to :func:`acrobot.batch.simulate_many`), with ``u_k`` the torque applied
over step ``k`` of ``dt`` and ``n`` steps:

- ``converged``, ``settle_time``: the criterion, exactly as ``simulate_many`` decides it;
- ``max_abs_torque``: ``max_k |u_k|`` over every sample [N m];
- ``effort``: ``∫ τa² dt = Σ_{k<n} u_k² dt`` [N² m² s];
- ``energy``: ``∫ |τa θ̇a| dt ≈ Σ_{k<n} |u_k (θa,k+1 − θa,k)|`` [J] (the torque is held over
  a step; exact unless θ̇a changes sign inside one);
- ``smoothness``: ``std(Δτ)``, the population standard deviation of the ``n`` differences of
  the ``n + 1`` sampled torques [N m];
- ``diverged``, ``helicopter`` (the unwrapped θa swept more than 2π).

Per controller (:attr:`CompareResult.totals`): the converged fraction over all rows, the
diverged count over all rows and the helicopter count over the rows that did not diverge (a
row is counted once: a runaway sweeps θa too, but it is a divergence), and over the
**converged rows only** (the
cost of getting there; a controller that converged nowhere gets NaN): the median and the
worst (largest) settle time, the largest ``max |τa|``, and the medians of effort, energy and
smoothness. Controllers without a compiled twin run through ``simulate_many`` with
recording, in row blocks, and the same sums are taken on the recorded trajectories.
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..batch import simulate_many
from ..batch.engine import BLOCK_ROWS, BLOCK_STEPS
from ..batch.metrics import run_metrics
from ..criteria import ConvergenceCriterion
from ..grids import Torus, axis_values
from ..integrate import steps
from ..kernels import controller_spec
from ..params import AcrobotParams
from ..records import Record
from ..simulate import RUNAWAY_RATE
from ..tables import markdown_table

__all__ = [
    "SUMMARY_COLUMNS",
    "ROW_METRICS",
    "CompareResult",
    "compare_controllers",
    "compare_grid",
    "grid_states",
]

#: Per-row arrays of a comparison, per controller.
ROW_METRICS = (
    "converged",
    "settle_time",
    "diverged",
    "helicopter",
    "max_abs_torque",
    "effort",
    "energy",
    "smoothness",
)

#: Summary columns: (key, header, unit, how it is aggregated).
SUMMARY_COLUMNS: tuple[tuple[str, str, str, str], ...] = (
    ("converged_fraction", "converged", "", "fraction of all rows"),
    ("settle_median", "median settle", "s", "median over converged rows"),
    ("settle_worst", "worst settle", "s", "max over converged rows"),
    ("max_abs_torque", "max |τa|", "N m", "max over converged rows"),
    ("effort", "effort ∫τ²dt", "N² m² s", "median over converged rows"),
    ("energy", "energy ∫|τθ̇a|dt", "J", "median over converged rows"),
    ("smoothness", "std(Δτ)", "N m", "median over converged rows"),
    ("diverged", "diverged", "", "count over all rows"),
    ("helicopter", "helicopter", "", "count over rows that did not diverge"),
)

#: Recorded samples per block of the Python fallback: bounds its memory (~40 B a sample).
_FALLBACK_SAMPLES = 5_000_000


@dataclass(repr=False)
class CompareResult(Record):
    """Outcome of :func:`compare_controllers`.

    Attributes
    ----------
    names : list of str
        Controller names, in the order given.
    x0s : ndarray, shape (N, 4)
        The initial states [rad, rad/s].
    rows : dict
        ``rows[name][metric]``: arrays of shape (N,) for every metric of :data:`ROW_METRICS`
        (``settle_time`` NaN where not converged).
    totals : list of dict
        One dict per controller: ``name`` and the keys of :data:`SUMMARY_COLUMNS`.
    params : AcrobotParams
        The plant.
    t_final, dt : float
        Duration and RK4 step [s].
    criterion : ConvergenceCriterion
    labels : dict
        ``labels[name]``: a description of each controller (its ``repr`` unless given).
    grid : dict or None
        For a grid set: ``theta_p_deg`` (n_p,), ``theta_a_deg`` (n_a,) [deg], ``rates``
        (θ̇p, θ̇a) [rad/s]; rows ordered θp-major (θa fastest).
    info : dict
        ``engine`` per controller (``"compiled"`` or ``"python"``), ``elapsed`` [s],
        ``precision`` of the compiled ones (``"exact"`` or ``"fast"``).
    """

    names: list[str]
    x0s: np.ndarray
    rows: dict[str, dict[str, np.ndarray]]
    totals: list[dict[str, Any]]
    params: AcrobotParams
    t_final: float
    dt: float
    criterion: ConvergenceCriterion
    labels: dict[str, str] = field(default_factory=dict)
    grid: dict[str, Any] | None = None
    info: dict[str, Any] = field(default_factory=dict)

    def __len__(self) -> int:
        return self.x0s.shape[0]

    # ---------------------------------------------------------------- formatting
    def _summary_lines(self) -> list[str]:
        lines = [self.describe()]
        for s in self.totals[:6]:
            lines.append(f"{s['name']}: converged {s['converged_fraction']:.1%}, diverged "
                         f"{s['diverged']}, settle median {s['settle_median']:.3g} s")  # fmt: skip
        return lines

    def describe(self) -> str:
        """One line: the set, the run and the criterion."""
        if self.grid is not None:
            g = self.grid
            p, a = g["theta_p_deg"], g["theta_a_deg"]
            where = (
                f"grid θp ∈ [{p[0]:g}, {p[-1]:g}]° × θa ∈ [{a[0]:g}, {a[-1]:g}]° "
                f"({len(p)} × {len(a)}), rates ({g['rates'][0]:g}, {g['rates'][1]:g}) rad/s"
            )
        else:
            where = f"{len(self)} initial states"
        kernel = ", fast SIMD kernel" if self.info.get("precision") == "fast" else ""
        return (
            f"{where}; t_final = {self.t_final:g} s, dt = {self.dt:g} s{kernel}; "
            f"converged = {self.criterion.describe()}"
        )

    def _cells(self, fmt: str = "text") -> tuple[list[str], list[list[str]]]:
        head = ["controller"]
        for _key, title, unit, _how in SUMMARY_COLUMNS:
            head.append(f"{title} [{unit}]" if unit else title)
        body = []
        for s in self.totals:
            line = [s["name"]]
            for key, *_ in SUMMARY_COLUMNS:
                line.append(_format(key, s[key]))
            body.append(line)
        return head, body

    def table(self) -> str:
        """The summary as an aligned plain-text table (for the terminal)."""
        head, body = self._cells()
        widths = [max(len(r[j]) for r in [head, *body]) for j in range(len(head))]
        lines = ["  ".join(c.ljust(w) if j == 0 else c.rjust(w)
                           for j, (c, w) in enumerate(zip(r, widths, strict=True)))
                 for r in [head, *body]]  # fmt: skip
        rule = "-" * len(lines[0])
        return "\n".join([lines[0], rule, *lines[1:]])

    def to_markdown(self) -> str:
        """The summary as a Markdown table, with the set and the aggregation stated."""
        head, body = self._cells()
        out = [
            f"Plant: {_plant_line(self.params)}. {self.describe()}.",
            "",
            markdown_table(head, body, numeric=True),
        ]
        out += ["", "Aggregation: " + "; ".join(
            f"{title}: {how}" for _k, title, _u, how in SUMMARY_COLUMNS) + "."]  # fmt: skip
        return "\n".join(out) + "\n"

    def to_csv(self) -> str:
        """The summary as CSV text: one row per controller, machine-readable column names
        (the keys of :data:`SUMMARY_COLUMNS`), full precision, ``nan`` for undefined."""
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(["controller", *(k for k, *_ in SUMMARY_COLUMNS)])
        for s in self.totals:
            w.writerow([s["name"], *(_csv_value(s[k]) for k, *_ in SUMMARY_COLUMNS)])
        return buf.getvalue()


def _plant_line(p: AcrobotParams) -> str:
    return (
        f"lp = {p.lp:g} m, la = {p.la:g} m, lcp = {p.lcp:g} m, lca = {p.lca:g} m, "
        f"mp = {p.mp:g} kg, ma = {p.ma:g} kg, Ip = {p.Ip:g}, Ia = {p.Ia:g} kg m², g = {p.g:g}"
    )


def _format(key: str, v: Any) -> str:
    if key in ("diverged", "helicopter"):
        return str(int(v))
    v = float(v)
    if math.isnan(v):
        return "—"
    if key == "converged_fraction":
        return f"{100 * v:.1f}%"
    if key.startswith("settle"):
        return f"{v:.2f}"
    return f"{v:.4g}"


def _csv_value(v: Any) -> str:
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    return repr(float(v))


# ----------------------------------------------------------------------- the runs
def _check_controllers(controllers: Mapping[str, Any]) -> dict[str, Any]:
    if not isinstance(controllers, Mapping) or not controllers:
        raise ValueError("controllers must be a non-empty mapping name -> controller")
    for name, c in controllers.items():
        if not isinstance(name, str) or not name:
            raise ValueError(f"controller names must be non-empty strings, got {name!r}")
        if c is not None and not callable(c):
            raise ValueError(f"controller {name!r} is not callable")
    return dict(controllers)


def _compiled_rows(params, spec, x0s, n, dt, crit, torque_limit, workers, precision) -> dict:
    # row blocks of about BLOCK_STEPS trajectory-steps: Ctrl-C is honoured between them
    block = max(1, min(BLOCK_ROWS, BLOCK_STEPS // (n + 1)))
    parts = []
    for b0 in range(0, x0s.shape[0], block):
        rows = x0s[b0 : b0 + block]
        parts.append(run_metrics(
            params.plant_array()[None, :],
            np.zeros(rows.shape[0], dtype=np.int64),
            [spec],
            np.zeros(rows.shape[0], dtype=np.int64),
            rows,
            n,
            dt,
            RUNAWAY_RATE,
            crit.angle_tol,
            crit.rate_tol,
            math.inf if torque_limit is None else float(torque_limit),
            workers,
            precision,
        ))  # fmt: skip
    out = {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}
    # convergence exactly as the batch engine decides it (BatchResult, from last_out)
    t = np.arange(n + 1) * dt
    diverged = out["k_fail"] >= 0
    last_out = out["last_out"]
    settle_all = t[np.clip(last_out + 1, 0, n)]
    converged = ~diverged & (last_out != n) & (t[-1] - settle_all >= crit.hold - 1e-12)
    span = out["tha_max"] - out["tha_min"]
    return {
        "converged": converged,
        "settle_time": np.where(converged, settle_all, np.nan),
        "diverged": diverged,
        "helicopter": span > 2.0 * math.pi,
        "max_abs_torque": out["max_abs_torque"],
        "effort": out["effort"],
        "energy": out["energy"],
        "smoothness": out["smoothness"],
    }


def _python_rows(params, ctrl, x0s, t_final, dt, crit, torque_limit, workers) -> dict:
    """``simulate_many`` with recording, in row blocks; the sums of the module docstring on
    the recorded trajectories (samples after a divergence are NaN and left out)."""
    rows = x0s.shape[0]
    n = steps(t_final, dt)
    block = max(1, _FALLBACK_SAMPLES // (n + 1))
    parts = []
    for b0 in range(0, rows, block):
        r = simulate_many(params, ctrl, x0s[b0 : b0 + block], t_final, dt, crit,
                          record_every=1, torque_limit=torque_limit, workers=workers)  # fmt: skip
        assert r.u is not None and r.x is not None  # recorded
        u, tha = r.u, r.x[:, :, 1]
        applied = u[:, :-1]
        step = np.diff(tha, axis=1)
        ok = np.isfinite(applied) & np.isfinite(step)
        effort = np.where(ok, applied**2, 0.0).sum(axis=1) * dt
        energy = np.where(ok, np.abs(applied * step), 0.0).sum(axis=1)
        smooth = np.array([np.std(np.diff(ui[np.isfinite(ui)])) if np.isfinite(ui).sum() > 1
                           else np.nan for ui in u])  # fmt: skip
        parts.append({
            "converged": r.converged, "settle_time": r.settle_time, "diverged": r.diverged,
            "helicopter": r.helicopter, "max_abs_torque": r.max_abs_torque,
            "effort": effort, "energy": energy, "smoothness": smooth,
        })  # fmt: skip
    return {k: np.concatenate([p[k] for p in parts]) for k in ROW_METRICS}


def _summarise(name: str, r: Mapping[str, np.ndarray]) -> dict[str, Any]:
    conv = np.asarray(r["converged"], dtype=bool)

    def over_converged(key: str, how) -> float:
        v = np.asarray(r[key], dtype=float)[conv]
        v = v[np.isfinite(v)]
        return float(how(v)) if v.size else math.nan

    return {
        "name": name,
        "converged_fraction": float(conv.mean()),
        "settle_median": over_converged("settle_time", np.median),
        "settle_worst": over_converged("settle_time", np.max),
        "max_abs_torque": over_converged("max_abs_torque", np.max),
        "effort": over_converged("effort", np.median),
        "energy": over_converged("energy", np.median),
        "smoothness": over_converged("smoothness", np.median),
        "diverged": int(np.sum(r["diverged"])),
        # a row that diverged is counted there only (its runaway θa range is no helicopter)
        "helicopter": int(
            np.sum(np.asarray(r["helicopter"], bool) & ~np.asarray(r["diverged"], bool))
        ),
    }


def compare_controllers(
    params: AcrobotParams,
    controllers: Mapping[str, Any],
    x0s: np.ndarray,
    t_final: float,
    dt: float = 1e-3,
    criterion: ConvergenceCriterion | None = None,
    *,
    torque_limit: float | None = None,
    workers: int | None = None,
    labels: Mapping[str, str] | None = None,
    grid: Mapping[str, Any] | None = None,
    precision: str = "exact",
) -> CompareResult:
    """Run every controller from every row of ``x0s`` on the plant ``params``.

    Parameters
    ----------
    params : AcrobotParams
        The plant (with its friction, if any); first, as in every entry point.
    controllers : mapping name -> controller
        Each a callable ``(t, x) -> τa`` [N m] (``None``: the passive plant). Built-in
        controllers run compiled; others through ``simulate_many`` with recording.
        Build them on the model the comparison is about (usually ``params`` itself).
    x0s : array_like, shape (N, 4)
        Initial states (θp, θa, θ̇p, θ̇a) [rad, rad/s].
    t_final, dt : float
        Duration and RK4 step [s].
    criterion : ConvergenceCriterion, optional
        Default ``ConvergenceCriterion()``.
    torque_limit : float, optional
        Clip every torque to ``[-limit, limit]`` [N m] (with a controller's own limit, the
        tighter wins).
    workers : int, optional
        numba threads (default all).
    labels : mapping name -> str, optional
        Descriptions of the controllers (default: their ``repr``).
    grid : mapping, optional
        Set by :func:`compare_grid`: the grid the rows come from.
    precision : {"exact", "fast"}
        The kernel of the compiled controllers (:func:`acrobot.batch.metrics.run_metrics`):
        ``"exact"`` (default) or ``"fast"``, the SIMD kernel (equal to rounding; a chaotic
        row's outcome may differ). ``info["precision"]`` and :meth:`CompareResult.describe`
        say which ran.

    Returns
    -------
    CompareResult

    Raises
    ------
    ValueError
        Empty or malformed controllers, bad ``x0s``, ``t_final``, ``dt``, limit or precision.
    """
    import time

    if precision not in ("exact", "fast"):
        raise ValueError(f"precision must be 'exact' or 'fast', got {precision!r}")

    if not isinstance(params, AcrobotParams):
        raise ValueError(
            f"params must be AcrobotParams, got {type(params).__name__} (the plant comes "
            "first: compare_controllers(params, controllers, x0s, t_final))"
        )
    ctrls = _check_controllers(controllers)
    crit = ConvergenceCriterion() if criterion is None else criterion
    if not isinstance(crit, ConvergenceCriterion):
        raise ValueError(f"criterion must be a ConvergenceCriterion, got {criterion!r}")
    try:
        x0s = np.array(x0s, dtype=np.float64)
    except (TypeError, ValueError) as e:
        raise ValueError(f"x0s must be numbers of shape (N, 4): {e}") from None
    if x0s.ndim != 2 or x0s.shape[1] != 4 or x0s.shape[0] < 1 or not np.isfinite(x0s).all():
        raise ValueError(f"x0s must be finite with shape (N, 4), N >= 1, got {x0s.shape}")
    t_final, dt = float(t_final), float(dt)
    if not (math.isfinite(t_final) and t_final > 0 and math.isfinite(dt) and dt > 0):
        raise ValueError(f"t_final and dt must be positive, got {t_final}, {dt}")
    n = steps(t_final, dt)
    if n < 1:
        raise ValueError(f"t_final = {t_final} is shorter than one step dt = {dt}")
    if torque_limit is not None and not float(torque_limit) > 0:
        raise ValueError(f"torque limit must be positive, got {torque_limit}")

    t0 = time.perf_counter()
    rows, engines = {}, {}
    for name, ctrl in ctrls.items():
        spec = controller_spec(ctrl)
        if spec is not None:
            rows[name] = _compiled_rows(params, spec, x0s, n, dt, crit, torque_limit, workers,
                                        precision)  # fmt: skip
            engines[name] = "compiled"
        else:
            rows[name] = _python_rows(params, ctrl, x0s, n * dt, dt, crit, torque_limit,
                                      workers)  # fmt: skip
            engines[name] = "python"
    elapsed = time.perf_counter() - t0
    names = list(ctrls)
    lab = {k: (labels or {}).get(k, repr(ctrls[k])) for k in names}
    return CompareResult(
        names=names,
        x0s=x0s,
        rows=rows,
        totals=[_summarise(k, rows[k]) for k in names],
        params=params,
        t_final=n * dt,
        dt=dt,
        criterion=crit,
        labels=lab,
        grid=None if grid is None else dict(grid),
        info={"engine": engines, "elapsed": elapsed, "precision": precision},
    )


def grid_states(
    thp_deg: Torus | tuple[float, float, int],
    tha_deg: Torus | tuple[float, float, int],
    rates: Sequence[float] = (0.0, 0.0),
) -> tuple[np.ndarray, dict[str, Any]]:
    """Initial states on a grid of angles, θp-major (θa fastest).

    Parameters
    ----------
    thp_deg, tha_deg : (lo, hi, n) or Torus
        ``n`` points over ``[lo, hi]`` [deg], both ends included (``n = 1``: ``lo == hi``;
        the package's grid convention, :mod:`acrobot.grids`), or the whole turn by name,
        :func:`acrobot.grids.torus` (the duplicate end excluded).
    rates : (θ̇p, θ̇a)
        Initial rates of every point [rad/s].

    Returns
    -------
    x0s : ndarray, shape (n_p n_a, 4)
    grid : dict
        ``theta_p_deg``, ``theta_a_deg`` (the axis values), ``rates``.
    """
    p = axis_values(thp_deg, "thp_deg")
    a = axis_values(tha_deg, "tha_deg")
    try:
        r = tuple(float(v) for v in rates)
    except (TypeError, ValueError):
        raise ValueError(f"rates must be two numbers (θ̇p, θ̇a), got {rates!r}") from None
    if len(r) != 2 or not all(math.isfinite(v) for v in r):
        raise ValueError(f"rates must be two finite numbers (θ̇p, θ̇a), got {rates!r}")
    pp, aa = np.meshgrid(np.radians(p), np.radians(a), indexing="ij")
    x0s = np.column_stack([pp.ravel(), aa.ravel(), np.full(pp.size, r[0]),
                           np.full(pp.size, r[1])])  # fmt: skip
    return x0s, {"theta_p_deg": p, "theta_a_deg": a, "rates": r}


def compare_grid(
    params: AcrobotParams,
    controllers: Mapping[str, Any],
    *,
    thp_deg: Torus | tuple[float, float, int] = (-30.0, 30.0, 7),
    tha_deg: Torus | tuple[float, float, int] = (-30.0, 30.0, 7),
    rates: Sequence[float] = (0.0, 0.0),
    t_final: float = 20.0,
    dt: float = 1e-3,
    criterion: ConvergenceCriterion | None = None,
    torque_limit: float | None = None,
    workers: int | None = None,
    labels: Mapping[str, str] | None = None,
    precision: str = "exact",
) -> CompareResult:
    """:func:`compare_controllers` on the grid of :func:`grid_states` (kept in the result,
    for :func:`acrobot.viz.compare.plot_compare_basins`). Defaults: θp, θa in [-30, 30]° at
    7 × 7 points (both ends included, :mod:`acrobot.grids`), at rest (``rates`` (θ̇p, θ̇a)
    [rad/s]), 20 s; everything after the controllers is keyword-only."""
    if not isinstance(params, AcrobotParams):
        raise ValueError(
            f"params must be AcrobotParams, got {type(params).__name__} (the plant comes "
            "first: compare_grid(params, controllers, thp_deg=..., tha_deg=...))"
        )
    x0s, grid = grid_states(thp_deg, tha_deg, rates)
    return compare_controllers(params, controllers, x0s, t_final, dt, criterion,
                               torque_limit=torque_limit, workers=workers, labels=labels,
                               grid=grid, precision=precision)  # fmt: skip
