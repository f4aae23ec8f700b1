r"""The paper reproduced from nothing: every figure and number of ``docs/reproduction``.

:func:`reproduce` runs every section below and writes ``DIR/reproduction.md`` with the
figures (PNG) beside it; ``acrobot reproduce [--out DIR] [--quick]`` is its command line.
Each section is one function ``section_<name>(cfg, params, ...) -> Section`` that computes
its data, draws its figures and renders its Markdown from that data alone, so that every
number in the report comes out of this module (none is typed by hand) and a section can be
recomputed and compared with the report (``tests/test_reproduce.py`` does).

Sections
--------
- :func:`section_tune`: the gains :func:`~acrobot.analysis.tune.tune_gains` finds for the
  whole range of initial states (used by the basin sections as "tuned").
- :func:`section_fig2`: the paper's Fig. 2 (gains 200, 100, 0, 100 from θp = 28°), its two
  dominant frequencies and the decay of its slow envelope.
- :func:`section_fig3`, :func:`section_fig4`: the paper's Figs. 3 and 4 (printed gains).
- :func:`section_model`: structural claims of sec. II (τa = 0 at upright, eq. 17, the
  singularities of (16), the coupling Mpa, the printed C coefficients, linearisation).
- :func:`section_denominator`: ``A + Mp P`` of eq. (25) over the whole state space.
- :func:`section_rest`, :func:`section_velocity`, :func:`section_horizon`,
  :func:`section_line`: the claim "from any initial angular position or velocity", with basin
  maps (:func:`~acrobot.analysis.basin.basin_map` machinery, resumable Zarr stores under
  ``DIR/stores``) judged by several criteria, the helicopter region and the θp > 60° remark.
- :func:`section_signs`: the 16 sign patterns of the printed gains (does a claim hold with
  another gain sign?).
- :func:`section_pendulum`: the classic Kapitza pendulum, three methods against the textbook.
- :func:`section_kapitza`: the effective potentials of the Fig. 2 run and the Kapitza
  prediction against convergence over a grid.
- :func:`section_claims`: every claim of the paper's sections II-IV, tested, in one table.

Criteria
--------
Whether a run "balances" is judged over a *window* of samples (every RK4 sample in it), by
:data:`CRITERIA`: the project's joint criterion (:class:`~acrobot.criteria.
ConvergenceCriterion`, 2° and 0.05 rad/s) and a loose one (5°, 0.2 rad/s); a CoM criterion
(θs within 2° of upright and rs within 2 cm of r_des); and the CoM angle alone (θs within 2°
or 5°, rs free: the CoM is balanced while the body may fold or the elbow spin). For a basin
map of horizon T the window is ``[T, T + hold]``: each run is continued from its state at T
(:func:`tail_pass`; the closed loop is autonomous, so this is the same trajectory), which
keeps the stored maps of :mod:`acrobot.analysis.basin` usable as they are. The map's own flag
(window ``[T - hold, T]``) is reported beside it.
"""

from __future__ import annotations

import itertools
import math
import shutil
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .. import __version__
from .._jit import jit
from ..com import _sip, com_jacobian, sip_apo, sip_state
from ..controllers import PAPER_GAINS, ComSip
from ..controllers.com_sip import _comsip
from ..criteria import ConvergenceCriterion
from ..dynamics import forward_dynamics, mass_matrix
from ..params import AcrobotParams
from ..simulate import Push, Trajectory, simulate
from .basin import basin_dataset, basin_sweep, engine_digest, run_basin

__all__ = [
    "ReproConfig",
    "Section",
    "ReproductionResult",
    "CRITERIA",
    "VARIANT_NAMES",
    "FIG2_GAINS",
    "window_flags",
    "tail_pass",
    "linear_eigs",
    "section_tune",
    "section_fig2",
    "section_fig3",
    "section_fig4",
    "section_model",
    "section_denominator",
    "section_rest",
    "section_velocity",
    "section_horizon",
    "section_line",
    "section_signs",
    "section_pendulum",
    "section_kapitza",
    "section_claims",
    "reproduce",
    "REPORT_NAME",
]

#: Name of the report written into the output directory.
REPORT_NAME = "reproduction.md"
#: The two readings of E and G (docs/reading.md).
VARIANT_NAMES: tuple[str, str] = ("literal", "consistent")
#: The gains of the paper's Fig. 2 (end of sec. II).
FIG2_GAINS: tuple[float, float, float, float] = (200.0, 100.0, 0.0, 100.0)
#: Initial state of the paper's Fig. 3 [deg, deg/s].
FIG3_X0_DEG: tuple[float, float, float, float] = (10.0, -35.0, 0.0, 0.0)
#: Fig. 4's disturbance: 5 N at the tip, horizontal (+x: docs/reading.md, defect 6), for 3 s.
FIG4_PUSH = Push(5.0, 0.0, 0.0, 3.0)

#: Window criteria: name -> (one-line description, kind, angle bound [deg], second bound).
#: "joint": both wrapped joint angles below the angle bound and both joint rates below the
#: second bound [rad/s] (the box of ConvergenceCriterion); "com": |θs| below the angle bound
#: and |rs - r_des| below the second bound [m]; "angle": |θs| below the angle bound only.
CRITERIA: dict[str, tuple[str, str, float, float]] = {
    "joint_2": ("joint: |θp|,|θa| < 2°, |θ̇p|,|θ̇a| < 0.05 rad/s", "joint", 2.0, 0.05),
    "joint_5": ("joint, loose: |θp|,|θa| < 5°, |θ̇p|,|θ̇a| < 0.2 rad/s", "joint", 5.0, 0.2),
    "com_2": ("CoM: |θs| < 2° and |rs − r_des| < 2 cm", "com", 2.0, 0.02),
    "ths_2": ("CoM angle: |θs| < 2° (rs free)", "angle", 2.0, math.nan),
    "ths_5": ("CoM angle: |θs| < 5° (rs free)", "angle", 5.0, math.nan),
}
#: Short column labels of the criteria in the tables.
CRITERION_LABELS = {
    "joint_2": "joint 2°",
    "joint_5": "joint 5°",
    "com_2": "CoM 2°/2 cm",
    "ths_2": "θs 2°",
    "ths_5": "θs 5°",
}
_TWO_PI = 2.0 * math.pi
#: Rows recorded at once by :func:`tail_pass` (memory: rows × (hold/dt + 1) × 40 bytes).
_TAIL_BLOCK = 512
#: Figure resolution [dots per inch]: the PNGs are committed, keep them small.
_DPI = 100


# ============================================================================ configuration
@dataclass(frozen=True)
class ReproConfig:
    """Sizes, horizons and steps of a reproduction run (every field is printed in the report).

    Attributes
    ----------
    quick : bool
        The CI run (coarse grids, short horizons) rather than the full one.
    dt : float
        RK4 step of every closed-loop run but Fig. 2 [s] (zero-order hold).
    hold : float
        Length of the judging window of the criteria [s].
    rest_n, rest_t : int, float
        Points per angle of the at-rest basin maps over [-180°, 180°), and their horizon [s].
    vel_n, velocities, vel_t
        Grid of the velocity slices, the slices (θ̇p, θ̇a) [rad/s], horizon [s]. The slices of
        the opposite velocities are their mirror images (the closed loop is odd in the state).
    mirror_n
        Grid of the check of that symmetry (every criterion, the first slice and its opposite).
    horizons, horizon_step
        Horizons [s] of the horizon study, on every ``horizon_step``-th point of the at-rest
        grid (the first horizon is taken from the at-rest maps when it equals ``rest_t``).
    line_n
        Points of the θp line (θa = 0, at rest) over [-180°, 180°).
    tune_states, tune_budget, tune_t, tune_seed
        Design set (random states over the whole angle range, rates within ±3 rad/s), trials,
        horizon [s] and seed of :func:`~acrobot.analysis.tune.tune_gains`.
    sign_n
        Grid (at rest) of the sign study.
    kapitza_n, kapitza_t
        Grid (at rest) and horizon [s] of the Kapitza prediction-vs-convergence matrix.
    fig2_t, fig2_dt, fig2_record
        Fig. 2 run: duration [s], RK4 step [s], decimation of the record.
    fig3_t, fig4_t
        Durations of the Fig. 3 and Fig. 4 runs [s].
    den_n, den_samples
        Grid of the denominator map (points per angle) and random states of its velocity check.
    check_samples
        Random states of the structural checks (eq. 17, printed C coefficients).
    pendulum_ratios, pendulum_sim_ratios
        ``a/l`` of the Kapitza-pendulum thresholds (Floquet and effective; simulation).
    chart_ratios, chart_omegas
        Grid of the Floquet stability chart: ``a/l`` points and ``ω`` points [rad/s].
    chunk_rows
        Rows per chunk of the basin stores.
    workers
        numba threads (None: all).
    """

    quick: bool = False
    dt: float = 1e-3
    hold: float = 2.0
    rest_n: int = 73
    rest_t: float = 30.0
    vel_n: int = 25
    velocities: tuple[tuple[float, float], ...] = ((1.0, 0.0), (3.0, 0.0), (0.0, 1.0), (0.0, 3.0))
    mirror_n: int = 9
    vel_t: float = 30.0
    horizons: tuple[float, ...] = (30.0, 60.0, 120.0)
    horizon_step: int = 4
    line_n: int = 144
    tune_states: int = 32
    tune_budget: int = 48
    tune_t: float = 20.0
    tune_seed: int = 0
    sign_n: int = 9
    kapitza_n: int = 7
    kapitza_t: float = 30.0
    fig2_t: float = 30.0
    fig2_dt: float = 1e-4
    fig2_record: int = 10
    fig3_t: float = 30.0
    fig4_t: float = 30.0
    den_n: int = 721
    den_samples: int = 2000
    check_samples: int = 500
    pendulum_ratios: tuple[float, ...] = (0.01, 0.02, 0.03, 0.05, 0.07, 0.1, 0.15, 0.2, 0.3, 0.4)
    pendulum_sim_ratios: tuple[float, ...] = (0.01, 0.02, 0.05, 0.1, 0.2, 0.3, 0.4)
    chart_ratios: int = 60
    chart_omegas: int = 160
    chunk_rows: int = 256
    workers: int | None = None

    @classmethod
    def full(cls) -> ReproConfig:
        """The configuration of the committed ``docs/reproduction`` (about 20 min on 2 cores)."""
        return cls()

    @classmethod
    def quick_run(cls) -> ReproConfig:
        """The CI configuration: every section, coarse grids, short horizons (< 3 min)."""
        return cls(
            quick=True,
            rest_n=9,
            rest_t=10.0,
            vel_n=5,
            vel_t=10.0,
            mirror_n=3,
            horizons=(10.0, 20.0, 40.0),
            horizon_step=2,
            line_n=24,
            tune_states=8,
            tune_budget=6,
            tune_t=5.0,
            sign_n=3,
            kapitza_n=2,
            kapitza_t=10.0,
            fig2_t=10.0,
            fig3_t=10.0,
            fig4_t=10.0,
            den_n=181,
            den_samples=200,
            check_samples=50,
            pendulum_ratios=(0.05, 0.1, 0.2),
            pendulum_sim_ratios=(0.1, 0.2),
            chart_ratios=20,
            chart_omegas=40,
            chunk_rows=64,
        )

    def rows(self) -> list[tuple[str, str]]:
        """(setting, value) rows of the configuration table."""
        d = asdict(self)
        out = []
        for k, v in d.items():
            if isinstance(v, tuple):
                v = ", ".join(
                    "(" + ", ".join(f"{a:g}" for a in x) + ")" if isinstance(x, tuple) else f"{x:g}"
                    for x in v
                )
            elif isinstance(v, float):
                v = f"{v:g}"
            out.append((k, str(v)))
        return out


@dataclass
class Section:
    """One section of the report.

    Attributes
    ----------
    key : str
        Identifier (also the prefix of its figure files).
    title : str
        Heading.
    markdown : str
        Body (tables and figure links), rendered from ``data`` alone.
    figures : dict of str to Figure
        PNG file name -> matplotlib figure.
    data : dict
        The numbers behind the body (for the claims table and the tests).
    elapsed : float
        Wall time of the section [s] (set by :func:`reproduce`).
    """

    key: str
    title: str
    markdown: str
    figures: dict[str, Any] = field(default_factory=dict)
    data: dict[str, Any] = field(default_factory=dict)
    elapsed: float = math.nan


@dataclass
class ReproductionResult:
    """Outcome of :func:`reproduce`: the report path, the sections in order, the configuration."""

    report: Path
    sections: list[Section]
    config: ReproConfig
    elapsed: float

    def section(self, key: str) -> Section:
        """The section called ``key``."""
        for s in self.sections:
            if s.key == key:
                return s
        raise KeyError(key)


# ============================================================================ formatting
def _cell(value: Any) -> str:
    return str(value).replace("|", "\\|").replace("\n", " ")


def _table(headers: Sequence[str], rows: Sequence[Sequence[Any]]) -> str:
    """A Markdown table (pipes inside cells escaped)."""
    lines = ["| " + " | ".join(_cell(h) for h in headers) + " |"]
    lines.append("|" + "|".join("---" for _ in headers) + "|")
    for r in rows:
        lines.append("| " + " | ".join(_cell(c) for c in r) + " |")
    return "\n".join(lines)


def _g(x: float, digits: int = 3) -> str:
    """``x`` with ``digits`` significant digits (``nan`` as "–")."""
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "–" if x is None or math.isnan(x) else ("∞" if x > 0 else "−∞")
    return f"{x:.{digits}g}"


def _pct(frac: float) -> str:
    return "–" if not math.isfinite(frac) else f"{100.0 * frac:.1f} %"


def _pct3(frac: float) -> str:
    """A fraction in percent with 3 significant digits (small errors)."""
    return "–" if not math.isfinite(frac) else f"{100.0 * frac:.3g} %"


def _deg(rad: float, digits: int = 3) -> str:
    return _g(math.degrees(rad), digits) + "°" if math.isfinite(rad) else "–"


def _gains(g: Sequence[float]) -> str:
    return "(" + ", ".join(f"{v:g}" for v in g) + ")"


def _yes(b: bool) -> str:
    return "yes" if b else "no"


def _figure(name: str, caption: str) -> str:
    return f"![{caption}]({name})\n\n*{caption}*"


# ============================================================================ window criteria
@jit
def _polar_rows(p, x):
    """θs [rad] and rs [m] of each row of ``x`` (shape (m, 4)), eq. (10)-(15)."""
    m = x.shape[0]
    ths = np.empty(m)
    rs = np.empty(m)
    for i in range(m):
        s = _sip(p, x[i, 0], x[i, 1], x[i, 2], x[i, 3])  # (10)-(17)
        ths[i] = s[0]
        rs[i] = s[1]
    return ths, rs


def _polar(params: AcrobotParams, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """θs, rs of states of shape (..., 4) (NaN rows give NaN)."""
    flat = np.ascontiguousarray(np.asarray(x, dtype=float).reshape(-1, 4))
    ths, rs = _polar_rows(params.as_array(), flat)
    shape = np.shape(x)[:-1]
    return ths.reshape(shape), rs.reshape(shape)


def window_flags(params: AcrobotParams, x: np.ndarray, r_des: float) -> dict[str, np.ndarray]:
    """Every criterion of :data:`CRITERIA` over windows of samples, and window statistics.

    Parameters
    ----------
    params : AcrobotParams
        The plant (for θs and rs).
    x : ndarray, shape (..., n, 4)
        The samples of each window [rad, rad/s]; a non-finite sample fails every criterion.
    r_des : float
        Desired CoM radius [m].

    Returns
    -------
    dict
        For each criterion name a bool array of shape (...) (True: inside at every sample);
        ``spin`` (θa swept more than 2π within the window), ``ths_max`` (largest |θs|
        [rad]), ``rs_min``, ``rs_max`` [m], ``tha_min``, ``tha_max`` [rad] (unwrapped),
        ``rate_max`` (largest joint rate [rad/s]), arrays of shape (...).
    """
    x = np.asarray(x, dtype=float)
    ths, rs = _polar(params, x)
    finite = np.all(np.isfinite(x), axis=(-1, -2))
    out: dict[str, np.ndarray] = {}
    for name, (_, kind, ang, second) in CRITERIA.items():
        if kind == "joint":
            inside = ConvergenceCriterion(ang, second).inside(x)
        elif kind == "com":
            inside = (np.abs(ths) < math.radians(ang)) & (np.abs(rs - r_des) < second)
        else:
            inside = np.abs(ths) < math.radians(ang)
        out[name] = np.all(inside, axis=-1) & finite
    with np.errstate(invalid="ignore"):
        tha = x[..., 1]
        out["tha_min"] = np.min(tha, axis=-1)
        out["tha_max"] = np.max(tha, axis=-1)
        out["spin"] = (out["tha_max"] - out["tha_min"] > _TWO_PI) & finite
        out["ths_max"] = np.max(np.abs(ths), axis=-1)
        out["rs_min"] = np.min(rs, axis=-1)
        out["rs_max"] = np.max(rs, axis=-1)
        out["rate_max"] = np.max(np.abs(x[..., 2:]), axis=(-1, -2))
    return out


def tail_pass(
    params: AcrobotParams,
    controller: Any,
    x_start: np.ndarray,
    valid: np.ndarray,
    hold: float,
    dt: float,
    r_des: float,
    workers: int | None = None,
) -> dict[str, np.ndarray]:
    """Continue each run from ``x_start`` for ``hold`` seconds and judge that window.

    The closed loop is autonomous (no push, a time-invariant controller), so continuing from
    the state at T gives exactly the samples of ``[T, T + hold]`` of a longer run.

    Parameters
    ----------
    params : AcrobotParams
    controller : Controller with ``kernel_spec``
    x_start : ndarray, shape (N, 4)
        States at T [rad, rad/s].
    valid : ndarray of bool, shape (N,)
        Rows to continue (others, e.g. diverged runs, fail every criterion).
    hold, dt : float
        Window length and RK4 step [s].
    r_des : float
        Desired CoM radius [m].
    workers : int, optional
        numba threads.

    Returns
    -------
    dict
        :func:`window_flags` of every row (NaN statistics for the rows not continued), and
        ``diverged`` (the continuation diverged).
    """
    from ..batch import simulate_many

    x_start = np.asarray(x_start, dtype=float)
    n = x_start.shape[0]
    ok = np.asarray(valid, dtype=bool) & np.all(np.isfinite(x_start), axis=1)
    out: dict[str, np.ndarray] = {name: np.zeros(n, dtype=bool) for name in CRITERIA}
    for k in ("spin", "diverged"):
        out[k] = np.zeros(n, dtype=bool)
    for k in ("ths_max", "rs_min", "rs_max", "tha_min", "tha_max", "rate_max"):
        out[k] = np.full(n, np.nan)
    rows = np.flatnonzero(ok)
    for b0 in range(0, rows.size, _TAIL_BLOCK):
        idx = rows[b0 : b0 + _TAIL_BLOCK]
        res = simulate_many(
            params, controller, x_start[idx], hold, dt, record_every=1, workers=workers
        )
        flags = window_flags(params, res.x, r_des)
        for k, v in flags.items():
            out[k][idx] = v
        out["diverged"][idx] = res.diverged
    return out


def _trajectory_flags(traj: Trajectory, hold: float, r_des: float) -> dict[str, Any]:
    """:func:`window_flags` over the last ``hold`` seconds of a trajectory (scalars)."""
    sel = traj.t >= traj.t[-1] - hold - 1e-9
    flags = window_flags(traj.params, traj.x[sel][None], r_des)
    return {k: (bool(v[0]) if v.dtype == bool else float(v[0])) for k, v in flags.items()}


# ============================================================================ helpers
def _controller(params: AcrobotParams, gains: Sequence[float], variant: str) -> ComSip:
    return ComSip(params, gains=tuple(float(g) for g in gains), variant=variant)


def _angle_axis(n: int) -> tuple[float, float, int]:
    return (-180.0, 180.0, int(n))


def _new_figure(**kwargs: Any):
    from ..viz.plots import new_figure

    return new_figure(**kwargs)


@dataclass
class BasinRun:
    """A basin map (xarray Dataset of :func:`~acrobot.analysis.basin.basin_map`) and the
    :func:`tail_pass` judgement of the window that follows its horizon, shaped like the grid
    ``(velocity, theta_p, theta_a)``."""

    ds: Any
    tail: dict[str, np.ndarray]
    label: str

    def fraction(self, name: str, velocity: int | None = None) -> float:
        """Fraction of the grid (or of one velocity slice) where ``name`` holds."""
        a = self.tail[name] if name in self.tail else np.asarray(self.ds[name].values)
        if velocity is not None:
            a = a[velocity]
        return float(np.mean(a))


def _store_path(stores: Path | None, label: str, config_hash: str) -> Path | None:
    """``stores/<label>-<hash>.zarr``; stores of the same label and another hash are removed."""
    if stores is None:
        return None
    stores.mkdir(parents=True, exist_ok=True)
    path = stores / f"{label}-{config_hash[:12]}.zarr"
    for old in stores.glob(f"{label}-*.zarr"):
        if old != path and old.is_dir() and len(old.name) == len(path.name):
            shutil.rmtree(old, ignore_errors=True)
    return path


def _basin(
    cfg: ReproConfig,
    params: AcrobotParams,
    ctrl: ComSip,
    label: str,
    thp: tuple[float, float, int],
    tha: tuple[float, float, int],
    velocities: Sequence[Sequence[float]],
    t_final: float,
    stores: Path | None,
) -> BasinRun:
    """One basin map (resumable store) and the judgement of the window after its horizon."""
    sweep = basin_sweep(params, ctrl, thp, tha, velocities, t_final, cfg.dt)
    store = _store_path(stores, label, sweep.config_hash)
    result = run_basin(
        sweep, store=store, chunk_rows=cfg.chunk_rows, progress=False, workers=cfg.workers
    )
    ds = basin_dataset(sweep, result.data)
    shape = ds["converged"].shape
    x_end = np.asarray(ds["x_final"].values).reshape(-1, 4)
    valid = ~np.asarray(ds["diverged"].values).reshape(-1)
    tail = tail_pass(params, ctrl, x_end, valid, cfg.hold, cfg.dt, ctrl.r_des, cfg.workers)
    tail = {k: v.reshape(shape) for k, v in tail.items()}
    return BasinRun(ds=ds, tail=tail, label=label)


def _categories(run: BasinRun) -> np.ndarray:
    """Per grid point: 0 diverged, 1 joint 2°, 2 CoM 2°/2 cm, 3 θs 2° only, 4 none."""
    t = run.tail
    div = np.asarray(run.ds["diverged"].values) | t["diverged"]
    cat = np.full(div.shape, 4, dtype=int)
    cat[t["ths_2"]] = 3
    cat[t["com_2"]] = 2
    cat[t["joint_2"]] = 1
    cat[div] = 0
    return cat


_CATEGORY_COLOURS = ("#7f0000", "#1a9641", "#2c7bb6", "#abd9e9", "0.82")
_CATEGORY_NAMES = (
    "diverged",
    "joint 2° (converged)",
    "CoM 2°/2 cm",
    "θs 2° only (rs free)",
    "none of these",
)


def _plot_category_panels(panels: list[tuple[str, BasinRun, int]], ncols: int, title: str):
    """Category maps (:func:`_categories`) of basin slices, helicopter runs dotted.

    ``panels``: (panel title, run, velocity index).
    """
    from matplotlib.colors import BoundaryNorm, ListedColormap
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    nrows = -(-len(panels) // ncols)
    fig = _new_figure(figsize=(3.3 * ncols + 0.4, 3.2 * nrows + 0.9), layout="constrained")
    axes = np.atleast_1d(fig.subplots(nrows, ncols, squeeze=False)).ravel()
    cmap = ListedColormap(_CATEGORY_COLOURS)
    norm = BoundaryNorm(np.arange(-0.5, 5.0, 1.0), cmap.N)
    for ax, (name, run, k) in zip(axes, panels, strict=False):
        thp = np.asarray(run.ds["theta_p"].values)
        tha = np.asarray(run.ds["theta_a"].values)
        step_p = thp[1] - thp[0] if thp.size > 1 else 360.0
        step_a = tha[1] - tha[0] if tha.size > 1 else 360.0
        xe = np.concatenate([thp - step_p / 2, [thp[-1] + step_p / 2]])
        ye = np.concatenate([tha - step_a / 2, [tha[-1] + step_a / 2]])
        cat = _categories(run)[k]
        ax.pcolormesh(xe, ye, cat.T, cmap=cmap, norm=norm)
        heli = np.asarray(run.ds["helicopter"].values)[k]
        # mark the minority (most runs helicopter): black dots = helicopter, white = not
        xp, ya = np.meshgrid(thp, tha, indexing="ij")
        ms = max(0.6, min(3.0, 90.0 / max(thp.size, 1)))
        if heli.mean() <= 0.5:
            ax.plot(xp[heli], ya[heli], ".", color="k", ms=ms, ls="none")
        else:
            ax.plot(xp[~heli], ya[~heli], "o", mfc="w", mec="k", mew=0.3, ms=ms, ls="none")
        ax.set_title(name, fontsize=8)
        ax.set_xlabel("initial θp [deg]", fontsize=8)
        ax.set_ylabel("initial θa [deg]", fontsize=8)
        ax.tick_params(labelsize=7)
        ax.set_aspect("equal")
    for ax in axes[len(panels) :]:
        ax.set_visible(False)
    handles = [
        Patch(color=c, label=n) for c, n in zip(_CATEGORY_COLOURS, _CATEGORY_NAMES, strict=True)
    ]
    handles.append(
        Line2D([], [], marker=".", color="k", ls="none", label="helicopter (elbow swept > 2π)")
    )
    handles.append(
        Line2D(
            [],
            [],
            marker="o",
            mfc="w",
            mec="k",
            ls="none",
            label="no helicopter (panels where most runs helicopter)",
        )
    )
    fig.legend(handles=handles, loc="outside lower center", ncols=3, fontsize=7)
    fig.suptitle(title, fontsize=9)
    return fig


# ============================================================================ tune
def _tune_design(cfg: ReproConfig) -> np.ndarray:
    from .tune import design_set

    rate = math.degrees(3.0)  # ±3 rad/s, in the deg/s of design_set
    return design_set(
        "random",
        (-180.0, 180.0),
        (-180.0, 180.0),
        (-rate, rate),
        (-rate, rate),
        n=cfg.tune_states,
        seed=cfg.tune_seed,
    )


def section_tune(cfg: ReproConfig, params: AcrobotParams, stores: Path | None = None) -> Section:
    """The gains :func:`~acrobot.analysis.tune.tune_gains` finds over the whole range.

    Design set: ``cfg.tune_states`` random states, θp, θa over [-180°, 180°], rates within
    ±3 rad/s (seed ``cfg.tune_seed``); ``cfg.tune_budget`` trials of ``cfg.tune_t`` s, the
    project's default criterion, the printed gains as the reference trial. One study per
    variant, kept (resumable) in ``stores/tune-<variant>-<hash>.db`` when ``stores`` is given.
    """
    import hashlib
    import json

    from .tune import tune_gains

    x0s = _tune_design(cfg)
    results = {}
    for variant in VARIANT_NAMES:
        storage = None
        if stores is not None:
            stores.mkdir(parents=True, exist_ok=True)
            key = json.dumps(
                [
                    variant,
                    x0s.tolist(),
                    cfg.tune_t,
                    cfg.dt,
                    cfg.tune_seed,
                    params.to_dict(),
                    engine_digest(),
                ]
            )
            h = hashlib.sha256(key.encode()).hexdigest()[:12]
            for old in stores.glob(f"tune-{variant}-*.db"):
                if old.name != f"tune-{variant}-{h}.db":
                    old.unlink(missing_ok=True)
            storage = f"sqlite:///{(stores / f'tune-{variant}-{h}.db').resolve()}"
        results[variant] = tune_gains(
            params,
            x0s,
            cfg.tune_budget,
            seed=cfg.tune_seed,
            variant=variant,
            t_final=cfg.tune_t,
            dt=cfg.dt,
            storage=storage,
            study_name=f"reproduce-{variant}",
        )
    rows = []
    data: dict[str, Any] = {"gains": {}, "design": x0s, "results": {}}
    for variant, r in results.items():
        ref = r.reference or {}
        positive = int(np.sum(r.history["fraction"] > 0))
        rows.append(
            [
                variant,
                _gains(r.gains),
                f"{r.converged}/{r.n_states}",
                _g(r.mean_settle),
                _g(r.max_torque, 4),
                f"{ref.get('converged', 0)}/{r.n_states}",
                _g(ref.get("max_torque", math.nan), 4),
                f"{positive}/{r.n_trials}",
            ]
        )
        data["gains"][variant] = tuple(r.gains)
        data["results"][variant] = {
            "gains": tuple(r.gains),
            "converged": r.converged,
            "n": r.n_states,
            "positive_trials": positive,
            "n_trials": r.n_trials,
            "max_torque": r.max_torque,
            "ref_converged": ref.get("converged", 0),
        }
    crit = ConvergenceCriterion()
    body = [
        f"`tune_gains` (Optuna TPE, seed {cfg.tune_seed}, {cfg.tune_budget} trials per variant, "
        f"the printed gains {_gains(PAPER_GAINS)} enqueued as trial 0, every gain searched "
        "over ±2000 in both signs) on a design set of "
        f"{x0s.shape[0]} random initial states (θp, θa uniform over [−180°, 180°], θ̇p, θ̇a "
        f"uniform over ±3 rad/s, seed {cfg.tune_seed}), each run {cfg.tune_t:g} s at dt = "
        f"{cfg.dt:g} s, judged by the project's criterion ({crit.describe()}). Its objective "
        "ranks gain sets by the number of converged states, then mean settle time, then peak "
        "torque: when no trial converges anywhere, the 'best' gains are merely those of the "
        "lowest peak torque."
        + "".join(
            f" **{v}: {r['positive_trials']} of {r['n_trials']} trials converged from any "
            "design state"
            + (
                ", so its 'tuned' gains only minimise the peak torque.**"
                if r["positive_trials"] == 0
                else ".**"
            )
            for v, r in data["results"].items()
        ),
        "",
        _table(
            [
                "variant",
                "best gains (Kpθ, Kdθ, Kpr, Kdr)",
                "converged",
                "mean settle [s]",
                "peak torque [N m]",
                "printed gains: converged",
                "printed: peak torque [N m]",
                "trials converging anywhere",
            ],
            rows,
        ),
    ]
    figures = {}
    try:
        from ..viz.tune import plot_history

        fig = _new_figure(figsize=(10, 3.6), layout="constrained")
        axes = fig.subplots(1, 2)
        for ax, (variant, r) in zip(axes, results.items(), strict=True):
            plot_history(r, ax=ax)
            ax.set_title(f"{variant}: converged fraction per trial", fontsize=9)
        figures["tune_history.png"] = fig
        body += ["", _figure("tune_history.png", "Gain search: converged fraction per trial.")]
    except ImportError:  # pragma: no cover - the viz module is part of the package
        pass
    return Section("tune", "Gains tuned for the whole range", "\n".join(body), figures, data)


# ============================================================================ Fig. 2
def section_fig2(cfg: ReproConfig, params: AcrobotParams) -> Section:
    """Fig. 2: θs of gains (200, 100, 0, 100) from θp = 28°, θa = 0 at rest, both variants.

    :func:`~acrobot.analysis.kapitza.fig2_spectrum` at ``cfg.fig2_dt`` (the run blows up at
    ``cfg.dt`` under the zero-order hold: checked and reported), its two dominant θs
    frequencies and amplitudes, the θa rotation rate and the envelope decay of the slow part.
    """
    from ..batch import simulate_many
    from ..viz.kapitza import plot_fig2
    from .kapitza import FIG2_X0_DEG, fig2_spectrum

    x0 = np.radians(np.asarray(FIG2_X0_DEG, dtype=float))
    rows, figures, data = [], {}, {"fig2": {}, "coarse": {}}
    for variant in VARIANT_NAMES:
        d = fig2_spectrum(
            params,
            cfg.fig2_t,
            gains=FIG2_GAINS,
            variant=variant,
            dt=cfg.fig2_dt,
            record_every=cfg.fig2_record,
        )
        coarse = simulate_many(
            params,
            _controller(params, FIG2_GAINS, variant),
            x0[None],
            cfg.fig2_t,
            cfg.dt,
            record_every=cfg.fig2_record,
        )
        env = d.envelope
        fast = d.fast if d.fast is not None else (math.nan, math.nan)
        slow = d.slow if d.slow is not None else (math.nan, math.nan)
        tha_span = float(np.ptp(d.traj.x[:, 1]))
        info = {
            "fast_hz": fast[0],
            "fast_amp": fast[1],
            "slow_hz": slow[0],
            "slow_amp": slow[1],
            "ratio": fast[0] / slow[0] if slow[0] > 0 else math.nan,
            "theta_a_rate": d.theta_a_rate,
            "tha_turns": tha_span / _TWO_PI,
            "decay_rate": env["decay_rate"],
            "decays": bool(env["decays"]),
            "lobe_hz": env["lobe_frequency"],
            "n_lobes": int(len(env["peaks"])),
            "two_peaks": d.fast is not None and d.slow is not None,
        }
        data["fig2"][variant] = d
        data[variant] = info
        fine_ths, _ = _polar(params, d.traj.x)
        coarse_x = coarse.x[0]
        coarse_ths, _ = _polar(params, coarse_x)
        fell = np.flatnonzero(~(np.abs(coarse_ths) < 0.5 * math.pi))  # CoM below horizontal
        data["coarse"][variant] = {
            "diverged": bool(coarse.diverged[0]),
            "t_fell": float(coarse.t_rec[fell[0]]) if fell.size else math.nan,
            "rate_max": float(np.nanmax(np.abs(coarse_x[:, 2:]))),
            "fine_rate_max": float(np.max(np.abs(d.traj.x[:, 2:]))),
            "fine_ths_max": float(np.max(np.abs(fine_ths))),
        }
        c = data["coarse"][variant]
        coarse_txt = (
            f"the CoM falls (abs(θs) > 90°) at t = {c['t_fell']:.3g} s, joint rates up to "
            f"{_g(c['rate_max'])} rad/s"
            if fell.size
            else f"stays up, joint rates up to {_g(c['rate_max'])} rad/s"
        ) + (" (diverged)" if c["diverged"] else "")
        coarse_txt += (
            f"; at dt = {cfg.fig2_dt:g} s: max abs(θs) {_deg(c['fine_ths_max'])}, rates up to "
            f"{_g(c['fine_rate_max'])} rad/s"
        )
        rows.append(
            [
                variant,
                f"{_g(fast[0], 4)} Hz, {_deg(fast[1])}",
                f"{_g(slow[0], 4)} Hz, {_deg(slow[1])}",
                _g(info["ratio"]),
                f"{_g(d.theta_a_rate, 4)} Hz ({_g(info['tha_turns'])} turns)",
                f"{_g(env['decay_rate'])} 1/s over {info['n_lobes']} lobes",
                _g(env["lobe_frequency"]),
                _yes(info["decays"]),
                coarse_txt,
            ]
        )
        fig = plot_fig2(d)
        fig.suptitle(
            f"Fig. 2 ({variant}): gains {_gains(FIG2_GAINS)}, θp = 28°, θa = 0, "
            f"RK4 dt = {cfg.fig2_dt:g} s",
            fontsize=9,
        )
        figures[f"fig2_{variant}.png"] = fig
    body = [
        f"Gains (Kpθ, Kdθ, Kpr, Kdr) = {_gains(FIG2_GAINS)}, θp = 28°, θa = 0 at rest, "
        f"{cfg.fig2_t:g} s, RK4 with the torque held over each step (zero-order hold) at "
        f"**dt = {cfg.fig2_dt:g} s**, recorded every {cfg.fig2_record} steps. Spectrum: "
        "`fig2_spectrum` (Hann window, mean and trend removed); fast and slow = the two "
        "strongest θs peaks at least a factor 3 apart in frequency. Envelope: the slow part "
        "(moving average over one fast period) cut into lobes at its crossings of the final "
        "value, one peak per lobe, a least-squares exponential through the peaks (positive "
        "rate: decays). The last column is the same run at the step of every other section "
        f"(dt = {cfg.dt:g} s): this fast 'fan' run needs the finer step.",
        "",
        _table(
            [
                "variant",
                "fast peak",
                "slow peak",
                "fast/slow",
                "θa rotation",
                "slow envelope decay",
                "slow lobe frequency [Hz]",
                "decays",
                f"at dt = {cfg.dt:g} s",
            ],
            rows,
        ),
    ]
    for variant in VARIANT_NAMES:
        body += [
            "",
            _figure(f"fig2_{variant}.png", f"Fig. 2, {variant} variant: θs and its spectrum."),
        ]
    return Section(
        "fig2", "Fig. 2: two time scales of the CoM angle", "\n".join(body), figures, data
    )


# ============================================================================ Fig. 3 and 4
def _run_summary(traj: Trajectory, r_des: float, hold: float, last: float) -> dict[str, Any]:
    """Convergence, the window criteria and what the run does over its last seconds."""
    t, x = traj.t, traj.x
    crit = ConvergenceCriterion()
    conv, settle = crit.evaluate(t, x)
    conv5, settle5 = ConvergenceCriterion(5.0, 0.2).evaluate(t, x)
    sel = t >= t[-1] - last - 1e-9
    sip = traj.sip
    u = np.asarray(traj.u)
    first = t <= t[0] + 2.0 + 1e-9
    end = t >= t[-1] - 2.0 - 1e-9
    th_a_pos = np.flatnonzero(x[:, 1] > 0)
    th_p_neg = np.flatnonzero(x[:, 0] < 0)
    return {
        "converged": conv,
        "settle": settle,
        "converged5": conv5,
        "settle5": settle5,
        "window": _trajectory_flags(traj, hold, r_des),
        "ths_min": float(np.min(sip[sel, 0])),
        "ths_max": float(np.max(sip[sel, 0])),
        "rs_min": float(np.min(sip[sel, 1])),
        "rs_max": float(np.max(sip[sel, 1])),
        "rs_mean": float(np.mean(sip[sel, 1])),
        "tha_min": float(np.min(x[sel, 1])),
        "tha_max": float(np.max(x[sel, 1])),
        "thp_min": float(np.min(x[sel, 0])),
        "thp_max": float(np.max(x[sel, 0])),
        "rate_max": float(np.max(np.abs(x[sel, 2:]))),
        "tha_turns": float(np.ptp(x[:, 1]) / _TWO_PI),
        "helicopter": bool(np.ptp(x[:, 1]) > _TWO_PI),
        "tau_peak": float(np.max(np.abs(u))),
        "tau_first": float(np.max(np.abs(u[first]))),
        "tau_last": float(np.max(np.abs(u[end]))),
        "t_tha_pos": float(t[th_a_pos[0]]) if th_a_pos.size else math.nan,
        "t_thp_neg": float(t[th_p_neg[0]]) if th_p_neg.size else math.nan,
        "last": last,
    }


def _summary_rows(name: str, s: dict[str, Any]) -> list[str]:
    settle = f"yes, settles at {s['settle']:.3g} s" if s["converged"] else "no"
    settle5 = f"yes, {s['settle5']:.3g} s" if s["converged5"] else "no"
    w = s["window"]
    return [
        name,
        settle,
        settle5,
        _yes(w["com_2"]),
        _yes(w["ths_2"]),
        f"[{_deg(s['ths_min'])}, {_deg(s['ths_max'])}]",
        f"[{_g(s['rs_min'])}, {_g(s['rs_max'])}]",
        f"[{_deg(s['thp_min'])}, {_deg(s['thp_max'])}]",
        f"[{_deg(s['tha_min'])}, {_deg(s['tha_max'])}]",
        f"{_g(s['tha_turns'])} ({'helicopter' if s['helicopter'] else 'no helicopter'})",
        _g(s["tau_peak"], 4),
    ]


_SUMMARY_HEADERS = [
    "run",
    "joint 2° (settles)",
    "joint 5°",
    "CoM 2°/2 cm (last 2 s)",
    "θs 2° (last 2 s)",
    "θs, last 5 s",
    "rs [m], last 5 s",
    "θp, last 5 s",
    "θa, last 5 s",
    "θa travel [turns]",
    "peak abs(τa) [N m]",
]


def section_fig3(cfg: ReproConfig, params: AcrobotParams) -> Section:
    """Fig. 3: printed gains from θp = 10°, θa = −35° at rest, both variants.

    Reference RK4 (``simulate``, compiled engine, ``cfg.dt``) for ``cfg.fig3_t`` s; joint
    angles, θs, rs and torque against time (:func:`acrobot.viz.plot_trajectory`); whether and
    when it settles, and what it does over the last 5 s.
    """
    from ..viz.plots import plot_trajectory

    x0 = np.radians(np.asarray(FIG3_X0_DEG, dtype=float))
    rows, figures, data = [], {}, {}
    for variant in VARIANT_NAMES:
        ctrl = _controller(params, PAPER_GAINS, variant)
        tr = simulate(params, ctrl, x0, cfg.fig3_t, cfg.dt, engine="compiled")
        s = _run_summary(tr, ctrl.r_des, cfg.hold, last=5.0)
        data[variant] = s
        rows.append(_summary_rows(variant, s))
        figures[f"fig3_{variant}.png"] = plot_trajectory(
            tr, title=f"Fig. 3 ({variant}): gains {_gains(PAPER_GAINS)}, θp = 10°, θa = −35°"
        )
    body = [
        f"Printed gains {_gains(PAPER_GAINS)}, θp = 10°, θa = −35° at rest, {cfg.fig3_t:g} s, "
        f"RK4 at dt = {cfg.dt:g} s with the torque held over each step. 'Settles' is the "
        "project's criterion (joint box held over the last 2 s, settle time = entry into the "
        "box for good); the CoM columns judge the last 2 s; ranges are over the last 5 s "
        "(angles unwrapped, rs = CoM distance from the base, r_des = "
        f"{_g(params.r_upright, 7)} m).",
        "",
        _table(_SUMMARY_HEADERS, rows),
    ]
    for variant in VARIANT_NAMES:
        body += ["", _figure(f"fig3_{variant}.png", f"Fig. 3, {variant} variant.")]
    return Section("fig3", "Fig. 3: from θp = 10°, θa = −35°", "\n".join(body), figures, data)


def section_fig4(cfg: ReproConfig, params: AcrobotParams) -> Section:
    """Fig. 4: upright at rest, 5 N at the tip for 3 s (+x; also −x and a persistent push)."""
    from ..viz.plots import plot_trajectory

    p = FIG4_PUSH
    cases = {
        "+x, 3 s": p,
        "−x, 3 s": Push(-p.fx, p.fy, p.t_start, p.t_end),
        "+x, persistent": Push(p.fx, p.fy, p.t_start, cfg.fig4_t + 1.0),
    }
    rows, figures, data = [], {}, {}
    for variant in VARIANT_NAMES:
        ctrl = _controller(params, PAPER_GAINS, variant)
        data[variant] = {}
        for name, push in cases.items():
            tr = simulate(
                params, ctrl, np.zeros(4), cfg.fig4_t, cfg.dt, push=push, engine="compiled"
            )
            s = _run_summary(tr, ctrl.r_des, cfg.hold, last=5.0)
            during = tr.t < p.t_end
            s["ths_push_max"] = float(np.max(np.abs(tr.sip[during, 0])))
            data[variant][name] = s
            rows.append(_summary_rows(f"{variant}, {name}", s))
            if name == "+x, 3 s":
                figures[f"fig4_{variant}.png"] = plot_trajectory(
                    tr,
                    title=f"Fig. 4 ({variant}): 5 N at the tip (+x) for 3 s, gains "
                    f"{_gains(PAPER_GAINS)}",
                )
    body = [
        f"Upright at rest, printed gains {_gains(PAPER_GAINS)}, {cfg.fig4_t:g} s at dt = "
        f"{cfg.dt:g} s. The paper gives no direction for its 5 N force (`docs/reading.md`, "
        "defect 6): taken **horizontal at the distal tip, +x** (to the right), over "
        f"[{p.t_start:g}, {p.t_end:g}) s (shaded in the figures), mapped to the joints by the "
        "tip Jacobian. The −x push and a push that never ends (the paper: the system would "
        "then settle in a statically unstable posture balancing it) are run too.",
        "",
        _table(_SUMMARY_HEADERS, rows),
    ]
    for variant in VARIANT_NAMES:
        body += ["", _figure(f"fig4_{variant}.png", f"Fig. 4, {variant} variant (push shaded).")]
    return Section("fig4", "Fig. 4: a 5 N push for 3 s", "\n".join(body), figures, data)


# ============================================================================ model checks
def linear_eigs(params: AcrobotParams, ctrl: Any) -> tuple[np.ndarray, np.ndarray]:
    """Closed-loop eigenvalues at upright and which of them are zero.

    Central differences (``closed_loop_jacobian``) at steps 1e-5 and 1e-6: an eigenvalue that
    is zero in truth (here a double zero, which the differences split into a ± pair
    proportional to the step) shrinks tenfold with the step, a true one moves by O(step²)
    only. Zero: below 1e-2 1/s at step 1e-5 and at least five times smaller at 1e-6 (rounding
    at 1e-6, ~1e-16 |J| / 1e-6 ~ 1e-7, is far below the 2e-5 of the split pair).

    Returns
    -------
    eigenvalues : ndarray, shape (4,)
        At step 1e-6, sorted by real part, the zero ones set to exactly 0 [1/s].
    zero : ndarray of bool, shape (4,)
    """
    from .linear import closed_loop_jacobian

    coarse = np.linalg.eigvals(closed_loop_jacobian(params, ctrl, eps=1e-5))
    ev = np.linalg.eigvals(closed_loop_jacobian(params, ctrl, eps=1e-6))
    ev = ev[np.argsort(ev.real)]
    small_coarse = np.abs(coarse) < 1e-2
    small = np.abs(ev) < 1e-2
    shrinks = bool(
        small.any()
        and small.sum() == small_coarse.sum()
        and np.max(np.abs(ev[small])) < 0.2 * np.max(np.abs(coarse[small_coarse]))
    )
    zero = small if shrinks else np.zeros(4, dtype=bool)
    ev = np.where(zero, 0.0, ev)
    return ev, zero


def _eig_text(ev: np.ndarray) -> str:
    parts = []
    for e in ev:
        e = complex(e)
        im = f"{e.imag:+.3g}j" if abs(e.imag) > 1e-9 else ""
        parts.append(("0" if e == 0 else _g(e.real, 4)) + im)
    return ", ".join(parts)


def _random_states(n: int, seed: int, rate: float = 3.0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    x = np.empty((n, 4))
    x[:, :2] = rng.uniform(-math.pi, math.pi, (n, 2))
    x[:, 2:] = rng.uniform(-rate, rate, (n, 2))
    return x


def section_model(
    cfg: ReproConfig, params: AcrobotParams, tuned: dict[str, Sequence[float]] | None = None
) -> Section:
    """Structural claims of sec. II, measured on the model and the controller.

    - τa at upright for every gain set used (and the plant's accelerations there with τ = 0);
    - eq. (17) against a central finite difference of θ̇s along the closed-loop flow;
    - the singularity of (16) (rs = 0) and whether A, P can both vanish;
    - the radial singularity at aligned links (∂rs/∂q = 0);
    - the coupling Mpa (the paper assumes it non-zero);
    - the printed C coefficients and D (defect 3) against ``Jᵀ / diag(M)``;
    - the closed-loop linearisation at upright.
    """
    data: dict[str, Any] = {}
    gain_sets = {"printed": PAPER_GAINS, "Fig. 2": FIG2_GAINS}
    for variant, g in (tuned or {}).items():
        gain_sets[f"tuned ({variant})"] = tuple(g)
    signs = [
        tuple(s * v for s, v in zip(sg, PAPER_GAINS, strict=True))
        for sg in itertools.product((1, -1), repeat=4)
    ]
    # -- τa = 0 at upright
    tau0 = 0.0
    for variant in VARIANT_NAMES:
        for g in list(gain_sets.values()) + signs:
            tau0 = max(tau0, abs(_controller(params, g, variant)(0.0, np.zeros(4))))
    acc0 = float(np.max(np.abs(forward_dynamics(params, np.zeros(4), 0.0))))
    data["tau0"] = tau0
    data["acc0"] = acc0
    data["n_gain_sets"] = len(gain_sets) + len(signs)
    # -- eq. (17) along the closed-loop flow (random torque), central differences
    xs = _random_states(cfg.check_samples, 17)
    rng = np.random.default_rng(18)
    taus = rng.uniform(-50.0, 50.0, cfg.check_samples)
    h = 1e-5  # [s]: truncation ~h² |θs''''| ~ 1e-10, rounding ~1e-16 |θ̇s| / h ~ 1e-11
    err17, scale17 = 0.0, 0.0
    for x, tau in zip(xs, taus, strict=True):
        f = forward_dynamics(params, x, tau)
        a, pp, o = sip_apo(params, x)
        dd17 = a * f[3] + pp * f[2] + o  # (17)
        dd_fd = (sip_state(params, x + h * f)[2] - sip_state(params, x - h * f)[2]) / (2 * h)
        err17 = max(err17, abs(dd17 - dd_fd))
        scale17 = max(scale17, abs(dd17))
    data["eq17_err"] = err17
    data["eq17_scale"] = scale17
    # -- singularities of (16) and radial direction, on an angle grid
    ang = np.radians(np.linspace(-180.0, 180.0, cfg.den_n, endpoint=False))
    P_, A_ = np.meshgrid(ang, ang, indexing="ij")
    grid = np.stack([P_.ravel(), A_.ravel(), np.zeros(P_.size), np.zeros(P_.size)], axis=1)
    _, rs = _polar(params, grid)
    k1 = (params.mp * params.lcp + params.ma * params.lp) / params.ms
    k2 = params.ma * params.lca / params.ms
    data["rs_min"] = float(np.min(rs))
    data["rs_min_exact"] = abs(k1 - k2)  # rs = |k1 e1 + k2 e12| >= |k1 - k2|, θa = ±π
    apo = np.array([sip_apo(params, row)[:2] for row in grid[:: max(1, grid.shape[0] // 20000)]])
    data["ap_min"] = float(np.min(np.hypot(apo[:, 0], apo[:, 1])))
    # radial Jacobian ∂rs/∂q = (xc Jx + yc Jy) / rs at aligned links θa = 0
    aligned = 0.0
    for thp in ang:
        q = np.array([thp, 0.0])
        jac = com_jacobian(params, q)
        s = sip_state(params, np.array([thp, 0.0, 0.0, 0.0]))
        xc, yc = -s[1] * math.sin(s[0]), s[1] * math.cos(s[0])
        drs = (xc * jac[0] + yc * jac[1]) / s[1]
        aligned = max(aligned, float(np.max(np.abs(drs))))
    data["radial_aligned"] = aligned
    # -- coupling Mpa(θa)
    tha_f = np.radians(np.linspace(-180.0, 180.0, 3601))
    mpa = np.array([mass_matrix(params, np.array([0.0, a]))[0, 1] for a in tha_f])
    data["mpa_min"] = float(np.min(np.abs(mpa)))
    zeros = []
    from scipy.optimize import brentq

    def mpa_of(a: float) -> float:
        return float(mass_matrix(params, np.array([0.0, a]))[0, 1])

    for i in np.flatnonzero(np.sign(mpa[1:]) * np.sign(mpa[:-1]) < 0):
        zeros.append(math.degrees(brentq(mpa_of, tha_f[i], tha_f[i + 1], xtol=1e-14)))
    data["mpa_zeros_deg"] = zeros
    # -- printed C coefficients (under eq. 20) against Jᵀ / diag(M)
    lp, la, mp, ma, ms = params.lp, params.la, params.mp, params.ma, params.ms
    worst_printed, worst_fixed, worst_a = 0.0, 0.0, 0.0
    for x in xs:
        thp, tha = x[0], x[1]
        m = mass_matrix(params, x[:2])
        jac = com_jacobian(params, x[:2])
        c1, s1 = math.cos(thp), math.sin(thp)
        c12, s12 = math.cos(thp + tha), math.sin(thp + tha)
        d_printed = (
            lp**2 * mp**2
            + 2 * lp**2 * mp * ma
            + lp**2 * ma**2
            + 2 * lp * mp * ma * math.cos(tha)
            + 2 * lp * la * ma**2 * math.cos(tha)
            + la**2 * mp * ma
            + la**2 * ma**2
        )  # D under (20), as printed
        d_fixed = d_printed + 2 * lp * mp * ma * (la - 1.0) * math.cos(tha)  # defect 3: × la
        num_x = lp * mp * c1 + lp * ma * c1 + la * ma * c12  # (20): numerator of Cpfx
        num_y = lp * mp * s1 + lp * ma * s1 + la * ma * s12  # (20): numerator of Cpfy
        truth_p = np.array([jac[0, 0], jac[1, 0]]) / m[0, 0]  # Cpfx, Cpfy = Jx,y[p] / Mpp
        truth_a = np.array([jac[0, 1], jac[1, 1]]) / m[1, 1]  # Cafx, Cafy = Jx,y[a] / Maa
        printed_a = np.array([-c12, -s12]) / (la * ms)  # (19)-(20): Cafx, Cafy as printed
        for d, which in ((d_printed, "printed"), (d_fixed, "fixed")):
            printed_p = -np.array([num_x, num_y]) / d  # (20): Cpfx, Cpfy
            rel = float(np.max(np.abs(printed_p - truth_p)) / np.max(np.abs(truth_p)))
            if which == "printed":
                worst_printed = max(worst_printed, rel)
            else:
                worst_fixed = max(worst_fixed, rel)
        worst_a = max(worst_a, float(np.max(np.abs(printed_a - truth_a)) / np.max(np.abs(truth_a))))
    data["C_printed_err"] = worst_printed
    data["C_fixed_err"] = worst_fixed
    data["Ca_err"] = worst_a
    # -- linearisation at upright
    lin_rows, data["eig"] = [], {}
    for gname, g in gain_sets.items():
        for variant in VARIANT_NAMES:
            if gname.startswith("tuned") and variant not in gname:
                continue
            ev, zero = linear_eigs(params, _controller(params, g, variant))
            data["eig"][(gname, variant)] = (ev, zero)
            lin_rows.append(
                [
                    gname,
                    _gains(g),
                    variant,
                    _eig_text(ev),
                    int(zero.sum()),
                    _g(float(np.max(np.real(ev))), 3),
                ]
            )
    rows = [
        [
            "max abs(τa) at x = 0 over every gain set used",
            f"{_g(tau0)} N m",
            f"{data['n_gain_sets']} gain sets × 2 variants",
        ],
        ["max abs(q̈) at x = 0 with τa = 0", f"{_g(acc0)} rad/s²", "upright is an equilibrium"],
        [
            "eq. (17) vs central difference of θ̇s along the flow",
            f"max error {_g(err17)} rad/s² (max abs(θ̈s) {_g(scale17)})",
            f"{cfg.check_samples} random states, random τa, h = {h:g} s",
        ],
        [
            "min rs over the configurations (denominator rs⁴ of (16))",
            f"{_g(data['rs_min'], 6)} m (exact bound abs(k1 − k2) = "
            f"{_g(data['rs_min_exact'], 6)} m)",
            f"{cfg.den_n}² angle grid",
        ],
        ["min of hypot(A, P) (some joint always moves θs)", _g(data["ap_min"]), "angle grid"],
        [
            "max abs(∂rs/∂q) with aligned links (θa = 0)",
            _g(aligned),
            "the radial singularity the paper avoids with virtual forces",
        ],
        [
            "min abs(Mpa) over θa; zeros",
            f"{_g(data['mpa_min'])} kg m²; θa = " + ", ".join(f"{z:.2f}°" for z in zeros),
            "the paper assumes Mpa ≠ 0",
        ],
        [
            "printed Cafx, Cafy vs Jx,y[a]/Maa",
            f"max rel. error {_g(worst_a)}",
            f"{cfg.check_samples} random states",
        ],
        [
            "printed Cpfx, Cpfy (printed D) vs Jx,y[p]/Mpp",
            f"max rel. error {_g(worst_printed)}",
            "defect 3",
        ],
        [
            "same with D's term 2 lp mp ma c(θa) times la (D = ms Mpp)",
            f"max rel. error {_g(worst_fixed)}",
            "defect 3 corrected",
        ],
    ]
    body = [
        "Measured on the point-mass model with the paper's values "
        f"(lp = {params.lp:g} m, la = {params.la:g} m, mp = {params.mp:g} kg, ma = "
        f"{params.ma:g} kg, g = {params.g:g} m/s²).",
        "",
        _table(["check", "measured", "how"], rows),
        "",
        "Closed-loop linearisation at upright: eigenvalues of the central-difference Jacobian "
        "of the closed-loop vector field (`closed_loop_jacobian`) at steps 1e-5 and 1e-6; an "
        "eigenvalue below 1e-2 1/s that shrinks at least fivefold with the step is zero in "
        "truth (a double zero, which the differences split into a ± pair proportional to the "
        "step) and shown as 0.",
        "",
        _table(
            [
                "gains",
                "(Kpθ, Kdθ, Kpr, Kdr)",
                "variant",
                "eigenvalues [1/s]",
                "zero eigenvalues",
                "max real part",
            ],
            lin_rows,
        ),
    ]
    return Section("model", "Structural claims of sec. II", "\n".join(body), {}, data)


# ============================================================================ denominator
@jit
def _denominators(p, thp, tha, dthp, dtha):
    """``A + Mp P`` of eq. (25) at each state (1-D arrays of equal length)."""
    n = thp.size
    out = np.empty(n)
    for i in range(n):
        out[i] = _comsip(
            p, 900.0, 900.0, 350.0, -900.0, 0, 0.0, 1.0, thp[i], tha[i], dthp[i], dtha[i]
        )[2]  # (25): denominator, independent of gains
    return out


def section_denominator(cfg: ReproConfig, params: AcrobotParams) -> Section:
    """The denominator ``A + Mp P`` of eq. (25) over the state space.

    Evaluated by the controller's own compiled core on a ``cfg.den_n``² grid of angles at rest;
    its dependence on the rates (``cfg.den_samples`` random states, rates within ±10 rad/s),
    on θp (spread along θp at fixed θa) and on the variant and gains (checked against
    :meth:`ComSip.terms`); its minimum magnitude refined by a bounded scalar minimisation in θa.
    """
    from scipy.optimize import minimize_scalar

    p = params.as_array()
    ang = np.radians(np.linspace(-180.0, 180.0, cfg.den_n, endpoint=False))
    P_, A_ = np.meshgrid(ang, ang, indexing="ij")
    z = np.zeros(P_.size)
    den = _denominators(p, P_.ravel(), A_.ravel(), z, z).reshape(P_.shape)
    xs = _random_states(cfg.den_samples, 25, rate=10.0)
    with_rates = _denominators(p, xs[:, 0], xs[:, 1], xs[:, 2], xs[:, 3])
    at_rest = _denominators(p, xs[:, 0], xs[:, 1], 0 * xs[:, 2], 0 * xs[:, 3])
    rate_dep = float(np.max(np.abs(with_rates - at_rest)))
    thp_dep = float(np.max(np.ptp(den, axis=0)))
    # the variants and gains do not enter: compare with ComSip.terms at a few states
    other = 0.0
    for variant in VARIANT_NAMES:
        for g in (PAPER_GAINS, FIG2_GAINS):
            c = _controller(params, g, variant)
            for x in xs[:20]:
                d0 = _denominators(p, x[:1], x[1:2], x[2:3], x[3:4])[0]
                other = max(other, abs(c.terms(x)["denominator"] - d0))
    mag = np.abs(den)
    i, j = np.unravel_index(int(np.argmin(mag)), mag.shape)
    a0 = float(ang[j])
    step = float(ang[1] - ang[0])

    def f(a: float) -> float:
        return float(abs(_denominators(p, np.zeros(1), np.array([a]), np.zeros(1), np.zeros(1))[0]))

    opt = minimize_scalar(
        f, bounds=(a0 - step, a0 + step), method="bounded", options={"xatol": 1e-12}
    )
    imax = np.unravel_index(int(np.argmax(mag)), mag.shape)
    small = float(np.mean(mag < 2.0 * float(opt.fun)))
    data = {
        "min_grid": float(mag[i, j]),
        "min_thp_deg": math.degrees(float(ang[i])),
        "min_tha_deg": math.degrees(a0),
        "min_refined": float(opt.fun),
        "min_refined_tha_deg": math.degrees(float(opt.x)),
        "max": float(mag[imax]),
        "max_tha_deg": math.degrees(float(ang[imax[1]])),
        "sign": "negative" if np.all(den < 0) else "positive" if np.all(den > 0) else "mixed",
        "rate_dependence": rate_dep,
        "thp_dependence": thp_dep,
        "variant_gain_dependence": other,
        "fraction_below_twice_min": small,
    }
    rows = [
        [
            "min abs(A + Mp P) on the grid",
            _g(data["min_grid"], 6),
            f"θp = {data['min_thp_deg']:.4g}°, θa = {data['min_tha_deg']:.4g}°",
        ],
        [
            "refined minimum (bounded search in θa)",
            _g(data["min_refined"], 6),
            f"θa = {round(data['min_refined_tha_deg'], 4) + 0.0:.4f}° (links aligned)",
        ],
        ["max abs(A + Mp P)", _g(data["max"], 4), f"θa = {data['max_tha_deg']:.4g}°"],
        ["sign over the grid", data["sign"], ""],
        ["max change with the rates (±10 rad/s)", _g(rate_dep), f"{cfg.den_samples} states"],
        ["max spread along θp at fixed θa", _g(thp_dep), "depends on θa only"],
        [
            "max difference to ComSip.terms (both variants, printed and Fig. 2 gains)",
            _g(other),
            "independent of variant and gains",
        ],
        ["fraction of the grid below twice the minimum", _pct(small), ""],
    ]
    figures = {"denominator.png": _plot_denominator(ang, den)}
    body = [
        f"`A + Mp P` (the denominator of (25); dimensionless) computed by the controller's own "
        f"compiled core on a {cfg.den_n} × {cfg.den_n} grid of (θp, θa) over [−180°, 180°) "
        f"({360.0 / cfg.den_n:.3g}° steps) at rest.",
        "",
        _table(["quantity", "value", "where / how"], rows),
        "",
        _figure("denominator.png", "abs(A + Mp P) over (θp, θa), and against θa."),
    ]
    return Section("denominator", "The denominator of eq. (25)", "\n".join(body), figures, data)


def _plot_denominator(ang: np.ndarray, den: np.ndarray):
    from matplotlib.colors import LogNorm

    fig = _new_figure(figsize=(10, 4), layout="constrained")
    ax0, ax1 = fig.subplots(1, 2)
    deg = np.degrees(ang)
    step = deg[1] - deg[0]
    edges = np.concatenate([deg - step / 2, [deg[-1] + step / 2]])
    mesh = ax0.pcolormesh(edges, edges, np.abs(den).T, norm=LogNorm(), cmap="viridis")
    fig.colorbar(mesh, ax=ax0, label="abs(A + Mp P)")
    ax0.set_xlabel("θp [deg]")
    ax0.set_ylabel("θa [deg]")
    ax0.set_aspect("equal")
    ax1.plot(deg, np.abs(den[0]), color="C0")
    ax1.set_xlabel("θa [deg]")
    ax1.set_ylabel("abs(A + Mp P) (any θp, at rest)")
    ax1.set_ylim(bottom=0.0)
    ax1.grid(alpha=0.3)
    return fig


# ============================================================================ basin maps
def _gain_sets(tuned: dict[str, Sequence[float]] | None, variant: str) -> dict[str, tuple]:
    out = {"printed": tuple(PAPER_GAINS)}
    if tuned and variant in tuned:
        out["tuned"] = tuple(tuned[variant])
    return out


def _combos(tuned: dict[str, Sequence[float]] | None) -> list[tuple[str, str, tuple]]:
    return [
        (v, name, g)
        for name in ("printed", "tuned")
        for v in VARIANT_NAMES
        for n2, g in _gain_sets(tuned, v).items()
        if n2 == name
    ]


def _fraction_cells(run: BasinRun, velocity: int | None = None) -> list[str]:
    cells = [_pct(run.fraction("converged", velocity))]
    cells += [_pct(run.fraction(name, velocity)) for name in CRITERIA]
    cells += [
        _pct(run.fraction("helicopter", velocity)),
        _pct(run.fraction("spin", velocity)),
        _pct(run.fraction("diverged", velocity)),
    ]
    return cells


_FRACTION_HEADERS = (
    ["map flag: joint 2° over [T−2, T]"]
    + [CRITERION_LABELS[n] for n in CRITERIA]
    + ["helicopter (whole run)", "elbow spinning in window", "diverged"]
)


def _criteria_text(cfg: ReproConfig) -> str:
    items = "; ".join(f"**{CRITERION_LABELS[k]}**: {v[0]}" for k, v in CRITERIA.items())
    return (
        f"Criteria, each held at every sample of the {cfg.hold:g} s window [T, T + "
        f"{cfg.hold:g}] that follows the horizon T (runs continued from their state at T): "
        f"{items}. 'Helicopter' = the elbow angle θa (unwrapped) swept more than 2π during "
        "the run; 'elbow spinning in window' = it still sweeps more than 2π within the window."
    )


def section_rest(
    cfg: ReproConfig,
    params: AcrobotParams,
    tuned: dict[str, Sequence[float]] | None = None,
    stores: Path | None = None,
) -> Section:
    """Basin maps at rest over θp, θa ∈ [−180°, 180°), both variants, printed and tuned gains."""
    runs: dict[tuple[str, str], BasinRun] = {}
    rows, figures = [], {}
    for variant, gname, g in _combos(tuned):
        ctrl = _controller(params, g, variant)
        run = _basin(
            cfg,
            params,
            ctrl,
            f"rest-{variant}-{gname}",
            _angle_axis(cfg.rest_n),
            _angle_axis(cfg.rest_n),
            [(0.0, 0.0)],
            cfg.rest_t,
            stores,
        )
        runs[(variant, gname)] = run
        rows.append([variant, f"{gname} {_gains(g)}", *_fraction_cells(run)])
    # helicopter region: by band of initial |θp|
    bands = [(0.0, 30.0), (30.0, 60.0), (60.0, 90.0), (90.0, 180.1)]
    band_rows = []
    for (variant, gname), run in runs.items():
        thp = np.abs(np.asarray(run.ds["theta_p"].values))
        heli = np.asarray(run.ds["helicopter"].values)[0]
        ths2 = run.tail["ths_2"][0]
        cells = [variant, gname]
        for lo, hi in bands:
            sel = (thp >= lo) & (thp < hi)
            cells.append(
                f"{_pct(float(heli[sel].mean()))} / {_pct(float(ths2[sel].mean()))}"
                if sel.any()
                else "–"
            )
        band_rows.append(cells)
    panels = [(f"{v}, {gn}", run, 0) for (v, gn), run in runs.items()]
    figures["rest_maps.png"] = _plot_category_panels(
        panels,
        ncols=2,
        title=f"At rest, horizon {cfg.rest_t:g} s, judged over [{cfg.rest_t:g}, "
        f"{cfg.rest_t + cfg.hold:g}] s",
    )
    from ..viz.basin import plot_basin

    for (variant, gname), run in runs.items():
        figures[f"rest_basin_{variant}_{gname}.png"] = plot_basin(run.ds)
    n = cfg.rest_n
    body = [
        f"Grid {n} × {n} of initial (θp, θa) over [−180°, 180°) ({360.0 / n:.3g}° steps), at "
        f"rest, horizon T = {cfg.rest_t:g} s, RK4 at dt = {cfg.dt:g} s (batch engine, resumable "
        "Zarr stores). 'printed' = the paper's gains, 'tuned' = the section 'Gains tuned for "
        "the whole range'. " + _criteria_text(cfg),
        "",
        _table(["variant", "gains", *_FRACTION_HEADERS], rows),
        "",
        "The helicopter region, by band of initial abs(θp) (all θa): helicopter fraction / "
        "θs 2° fraction.",
        "",
        _table(
            ["variant", "gains"] + [f"{lo:g}° ≤ abs(θp) < {min(hi, 180):g}°" for lo, hi in bands],
            band_rows,
        ),
        "",
        _figure(
            "rest_maps.png",
            "Outcome of every initial state at rest (colour: the "
            "strictest criterion met; dots: helicopter).",
        ),
    ]
    for variant, gname in runs:
        body += [
            "",
            _figure(
                f"rest_basin_{variant}_{gname}.png",
                f"`plot_basin` of the {variant}, {gname} map (joint criterion over [T−2, T]).",
            ),
        ]
    data = {"runs": runs, "bands": bands}
    return Section("rest", "From any initial position (at rest)", "\n".join(body), figures, data)


def section_velocity(
    cfg: ReproConfig,
    params: AcrobotParams,
    tuned: dict[str, Sequence[float]] | None = None,
    stores: Path | None = None,
) -> Section:
    """Basin maps with initial velocities (slices ``cfg.velocities``), and the mirror check."""
    runs: dict[tuple[str, str], BasinRun] = {}
    rows = []
    mirror: dict[tuple[str, str], tuple[int, int]] = {}
    for variant, gname, g in _combos(tuned):
        ctrl = _controller(params, g, variant)
        run = _basin(
            cfg,
            params,
            ctrl,
            f"vel-{variant}-{gname}",
            _angle_axis(cfg.vel_n),
            _angle_axis(cfg.vel_n),
            cfg.velocities,
            cfg.vel_t,
            stores,
        )
        runs[(variant, gname)] = run
        for k, (a, b) in enumerate(cfg.velocities):
            rows.append([variant, gname, f"({a:g}, {b:g})", *_fraction_cells(run, k)])
        mirror[(variant, gname)] = _mirror_check(cfg, params, ctrl)
    panels = [
        (f"{v}, {gn}, (θ̇p, θ̇a) = ({a:g}, {b:g})", run, k)
        for (v, gn), run in runs.items()
        for k, (a, b) in enumerate(cfg.velocities)
    ]
    figures = {
        "velocity_maps.png": _plot_category_panels(
            panels,
            ncols=len(cfg.velocities),
            title=f"Initial velocities [rad/s], horizon {cfg.vel_t:g} s",
        )
    }
    n = cfg.vel_n
    body = [
        f"Grid {n} × {n} of initial (θp, θa) over [−180°, 180°) for each initial velocity "
        "(θ̇p, θ̇a) [rad/s] "
        + ", ".join(f"({a:g}, {b:g})" for a, b in cfg.velocities)
        + f"; horizon T = {cfg.vel_t:g} s (a coarser grid than at rest, to fit the time "
        "budget). Same criteria as at rest. The opposite slices (−θ̇p, −θ̇a) need no run: the "
        "closed loop is odd in the state (both variants), so the run from −x0 is the mirror "
        "image of the run from x0 and meets the same criteria. Checked: "
        + "; ".join(f"{v}, {gn}: {a} of {b} states agree" for (v, gn), (a, b) in mirror.items())
        + f" ({cfg.mirror_n} × {cfg.mirror_n} angles, velocity {_gains(cfg.velocities[0])} "
        "against its opposite, every criterion).",
        "",
        _table(["variant", "gains", "(θ̇p, θ̇a)", *_FRACTION_HEADERS], rows),
        "",
        _figure("velocity_maps.png", "Outcome of every initial state, per velocity slice."),
    ]
    return Section(
        "velocity", "… or velocity", "\n".join(body), figures, {"runs": runs, "mirror": mirror}
    )


def _mirror_check(cfg: ReproConfig, params: AcrobotParams, ctrl: ComSip) -> tuple[int, int]:
    """States (of a ``cfg.mirror_n``² grid at the first velocity) whose run from −x0 meets
    exactly the criteria of the run from x0, and the number of states."""
    from ..batch import simulate_many

    th = np.radians(np.linspace(-180.0, 180.0, cfg.mirror_n, endpoint=False))
    v = np.asarray(cfg.velocities[0], dtype=float)
    x0 = np.array([[a, b, v[0], v[1]] for a in th for b in th])
    flags = []
    for x in (x0, -x0):
        res = simulate_many(params, ctrl, x, cfg.vel_t, cfg.dt, workers=cfg.workers)
        flags.append(
            tail_pass(
                params, ctrl, res.x_final, ~res.diverged, cfg.hold, cfg.dt, ctrl.r_des, cfg.workers
            )
        )
    same = np.ones(x0.shape[0], dtype=bool)
    for name in (*CRITERIA, "spin", "diverged"):
        same &= flags[0][name] == flags[1][name]
    return int(same.sum()), int(x0.shape[0])


def _subgrid_axis(n: int, step: int) -> tuple[float, float, int]:
    m = -(-n // step)
    return (-180.0, -180.0 + m * step * (360.0 / n), m)


def section_horizon(
    cfg: ReproConfig,
    params: AcrobotParams,
    tuned: dict[str, Sequence[float]] | None = None,
    stores: Path | None = None,
    rest: dict[tuple[str, str], BasinRun] | None = None,
) -> Section:
    """Converged fractions against the horizon and the tolerance, on a coarser grid.

    Every ``cfg.horizon_step``-th point of the at-rest grid; the first horizon is taken from
    the at-rest maps (``rest``) when it is their horizon and the grid points are the same
    floats, else computed.
    """
    axis = _subgrid_axis(cfg.rest_n, cfg.horizon_step)
    rows, data = [], {"runs": {}, "persist": {}}
    for variant, gname, g in _combos(tuned):
        ctrl = _controller(params, g, variant)
        per_h = {}
        for hz in cfg.horizons:
            run = None
            if rest is not None and (variant, gname) in rest and hz == cfg.rest_t:
                run = _sub_run(rest[(variant, gname)], cfg.horizon_step, axis)
            if run is None:
                run = _basin(
                    cfg,
                    params,
                    ctrl,
                    f"hor-{variant}-{gname}-{hz:g}s",
                    axis,
                    axis,
                    [(0.0, 0.0)],
                    hz,
                    stores,
                )
            per_h[hz] = run
            rows.append([variant, gname, f"{hz:g}", *_fraction_cells(run)])
        data["runs"][(variant, gname)] = per_h
        h0, h1 = cfg.horizons[0], cfg.horizons[-1]
        persist = {}
        for name in CRITERIA:
            a0, a1 = per_h[h0].tail[name], per_h[h1].tail[name]
            persist[name] = (int(a0.sum()), int((a0 & a1).sum()), int((~a0 & a1).sum()))
        data["persist"][(variant, gname)] = persist
    persist_rows = []
    for (variant, gname), per in data["persist"].items():
        persist_rows.append([variant, gname] + [f"{a} → {b} (+{c})" for a, b, c in per.values()])
    figures = {"horizon.png": _plot_horizons(cfg, data["runs"])}
    m = axis[2]
    h0, h1 = cfg.horizons[0], cfg.horizons[-1]
    body = [
        f"Grid {m} × {m} (one point in {cfg.horizon_step} of the at-rest grid along each angle, "
        f"{cfg.horizon_step * 360.0 / cfg.rest_n:.3g}° steps), at rest, horizons "
        + ", ".join(f"{h:g}" for h in cfg.horizons)
        + " s; each horizon judged over the window that follows it. Tolerances: joint 2°/0.05 "
        "rad/s against 5°/0.2 rad/s, CoM angle 2° against 5°.",
        "",
        _table(["variant", "gains", "horizon T [s]", *_FRACTION_HEADERS], rows),
        "",
        f"True convergence against lingering: for each criterion, the runs meeting it at "
        f"{h0:g} s → how many of them still meet it at {h1:g} s (+ runs meeting it at "
        f"{h1:g} s only).",
        "",
        _table(["variant", "gains"] + [CRITERION_LABELS[n] for n in CRITERIA], persist_rows),
        "",
        _figure("horizon.png", "Fraction meeting each criterion against the horizon."),
    ]
    return Section("horizon", "Horizon and tolerance", "\n".join(body), figures, data)


def _sub_run(run: BasinRun, step: int, axis: tuple[float, float, int]) -> BasinRun | None:
    """Every ``step``-th grid point of an at-rest run, if they are exactly ``axis``'s points."""
    want = np.linspace(axis[0], axis[1], axis[2], endpoint=False)
    have = np.asarray(run.ds["theta_p"].values)[::step]
    if have.shape != want.shape or not np.array_equal(have, want):
        return None
    sl = {"theta_p": slice(None, None, step), "theta_a": slice(None, None, step)}
    ds = run.ds.isel(**sl)
    tail = {k: v[:, ::step, ::step] for k, v in run.tail.items()}
    return BasinRun(ds=ds, tail=tail, label=run.label + "-sub")


def _plot_horizons(cfg: ReproConfig, runs: dict[tuple[str, str], dict[float, BasinRun]]):
    n = len(runs)
    cols = min(n, 2)
    rows = -(-n // cols)
    fig = _new_figure(figsize=(5.2 * cols, 3.4 * rows + 0.4), layout="constrained")
    axes = np.atleast_1d(fig.subplots(rows, cols, squeeze=False)).ravel()
    hs = list(cfg.horizons)
    for ax, ((variant, gname), per_h) in zip(axes, runs.items(), strict=False):
        for name in CRITERIA:
            ax.plot(
                hs, [100 * per_h[h].fraction(name) for h in hs], "o-", label=CRITERION_LABELS[name]
            )
        ax.plot(hs, [100 * per_h[h].fraction("helicopter") for h in hs], "k--", label="helicopter")
        ax.set_title(f"{variant}, {gname}", fontsize=9)
        ax.set_xlabel("horizon T [s]")
        ax.set_ylabel("fraction of the grid [%]")
        ax.set_ylim(-3, 103)
        ax.grid(alpha=0.3)
    for ax in axes[n:]:
        ax.set_visible(False)
    axes[0].legend(fontsize=7)
    return fig


def section_line(
    cfg: ReproConfig,
    params: AcrobotParams,
    tuned: dict[str, Sequence[float]] | None = None,
    stores: Path | None = None,
) -> Section:
    """The paper's remark: helicopter for θp > 60° (θa = 0), or with links parallel to the ground.

    A line of ``cfg.line_n`` initial θp over [−180°, 180°) at θa = 0, at rest, horizon
    ``cfg.rest_t``; and the four "parallel to the ground" states θp = ±90°, θa ∈ {0, 180°}.
    """
    from ..batch import simulate_many

    runs, rows, data = {}, [], {}
    for variant, gname, g in _combos(tuned):
        ctrl = _controller(params, g, variant)
        run = _basin(
            cfg,
            params,
            ctrl,
            f"line-{variant}-{gname}",
            _angle_axis(cfg.line_n),
            (0.0, 1.0, 1),
            [(0.0, 0.0)],
            cfg.rest_t,
            stores,
        )
        runs[(variant, gname)] = run
        thp = np.asarray(run.ds["theta_p"].values)
        heli = np.asarray(run.ds["helicopter"].values)[0, :, 0]
        ths2 = run.tail["ths_2"][0, :, 0]
        j2 = run.tail["joint_2"][0, :, 0]
        far = np.abs(thp) > 60.0
        near = ~far
        first = float(np.min(np.abs(thp[heli]))) if heli.any() else math.nan
        xs = np.radians(
            np.array(
                [[90, 0, 0, 0], [-90, 0, 0, 0], [90, 180, 0, 0], [-90, 180, 0, 0]], dtype=float
            )
        )
        par = simulate_many(params, ctrl, xs, cfg.rest_t, cfg.dt, workers=cfg.workers)
        info = {
            "heli_far": float(heli[far].mean()) if far.any() else math.nan,
            "heli_near": float(heli[near].mean()) if near.any() else math.nan,
            "first_heli_deg": first,
            "ths2_far": float(ths2[far].mean()) if far.any() else math.nan,
            "j2_far": float(j2[far].mean()) if far.any() else math.nan,
            "parallel_heli": int(par.helicopter.sum()),
            "parallel_conv": int(par.converged.sum()),
        }
        data[(variant, gname)] = info
        rows.append(
            [
                variant,
                gname,
                _pct(info["heli_near"]),
                _pct(info["heli_far"]),
                _deg(math.radians(first)) if math.isfinite(first) else "none",
                _pct(info["ths2_far"]),
                _pct(info["j2_far"]),
                f"{info['parallel_heli']}/4 helicopter, {info['parallel_conv']}/4 joint 2°",
            ]
        )
    figures = {"helicopter_line.png": _plot_line(runs)}
    body = [
        f"{cfg.line_n} initial θp over [−180°, 180°) ({360.0 / cfg.line_n:.3g}° steps) at "
        f"θa = 0, at rest, horizon {cfg.rest_t:g} s (judged as at rest); 'parallel to the "
        "ground' = (θp, θa) = (±90°, 0) and (±90°, 180°).",
        "",
        _table(
            [
                "variant",
                "gains",
                "helicopter, abs(θp) ≤ 60°",
                "helicopter, abs(θp) > 60°",
                "smallest abs(θp) with helicopter",
                "θs 2°, abs(θp) > 60°",
                "joint 2°, abs(θp) > 60°",
                "links parallel to the ground",
            ],
            rows,
        ),
        "",
        _figure("helicopter_line.png", "Elbow travel (turns) against the initial θp (θa = 0)."),
    ]
    return Section(
        "line",
        "The helicopter remark (θp > 60°)",
        "\n".join(body),
        figures,
        {"runs": runs, "info": data},
    )


def _plot_line(runs: dict[tuple[str, str], BasinRun]):
    fig = _new_figure(figsize=(8, 4), layout="constrained")
    ax = fig.subplots()
    for (variant, gname), run in runs.items():
        thp = np.asarray(run.ds["theta_p"].values)
        turns = np.asarray(run.ds["theta_a_range"].values)[0, :, 0] / _TWO_PI
        ax.semilogy(thp, np.maximum(turns, 1e-3), ".-", ms=3, lw=0.8, label=f"{variant}, {gname}")
    ax.axhline(1.0, color="k", ls="--", lw=0.8, label="one turn (helicopter)")
    for s in (-60.0, 60.0):
        ax.axvline(s, color="0.5", ls=":", lw=0.8)
    ax.set_xlabel("initial θp [deg] (θa = 0, at rest)")
    ax.set_ylabel("elbow travel max θa − min θa [turns]")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7)
    return fig


# ============================================================================ gain signs
def section_signs(cfg: ReproConfig, params: AcrobotParams) -> Section:
    """The 16 sign patterns of the printed gain magnitudes (900, 900, 350, 900), both variants.

    For each: the largest real part of the closed-loop linearisation at upright; the Fig. 3
    run, the Fig. 4 run (+x push), a run from θp = 1°; and a ``cfg.sign_n``² grid at rest, all
    ``cfg.rest_t`` s, judged over the window after it.
    """
    from ..batch import simulate_many

    th = np.radians(np.linspace(-180.0, 180.0, cfg.sign_n, endpoint=False))
    grid = np.array([[a, b, 0.0, 0.0] for a in th for b in th])
    special = np.radians(np.array([FIG3_X0_DEG, (0, 0, 0, 0), (1, 0, 0, 0)], dtype=float))
    x0s = np.vstack([special, grid])
    pushes = [None, FIG4_PUSH, None] + [None] * grid.shape[0]
    mags = np.abs(np.asarray(PAPER_GAINS))
    rows, data = [], {}
    for variant in VARIANT_NAMES:
        for sg in itertools.product((1.0, -1.0), repeat=4):
            g = tuple(float(s * m) for s, m in zip(sg, mags, strict=True))
            ctrl = _controller(params, g, variant)
            ev, _ = linear_eigs(params, ctrl)
            res = simulate_many(
                params, ctrl, x0s, cfg.rest_t, cfg.dt, push=pushes, workers=cfg.workers
            )
            tail = tail_pass(
                params, ctrl, res.x_final, ~res.diverged, cfg.hold, cfg.dt, ctrl.r_des, cfg.workers
            )
            info = {
                "max_re": float(np.max(np.real(ev))),
                "fig3": bool(tail["joint_2"][0]),
                "fig3_ths": bool(tail["ths_2"][0]),
                "fig4": bool(tail["joint_2"][1]),
                "near": bool(tail["joint_2"][2]),
                "grid_j2": float(tail["joint_2"][3:].mean()),
                "grid_ths2": float(tail["ths_2"][3:].mean()),
                "grid_div": float((res.diverged | tail["diverged"])[3:].mean()),
            }
            data[(variant, g)] = info
            rows.append(
                [
                    variant,
                    _gains(g),
                    _g(info["max_re"], 3),
                    _yes(info["fig3"]),
                    _yes(info["fig3_ths"]),
                    _yes(info["fig4"]),
                    _yes(info["near"]),
                    _pct(info["grid_j2"]),
                    _pct(info["grid_ths2"]),
                    _pct(info["grid_div"]),
                ]
            )
    body = [
        f"Every sign pattern of the printed magnitudes (900, 900, 350, 900), {cfg.rest_t:g} s "
        f"at dt = {cfg.dt:g} s, judged over the {cfg.hold:g} s after it; the grid is "
        f"{cfg.sign_n} × {cfg.sign_n} initial (θp, θa) over [−180°, 180°) at rest. "
        "'max Re λ' is the largest real part of the linearisation at upright.",
        "",
        _table(
            [
                "variant",
                "gains",
                "max Re λ [1/s]",
                "Fig. 3: joint 2°",
                "Fig. 3: θs 2°",
                "Fig. 4: joint 2°",
                "from θp = 1°: joint 2°",
                "grid: joint 2°",
                "grid: θs 2°",
                "grid: diverged",
            ],
            rows,
        ),
    ]
    return Section("signs", "Other gain signs", "\n".join(body), {}, data)


# ============================================================================ Kapitza pendulum
def section_pendulum(cfg: ReproConfig) -> Section:
    """The classic Kapitza pendulum (l = 1 m, g = 9.81 m/s²): three methods, the textbook.

    Thresholds ``pendulum_threshold_omega`` by the Floquet, effective-potential and simulation
    methods for ``cfg.pendulum_ratios`` (simulation for ``cfg.pendulum_sim_ratios``), their
    errors against Floquet (the exact linear boundary), the textbook ``a²ω² > 2 g l``; the
    Floquet chart over a grid of ``a/l`` and ``ω``.
    """
    from .kapitza.pendulum import pendulum_threshold_omega, stability_chart

    length, g = 1.0, 9.81
    rows, data = [], {"rows": []}
    for r in cfg.pendulum_ratios:
        a = r * length
        w_f = pendulum_threshold_omega(length, a, g, "floquet")
        w_e = pendulum_threshold_omega(length, a, g, "effective")
        w_s = (
            pendulum_threshold_omega(length, a, g, "simulate")
            if r in cfg.pendulum_sim_ratios
            else math.nan
        )
        w_t = math.sqrt(2.0 * g * length) / a  # textbook: a² ω² = 2 g l
        rec = {"ratio": r, "floquet": w_f, "effective": w_e, "simulate": w_s, "textbook": w_t}
        data["rows"].append(rec)
        rows.append(
            [
                _g(r),
                _g(w_t, 5),
                _g(w_f, 5),
                _g(w_e, 5),
                _g(w_s, 5),
                f"{100 * (w_e / w_f - 1):+.3f} %",
                f"{100 * (w_s / w_f - 1):+.3f} %" if math.isfinite(w_s) else "–",
                f"{100 * (w_t / w_f - 1):+.3f} %",
            ]
        )
    ratios = np.linspace(0.005, max(cfg.pendulum_ratios) * 1.5, cfg.chart_ratios)
    all_w = [x for rec in data["rows"] for x in (rec["floquet"], rec["textbook"])]
    omegas = np.geomspace(0.5 * min(all_w), 2.0 * max(all_w), cfg.chart_omegas)
    chart = stability_chart(ratios, omegas, length, g, "floquet")
    figures = {
        "kapitza_pendulum.png": _plot_pendulum(ratios, omegas, chart, data["rows"], length, g)
    }
    small = [rec for rec in data["rows"] if rec["ratio"] <= 0.05 + 1e-12]
    data["eff_err_small"] = max(
        (abs(rec["effective"] / rec["floquet"] - 1) for rec in small), default=math.nan
    )
    data["text_err_small"] = max(
        (abs(rec["textbook"] / rec["floquet"] - 1) for rec in small), default=math.nan
    )
    sims = [rec for rec in data["rows"] if math.isfinite(rec["simulate"])]
    data["sim_err"] = max(
        (abs(rec["simulate"] / rec["floquet"] - 1) for rec in sims), default=math.nan
    )
    data["eff_err_max"] = max(abs(rec["effective"] / rec["floquet"] - 1) for rec in data["rows"])
    body = [
        "Rigid inverted pendulum, l = 1 m, g = 9.81 m/s², pivot moving vertically as a cos ωt. "
        "Threshold ω above which upright is stable: **Floquet** (monodromy of the linearised "
        "equation over one period, the exact linear boundary), **effective** (the project's "
        "own eq. (47) code on the sampled pivot forcing), **simulate** (the nonlinear "
        "pendulum from 0.05 rad), and the **textbook** first-order criterion a²ω² = 2gl.",
        "",
        _table(
            [
                "a/l",
                "textbook [rad/s]",
                "Floquet [rad/s]",
                "effective [rad/s]",
                "simulate [rad/s]",
                "effective vs Floquet",
                "simulate vs Floquet",
                "textbook vs Floquet",
            ],
            rows,
        ),
        "",
        f"Largest error of the effective method against Floquet for a/l ≤ 0.05: "
        f"{_pct3(data['eff_err_small'])}; over all a/l above: {_pct3(data['eff_err_max'])}. "
        f"Simulation against Floquet: at most {_pct3(data['sim_err'])}.",
        "",
        _figure(
            "kapitza_pendulum.png",
            "Stability chart: Floquet-stable region (shaded), "
            "thresholds of the three methods and the textbook criterion.",
        ),
    ]
    return Section("pendulum", "The classic Kapitza pendulum", "\n".join(body), figures, data)


def _plot_pendulum(ratios, omegas, chart, recs, length, g):
    fig = _new_figure(figsize=(7.5, 4.8), layout="constrained")
    ax = fig.subplots()
    ax.contourf(omegas, ratios, chart.astype(float), levels=[0.5, 1.5], colors=["#c7e9c0"])
    w_line = np.geomspace(omegas[0], omegas[-1], 200)
    ax.plot(
        w_line, np.sqrt(2 * g * length) / w_line / length, "k--", lw=1, label="textbook a²ω² = 2gl"
    )
    r = np.array([rec["ratio"] for rec in recs])
    for key, style, lab in (
        ("floquet", "C0-", "Floquet"),
        ("effective", "C1s", "effective (47)"),
        ("simulate", "C3^", "simulate"),
    ):
        w = np.array([rec[key] for rec in recs])
        ok = np.isfinite(w)
        ax.plot(w[ok], r[ok], style, ms=5, label=f"threshold: {lab}")
    ax.set_xscale("log")
    ax.set_xlabel("ω [rad/s]")
    ax.set_ylabel("a / l")
    ax.set_ylim(0, ratios[-1])
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7, title="shaded: Floquet-stable", title_fontsize=7)
    return fig


# ============================================================================ Kapitza Acrobot
def section_kapitza(
    cfg: ReproConfig, params: AcrobotParams, fig2: dict[str, Any] | None = None
) -> Section:
    """Effective potentials of the Fig. 2 run and the Kapitza prediction over a grid.

    ``fig2``: the ``Fig2Data`` per variant of :func:`section_fig2` (recomputed if absent).
    The prediction-vs-convergence matrix uses the printed gains on a ``cfg.kapitza_n``² grid
    at rest, ``cfg.kapitza_t`` s at ``cfg.dt``, every sample analysed.
    """
    from ..viz.kapitza import plot_effective_potential
    from .kapitza import fig2_spectrum, kapitza_prediction_vs_convergence

    if fig2 is None:
        fig2 = {
            v: fig2_spectrum(
                params,
                cfg.fig2_t,
                gains=FIG2_GAINS,
                variant=v,
                dt=cfg.fig2_dt,
                record_every=cfg.fig2_record,
            )
            for v in VARIANT_NAMES
        }
    rows, figures, data = [], {}, {"fig2": {}, "confusion": {}}
    for variant, d in fig2.items():
        k = d.analysis
        tg, rd = k.tangential, k.radial
        data["fig2"][variant] = {
            "omega": k.omega,
            "source": k.omega_source,
            "t_min": tg.X_min,
            "t_interior": tg.interior,
            "t_slow_min": tg.X_min_slow,
            "t_sim": tg.X_sim,
            "r_min": rd.X_min,
            "r_interior": rd.interior,
            "r_sim": rd.X_sim,
            "predicted": k.predicted_stable,
            "fast_forcing": k.fast_forcing,
        }
        rows.append(
            [
                variant,
                f"{_g(k.omega, 4)} rad/s ({k.omega_source})",
                f"{_deg(tg.X_min)}{'' if tg.interior else ' (edge of range)'}",
                _deg(tg.X_min_slow),
                _deg(tg.X_sim),
                f"{_g(rd.X_min, 4)} m{'' if rd.interior else ' (edge)'}",
                f"{_g(rd.X_sim, 4)} m",
                _yes(k.predicted_stable),
            ]
        )
        figures[f"kapitza_potentials_{variant}.png"] = plot_effective_potential(
            k, title=f"Fig. 2 case ({variant}): U, U_eff (47) and the measured slow potential"
        )
    th = np.radians(np.linspace(-180.0, 180.0, cfg.kapitza_n, endpoint=False))
    x0s = np.array([[a, b, 0.0, 0.0] for a in th for b in th])
    conf_rows = []
    for variant in VARIANT_NAMES:
        res = kapitza_prediction_vs_convergence(
            params,
            _controller(params, PAPER_GAINS, variant),
            x0s,
            cfg.kapitza_t,
            cfg.dt,
            record_every=1,
            workers=cfg.workers,
        )
        status = {s: int(np.sum(res["status"] == s)) for s in sorted(set(res["status"]))}
        data["confusion"][variant] = {
            "joint": res["confusion"],
            "slow": res["confusion_slow"],
            "status": status,
            "n": int(x0s.shape[0]),
        }
        for actual, cm in (
            ("joint 2° converged", res["confusion"]),
            ("slow θs within 2° (CoM balanced)", res["confusion_slow"]),
        ):
            conf_rows.append(
                [
                    variant,
                    actual,
                    cm["TP"],
                    cm["FP"],
                    cm["FN"],
                    cm["TN"],
                    "; ".join(f"{k}: {v}" for k, v in status.items()),
                ]
            )
    body = [
        "The Fig. 2 run (section 'Fig. 2') analysed by `kapitza_analysis`: equivalent "
        "tangential and radial forces at the CoM (the base reaction on the CoM point), split "
        "at the fast period (moving average over one period), Fourier coefficients of the fast "
        "part over sliding one-period windows binned by the slow coordinate, and "
        "U_eff = U + Σ (a_k² + b_k²)/(4 m ω² k²) (eq. 47) with U = gravity. The prediction "
        "'stable' needs a clear fast forcing and an interior tangential minimum within 2° of "
        "upright.",
        "",
        _table(
            [
                "variant",
                "fast ω",
                "tangential U_eff min",
                "measured slow-force min",
                "simulated slow θs",
                "radial U_eff min",
                "simulated slow rs",
                "predicted stable",
            ],
            rows,
        ),
        "",
        f"Prediction ('U_eff has its minimum at upright') against the outcome, printed gains "
        f"{_gains(PAPER_GAINS)}, {cfg.kapitza_n} × {cfg.kapitza_n} initial (θp, θa) over "
        f"[−180°, 180°) at rest, {cfg.kapitza_t:g} s at dt = {cfg.dt:g} s, every sample "
        "analysed (positive = stable):",
        "",
        _table(["variant", "actual", "TP", "FP", "FN", "TN", "analysis status"], conf_rows),
    ]
    for variant in fig2:
        body += [
            "",
            _figure(
                f"kapitza_potentials_{variant}.png",
                f"Effective potentials of the Fig. 2 run ({variant}).",
            ),
        ]
    return Section("kapitza", "Kapitza analysis of the Acrobot", "\n".join(body), figures, data)


# ============================================================================ claims
def _verdict(holds: bool, alternatives: Sequence[str] = (), partly: str | None = None) -> str:
    if holds:
        return "holds"
    if alternatives:
        return "holds with another gain sign: " + ", ".join(alternatives)
    if partly:
        return "partly: " + partly
    return "does not hold"


def _sign_alternatives(signs: dict, variant: str, key: str) -> list[str]:
    return [
        _gains(g)
        for (v, g), info in signs.items()
        if v == variant and info[key] and tuple(g) != tuple(PAPER_GAINS)
    ]


def section_claims(cfg: ReproConfig, params: AcrobotParams, s: dict[str, Section]) -> Section:
    """Every claim of the paper's sections II-IV, how it was tested, what was measured.

    ``s``: the other sections by key (all of them). Verdicts by stated rules: a convergence
    claim "holds" if the printed gains meet it (the global claim: joint 2° on at least 99 % of
    the grid), "holds with another gain sign" if some other sign pattern of the printed
    magnitudes does (section 'Other gain signs'), else "does not hold".
    """
    m = s["model"].data
    den = s["denominator"].data
    signs = s["signs"].data
    rows: list[list[str]] = []

    def both(claim, test, measured, verdict):
        rows.append([claim, test, measured, measured, verdict, verdict])

    def per(claim, test, meas: dict[str, str], verd: dict[str, str]):
        rows.append(
            [claim, test, meas["literal"], meas["consistent"], verd["literal"], verd["consistent"]]
        )

    # --- sec. II, structure
    both(
        "τa = 0 at the inverted equilibrium (controller (25)-(26) at x = 0)",
        f"τa(0) for {m['n_gain_sets']} gain sets; plant q̈ at x = 0, τ = 0",
        f"max abs(τa) = {_g(m['tau0'])} N m, max abs(q̈) = {_g(m['acc0'])}",
        _verdict(m["tau0"] < 1e-9 and m["acc0"] < 1e-9),
    )
    both(
        "Joints coupled: Mpa ≠ 0 (sec. II assumption)",
        "Mpa over θa (3601 points, root search)",
        f"Mpa = 0 at θa = {', '.join(f'{z:.2f}°' for z in m['mpa_zeros_deg'])}",
        _verdict(not m["mpa_zeros_deg"], partly="Mpa vanishes there (Mp = 0)"),
    )
    ok17 = m["eq17_err"] < 1e-6 * max(1.0, m["eq17_scale"])  # FD error bound: h² ~ 1e-10
    both(
        "(17): θ̈s = A θ̈a + P θ̈p + O",
        f"{cfg.check_samples} random states vs central difference of θ̇s along the flow",
        f"max error {_g(m['eq17_err'])} rad/s²",
        _verdict(ok17),
    )
    both(
        "No singularity in (16) for nonzero lengths and masses",
        "min rs (denominator rs⁴) and min hypot(A, P) over the angle grid",
        f"min rs = {_g(m['rs_min'], 4)} m (= abs(k1 − k2)), min hypot(A, P) = {_g(m['ap_min'])}",
        _verdict(m["rs_min"] > 0 and m["ap_min"] > 0) + " (for these values; rs = 0 is "
        "possible when (mp lcp + ma lp) = ma lca)",
    )
    both(
        "Radial acceleration cannot be commanded with the links aligned (why virtual "
        "forces (19)-(24))",
        "∂rs/∂(θp, θa) at θa = 0 over θp",
        f"max abs(∂rs/∂q) = {_g(m['radial_aligned'])} m/rad",
        _verdict(m["radial_aligned"] < 1e-9),
    )
    both(
        "Printed C coefficients and D (under (20)) (defect 3)",
        "printed expressions vs Jᵀ/diag(M) at random states",
        f"Ca: {_g(m['Ca_err'])}; Cp with printed D: {_g(m['C_printed_err'])}; with "
        f"D = ms Mpp: {_g(m['C_fixed_err'])} (max rel. errors)",
        _verdict(
            m["C_printed_err"] < 1e-9,
            partly=f"only with D's term × la (then {_g(m['C_fixed_err'])})",
        ),
    )
    both(
        "The denominator of (25) is always nonzero",
        "A + Mp P on the dense angle grid, rates and gains varied, minimum refined",
        f"min abs = {_g(den['min_refined'], 4)} at θa = "
        f"{round(den['min_refined_tha_deg'], 4) + 0.0:.4f}° "
        f"(links aligned), {den['sign']} everywhere; independent of θp, rates, variant, gains",
        _verdict(den["min_refined"] > 1e-6) + ": nearest to zero with the links aligned",
    )
    eig = m["eig"]
    meas, verd = {}, {}
    for v in VARIANT_NAMES:
        ev, zero = eig[("printed", v)]
        meas[v] = _eig_text(ev)
        nz = int(zero.sum())
        verd[v] = (
            "does not hold: an unstable eigenvalue"
            if np.max(ev.real) > 0
            else f"not shown at linear order: {nz} zero eigenvalues"
            if nz
            else "holds"
        )
    per(
        "The printed gains stabilise the inverted equilibrium (linearisation)",
        "eigenvalues of the closed-loop Jacobian at x = 0",
        meas,
        verd,
    )
    # --- sec. II, Fig. 2
    f2 = s["fig2"].data
    per(
        "Fig. 2: θs = two superposed sinusoids (fast: spinning elbow; slow: whole body)",
        "θs spectrum: two peaks ≥ 3× apart; θa rotation rate",
        {
            v: f"{_g(f2[v]['fast_hz'], 3)} Hz / {_deg(f2[v]['fast_amp'])} and "
            f"{_g(f2[v]['slow_hz'], 3)} Hz / {_deg(f2[v]['slow_amp'])}; θa at "
            f"{_g(f2[v]['theta_a_rate'], 3)} Hz"
            for v in VARIANT_NAMES
        },
        {v: _verdict(f2[v]["two_peaks"] and f2[v]["ratio"] >= 3.0) for v in VARIANT_NAMES},
    )
    per(
        "Fig. 2: the slow amplitude diminishes",
        "exponential fit to the slow envelope peaks",
        {v: f"decay rate {_g(f2[v]['decay_rate'])} 1/s" for v in VARIANT_NAMES},
        {
            v: _verdict(f2[v]["decays"])
            if math.isfinite(f2[v]["decay_rate"])
            else f"not measured: {f2[v]['n_lobes']} slow lobe(s) in {cfg.fig2_t:g} s, a fit needs 2"
            for v in VARIANT_NAMES
        },
    )
    # --- sec. III, Kapitza
    kp = s["kapitza"].data
    per(
        "Fig. 2 case: the slow motion sits at the minimum of U_eff (47)",
        "tangential and radial U_eff minima vs simulated slow equilibrium",
        {
            v: f"θs: min {_deg(kp['fig2'][v]['t_min'])}"
            f"{'' if kp['fig2'][v]['t_interior'] else ' (edge)'} vs sim "
            f"{_deg(kp['fig2'][v]['t_sim'])}; rs: min {_g(kp['fig2'][v]['r_min'], 3)} m vs "
            f"{_g(kp['fig2'][v]['r_sim'], 3)} m"
            for v in VARIANT_NAMES
        },
        {
            v: _verdict(
                kp["fig2"][v]["t_interior"]
                and abs(kp["fig2"][v]["t_min"] - kp["fig2"][v]["t_sim"]) < math.radians(2),
                partly="radial only" if kp["fig2"][v]["r_interior"] else None,
            )
            for v in VARIANT_NAMES
        },
    )
    meas, verd = {}, {}
    for v in VARIANT_NAMES:
        c = kp["confusion"][v]
        j, sl = c["joint"], c["slow"]
        meas[v] = (
            f"vs joint: TP {j['TP']} FP {j['FP']} FN {j['FN']} TN {j['TN']}; vs CoM "
            f"balance: TP {sl['TP']} FP {sl['FP']} FN {sl['FN']} TN {sl['TN']}"
        )
        useful = sl["TP"] > 0 and (sl["TP"] + sl["TN"]) >= 0.9 * c["n"]
        positives = sl["TP"] + sl["FP"]
        balanced = sl["TP"] + sl["FN"]
        verd[v] = (
            _verdict(useful)
            if positives
            else (
                f"does not hold: no state is predicted stable, yet the CoM balances from "
                f"{balanced} of {c['n']}"
                if balanced
                else "not testable: nothing predicted stable, nothing balances"
            )
        )
    per(
        "Kapitza argument: U_eff minimum at upright ⇒ the system converges (global stability)",
        f"kapitza_prediction_vs_convergence, {cfg.kapitza_n}² grid at rest, printed gains",
        meas,
        verd,
    )
    pend = s["pendulum"].data
    both(
        "Kapitza pendulum: upright stable for a²ω² > 2gl (effective potential); Floquet "
        "gives the stability chart",
        "thresholds by Floquet, effective (47), simulation",
        f"textbook vs Floquet ≤ {_pct3(pend['text_err_small'])} and effective vs Floquet ≤ "
        f"{_pct3(pend['eff_err_small'])} for a/l ≤ 0.05 (at most {_pct3(pend['eff_err_max'])} "
        f"up to a/l = {max(cfg.pendulum_ratios):g}); simulation vs Floquet ≤ "
        f"{_pct3(pend['sim_err'])}",
        _verdict(pend["eff_err_small"] < 0.05) + " (to first order in a/l)",
    )
    # --- sec. III: Kpr = 0 hunched
    f3 = s["fig3"].data
    kpr = s["claims_runs"].data if "claims_runs" in s else {}
    meas, verd = {}, {}
    for v in VARIANT_NAMES:
        k0, k1 = kpr[v]["kpr0"], kpr[v]["kpr"]
        hunched = k0["rs_mean"] < params.r_upright - 0.05  # 5 cm: well outside the ripple
        at_rest = k0["rate_max"] < 0.05  # the joint-rate bound of the project's criterion
        meas[v] = (
            f"Kpr = 0: mean rs {_g(k0['rs_mean'], 3)} m, max rate {_g(k0['rate_max'], 2)} "
            f"rad/s; Kpr = {PAPER_GAINS[2]:g}: {_g(k1['rs_mean'], 3)} m, "
            f"{_g(k1['rate_max'], 2)} rad/s (r_des {_g(params.r_upright, 4)} m); Fig. 2 gains "
            f"(Kpr = 0): slow rs {_g(kp['fig2'][v]['r_sim'], 3)} m"
        )
        extends = k1["rs_mean"] > k0["rs_mean"] + 0.05
        note = "" if extends else f"; Kpr = {PAPER_GAINS[2]:g} does not extend it (not at rest)"
        verd[v] = (
            _verdict(hunched and at_rest) + note
            if hunched and at_rest
            else _verdict(False, partly="hunched but not at rest" if hunched else None)
        )
    per(
        "Kpr = 0 ⇒ 'hunched' final posture (Kpr extends the Acrobot)",
        "Fig. 3 state with (900, 900, 0, −900) vs (900, 900, 350, −900), and the Fig. 2 run",
        meas,
        verd,
    )
    # --- sec. IV: global convergence
    rest = s["rest"].data["runs"]
    vel = s["velocity"].data["runs"]
    meas, verd = {}, {}
    for v in VARIANT_NAMES:
        run = rest[(v, "printed")]
        tuned = rest.get((v, "tuned"))
        meas[v] = (
            f"at rest, printed: joint 2° {_pct(run.fraction('joint_2'))}, CoM 2°/2 cm "
            f"{_pct(run.fraction('com_2'))}, θs 2° {_pct(run.fraction('ths_2'))}"
            + (
                f"; tuned: joint 2° {_pct(tuned.fraction('joint_2'))}, θs 2° "
                f"{_pct(tuned.fraction('ths_2'))}"
                if tuned is not None
                else ""
            )
        )
        alt = [
            _gains(g)
            for (vv, g), info in signs.items()
            if vv == v and info["grid_j2"] >= 0.99 and tuple(g) != tuple(PAPER_GAINS)
        ]
        verd[v] = _verdict(
            run.fraction("joint_2") >= 0.99,
            alt,
            partly=(
                f"the CoM angle is held from {_pct(run.fraction('ths_2'))}"
                " of the states, the joints never settle"
            )
            if run.fraction("ths_2") >= 0.5
            else None,
        )
    per(
        "Printed gains bring the system to upright from any initial angular position",
        f"basin map {cfg.rest_n}² at rest, {cfg.rest_t:g} s (+ window); sign study",
        meas,
        verd,
    )
    meas, verd = {}, {}
    for v in VARIANT_NAMES:
        run = vel[(v, "printed")]
        fr = [run.fraction("joint_2", k) for k in range(len(cfg.velocities))]
        th = [run.fraction("ths_2", k) for k in range(len(cfg.velocities))]
        meas[v] = "; ".join(
            f"({a:g}, {b:g}): joint 2° {_pct(f)}, θs 2° {_pct(t)}"
            for (a, b), f, t in zip(cfg.velocities, fr, th, strict=True)
        )
        verd[v] = _verdict(min(fr) >= 0.99)
    per("… or initial velocity", f"velocity slices {cfg.vel_n}², {cfg.vel_t:g} s", meas, verd)
    hor = s["horizon"].data
    meas, verd = {}, {}
    h0, h1 = cfg.horizons[0], cfg.horizons[-1]
    for v in VARIANT_NAMES:
        p = hor["persist"][(v, "printed")]
        runs_h = hor["runs"][(v, "printed")]
        n_grid = runs_h[h0].tail["ths_2"].size
        meas[v] = (
            "joint 2° at "
            + ", ".join(f"{h:g} s: {_pct(runs_h[h].fraction('joint_2'))}" for h in cfg.horizons)
            + f"; θs 2° at {h0:g} s → still at {h1:g} s: {p['ths_2'][0]} → {p['ths_2'][1]} "
            f"of {n_grid}"
        )
        frac = runs_h[h1].fraction("joint_2")
        verd[v] = _verdict(frac >= 0.99, partly=(f"{_pct(frac)} by {h1:g} s" if frac > 0 else None))
    per(
        "… eventually settling stably (given time: longer horizons)",
        f"{hor['runs'][('literal', 'printed')][h0].tail['ths_2'].shape[-1]}² grid at horizons "
        + ", ".join(f"{h:g}" for h in cfg.horizons)
        + " s",
        meas,
        verd,
    )
    # --- helicopter
    line = s["line"].data["info"]
    meas, verd = {}, {}
    for v in VARIANT_NAMES:
        li = line[(v, "printed")]
        meas[v] = (
            f"helicopter for abs(θp) > 60°: {_pct(li['heli_far'])}, ≤ 60°: "
            f"{_pct(li['heli_near'])}; from as little as "
            f"{_g(li['first_heli_deg'], 3)}°; parallel to ground: "
            f"{li['parallel_heli']}/4"
        )
        holds = li["heli_far"] >= 0.9 and li["heli_near"] <= 0.1
        verd[v] = _verdict(
            holds, partly="helicopter also below 60°" if li["heli_far"] >= 0.9 else None
        )
    per(
        "Helicopter motion for θp > 60° (θa = 0) or links parallel to the ground",
        f"line of {cfg.line_n} θp at θa = 0, and (±90°, 0/180°)",
        meas,
        verd,
    )
    meas, verd = {}, {}
    for v in VARIANT_NAMES:
        run = rest[(v, "printed")]
        heli = np.asarray(run.ds["helicopter"].values)
        n_h = int(heli.sum())
        j2 = int((heli & run.tail["joint_2"]).sum())
        t2 = int((heli & run.tail["ths_2"]).sum())
        meas[v] = f"of {n_h} helicopter runs: {j2} joint 2°, {t2} θs 2°"
        verd[v] = _verdict(
            n_h > 0 and j2 >= 0.9 * n_h,
            partly="the CoM angle is held, the elbow keeps spinning"
            if n_h and t2 >= 0.5 * n_h
            else None,
        )
    per(
        "… then transitions to oscillations and settles stably at upright",
        f"helicopter runs of the at-rest map, judged after {cfg.rest_t:g} s",
        meas,
        verd,
    )
    # --- Fig. 3
    meas, verd, m2, v2, m3, v3 = {}, {}, {}, {}, {}, {}
    for v in VARIANT_NAMES:
        f = f3[v]
        meas[v] = (
            f"joint 2°: {'settles at ' + _g(f['settle'], 3) + ' s' if f['converged'] else 'no'}; "
            f"last 5 s: θs [{_deg(f['ths_min'])}, {_deg(f['ths_max'])}], rs "
            f"[{_g(f['rs_min'], 3)}, {_g(f['rs_max'], 3)}] m, θa "
            f"[{_deg(f['tha_min'])}, {_deg(f['tha_max'])}]"
        )
        verd[v] = _verdict(f["converged"], _sign_alternatives(signs, v, "fig3"))
        m2[v] = (
            f"θa > 0 from t = {_g(f['t_tha_pos'], 3)} s, θp < 0 from t = {_g(f['t_thp_neg'], 3)} s"
        )
        v2[v] = _verdict(f["t_tha_pos"] < 2.0 and f["t_thp_neg"] < 2.0)
        m3[v] = (
            f"peak abs(τa): first 2 s {_g(f['tau_first'], 3)} N m, last 2 s "
            f"{_g(f['tau_last'], 3)} N m"
        )
        v3[v] = _verdict(f["tau_last"] < 0.1 * f["tau_first"])
    per(
        "Fig. 3: from θp = 10°, θa = −35° the system settles at upright",
        "simulation, project criterion; sign study",
        meas,
        verd,
    )
    per(
        "Fig. 3: initial crossover, θa − → + and θp + → −",
        "sign of θa, θp in the first 2 s",
        m2,
        v2,
    )
    per(
        "Fig. 3: the torque oscillates with diminishing amplitude",
        "peak abs(τa), first vs last 2 s (holds if the last is below 10 %)",
        m3,
        v3,
    )
    # --- Fig. 4
    f4 = s["fig4"].data
    meas, verd, m2, v2 = {}, {}, {}, {}
    for v in VARIANT_NAMES:
        f = f4[v]["+x, 3 s"]
        fm = f4[v]["−x, 3 s"]
        meas[v] = (
            f"+x: joint 2° {'settles at ' + _g(f['settle'], 3) + ' s' if f['converged'] else 'no'}"
            f", θs 2° at the end {_yes(f['window']['ths_2'])}; −x: joint 2° "
            f"{_yes(fm['converged'])}"
        )
        verd[v] = _verdict(f["converged"], _sign_alternatives(signs, v, "fig4"))
        fp = f4[v]["+x, persistent"]
        m2[v] = (
            f"max joint rate over the last 5 s {_g(fp['rate_max'], 3)} rad/s; θp "
            f"[{_deg(fp['thp_min'])}, {_deg(fp['thp_max'])}]"
        )
        v2[v] = _verdict(fp["rate_max"] < 0.05)
    per(
        "Fig. 4: after 5 N at the tip for 3 s it settles back at upright",
        "simulation (+x; −x too), project criterion; sign study",
        meas,
        verd,
    )
    per(
        "Fig. 4: under a persistent push it settles in a posture balancing it",
        "5 N (+x) never removed: joint rates over the last 5 s",
        m2,
        v2,
    )
    headers = [
        "claim (paper)",
        "how we tested it",
        "measured: literal",
        "measured: consistent",
        "verdict: literal",
        "verdict: consistent",
    ]
    body = [
        "Verdict rules: 'holds' when the paper's setting meets the claim (convergence: the "
        "project's joint criterion, 2° and 0.05 rad/s held for 2 s; 'from any state': on at "
        "least 99 % of the grid); 'holds with another gain sign' names the sign patterns of "
        "the printed magnitudes that meet it (section 'Other gain signs'); 'partly' states "
        "what is true. Details in the sections below.",
        "",
        _table(headers, rows),
    ]
    return Section(
        "claims",
        "Claims of the paper, tested",
        "\n".join(body),
        {},
        {"rows": rows, "headers": headers},
    )


def section_claims_runs(cfg: ReproConfig, params: AcrobotParams) -> Section:
    """Small runs only the claims table needs: the Fig. 3 state with Kpr = 0 against 350."""
    data = {}
    x0 = np.radians(np.asarray(FIG3_X0_DEG, dtype=float))
    rows = []
    for variant in VARIANT_NAMES:
        out = {}
        for kpr in (0.0, PAPER_GAINS[2]):
            g = (PAPER_GAINS[0], PAPER_GAINS[1], kpr, PAPER_GAINS[3])
            ctrl = _controller(params, g, variant)
            tr = simulate(params, ctrl, x0, cfg.fig3_t, cfg.dt, engine="compiled")
            s = _run_summary(tr, ctrl.r_des, cfg.hold, last=5.0)
            key = "kpr0" if kpr == 0 else "kpr"
            out[key] = {
                "rs_mean": s["rs_mean"],
                "rate_max": s["rate_max"],
                "x_end": tr.x[-1].copy(),
                "ths_end": float(tr.sip[-1, 0]),
            }
            rows.append(
                [
                    variant,
                    _gains(g),
                    _g(s["rs_mean"], 4),
                    f"[{_g(s['rs_min'], 3)}, {_g(s['rs_max'], 3)}]",
                    _g(s["rate_max"], 3),
                    f"θp = {_deg(tr.x[-1, 0])}, θa = {_deg(tr.x[-1, 1])}, θs = "
                    f"{_deg(float(tr.sip[-1, 0]))}",
                ]
            )
        data[variant] = out
    body = [
        f"From the Fig. 3 state, {cfg.fig3_t:g} s: the CoM radius over the last 5 s with and "
        f"without the radial stiffness Kpr (r_des = {_g(params.r_upright, 7)} m), and the "
        "final posture ('at rest': joint rates below 0.05 rad/s over the last 5 s).",
        "",
        _table(
            [
                "variant",
                "gains",
                "mean rs [m]",
                "rs range [m]",
                "max joint rate [rad/s]",
                "final posture",
            ],
            rows,
        ),
    ]
    return Section("claims_runs", "Kpr and the posture", "\n".join(body), {}, data)


# ============================================================================ driver
#: Order of the sections in the report (the claims table first, after the configuration).
_ORDER = (
    "claims",
    "fig2",
    "fig3",
    "fig4",
    "model",
    "denominator",
    "tune",
    "rest",
    "velocity",
    "horizon",
    "line",
    "signs",
    "claims_runs",
    "kapitza",
    "pendulum",
)


def reproduce(
    out: str | Path,
    quick: bool = False,
    progress: Callable[[str], None] | None = None,
    *,
    config: ReproConfig | None = None,
    params: AcrobotParams | None = None,
) -> ReproductionResult:
    """Regenerate every figure and number; write ``out/reproduction.md`` and the PNGs.

    Parameters
    ----------
    out : path-like
        Output directory (created). Basin stores and tuning studies go to ``out/stores``
        (a rerun resumes them where their configuration is unchanged).
    quick : bool
        The CI configuration (:meth:`ReproConfig.quick_run`) instead of the full one.
    progress : callable ``str -> None``, optional
        Called with one line when a section starts and when it ends.
    config : ReproConfig, optional
        Overrides ``quick``.
    params : AcrobotParams, optional
        Default the paper's.

    Returns
    -------
    ReproductionResult

    Raises
    ------
    ValueError
        ``out`` exists and is not a directory, or a basin store cannot be used.
    OSError
        The output cannot be written.
    """
    cfg = (
        config if config is not None else (ReproConfig.quick_run() if quick else ReproConfig.full())
    )
    params = AcrobotParams.paper() if params is None else params
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise ValueError(f"output {str(out)!r} exists and is not a directory")
    out.mkdir(parents=True, exist_ok=True)
    stores = out / "stores"
    say = progress or (lambda _msg: None)
    t_all = time.perf_counter()
    done: dict[str, Section] = {}

    def run(key: str, fn: Callable[[], Section]) -> Section:
        say(f"[{len(done) + 1}/{len(_ORDER)}] {key} ...")
        t0 = time.perf_counter()
        sec = fn()
        sec.elapsed = time.perf_counter() - t0
        for name, fig in sec.figures.items():
            fig.savefig(out / name, dpi=_DPI)
        sec.figures = dict.fromkeys(sec.figures)  # drop the figures once written
        done[key] = sec
        say(f"[{len(done)}/{len(_ORDER)}] {key} done in {sec.elapsed:.1f} s")
        return sec

    tuned = run("tune", lambda: section_tune(cfg, params, stores)).data["gains"]
    f2 = run("fig2", lambda: section_fig2(cfg, params))
    run("fig3", lambda: section_fig3(cfg, params))
    run("fig4", lambda: section_fig4(cfg, params))
    run("model", lambda: section_model(cfg, params, tuned))
    run("denominator", lambda: section_denominator(cfg, params))
    rest = run("rest", lambda: section_rest(cfg, params, tuned, stores))
    run("velocity", lambda: section_velocity(cfg, params, tuned, stores))
    run("horizon", lambda: section_horizon(cfg, params, tuned, stores, rest.data["runs"]))
    run("line", lambda: section_line(cfg, params, tuned, stores))
    run("signs", lambda: section_signs(cfg, params))
    run("claims_runs", lambda: section_claims_runs(cfg, params))
    run("kapitza", lambda: section_kapitza(cfg, params, f2.data["fig2"]))
    run("pendulum", lambda: section_pendulum(cfg))
    run("claims", lambda: section_claims(cfg, params, done))
    elapsed = time.perf_counter() - t_all
    sections = [done[k] for k in _ORDER]
    text = render(cfg, params, sections, elapsed)
    report = out / REPORT_NAME
    report.write_text(text, encoding="utf-8")
    return ReproductionResult(report=report, sections=sections, config=cfg, elapsed=elapsed)


def render(
    cfg: ReproConfig, params: AcrobotParams, sections: Sequence[Section], elapsed: float
) -> str:
    """The whole report: header, configuration, the sections in order, wall times."""
    kind = "quick (CI) run" if cfg.quick else "full run"
    lines = [
        "# Reproduction of “Analytical Solution to Global Dynamic Balance Control of the Acrobot”",
        "",
        f"Generated by `acrobot reproduce{' --quick' if cfg.quick else ''}` ({kind}), acrobot "
        f"{__version__}, engine sources sha256 `{engine_digest()[:16]}`. Every number and "
        "figure below is computed by `acrobot.analysis.reproduce`; none is typed by hand. "
        "Model and conventions: `docs/reading.md` (point masses, θp from the upward "
        "vertical, θa relative, the two readings 'literal' and 'consistent' of E and G).",
        "",
        "## Contents",
        "",
    ]
    for i, sec in enumerate(sections, 1):
        lines.append(f"{i}. [{sec.title}](#{_anchor(i, sec.title)})")
    lines += ["", "## Configuration", ""]
    prow = [(k, f"{v:g}") for k, v in params.to_dict().items()]
    lines.append(_table(["plant parameter", "value (SI)"], prow))
    lines += ["", _table(["setting", "value"], cfg.rows())]
    for i, sec in enumerate(sections, 1):
        lines += ["", f"## {i}. {sec.title}", "", sec.markdown]
    lines += ["", "## Wall time", ""]
    lines.append(
        _table(
            ["section", "wall time [s]"],
            [[s.title, f"{s.elapsed:.1f}"] for s in sections] + [["total", f"{elapsed:.1f}"]],
        )
    )
    return "\n".join(lines) + "\n"


def _anchor(i: int, title: str) -> str:
    """GitHub's heading anchor of ``## {i}. {title}``."""
    text = f"{i}. {title}".lower()
    keep = [c if c.isalnum() or c in " -_" else "" for c in text]
    return "".join(keep).strip().replace(" ", "-")


def figure_names(markdown: str) -> list[str]:
    """File names of the figures a report links (``![...](name)``)."""
    import re

    return re.findall(r"!\[[^\]]*\]\(([^)\s]+)\)", markdown)
