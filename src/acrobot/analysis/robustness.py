r"""Robustness of balance controllers: RealAIGym's test categories, adapted to balancing.

Every controller is run from the same set of perturbed upright starts (default 20 starts,
θp and θa uniform within ±2°, at rest) under each **category** of imperfection at each of
its **severities**, and a run counts as **held** when

    it did not diverge, and both wrapped joint angles stayed below ``hold_deg`` (30°) in
    magnitude at every sample of the run (``t = 0, dt, …, t_final``, default 10 s).

(The convergence box of :class:`~acrobot.criteria.ConvergenceCriterion` is also evaluated
and reported as ``converged``, but it is not the score: under persistent noise no controller
ends with its rates below 0.05 rad/s.) The **score** of a category is the fraction of runs
held at each severity, averaged over its severities (every severity has the same number of
runs, so it is also the fraction of all its runs held); the overall score is the mean of
the category scores. Higher is better; 1 is every run held. A ``nominal`` run set (no
perturbation at all) is reported beside them as a reference, not part of the mean: a
controller cannot be more robust than it is nominal.

Categories (:data:`CATEGORIES`) and their default severities:

- ``model``: model mismatch. The plant differs from the model every controller was built
  on (the caller builds them on the nominal ``params``): one parameter at a time scaled by
  ×0.75, ×0.875, ×1.125, ×1.25: the masses ``mp``, ``ma``, each link's length (``lp`` with
  ``lcp``, ``la`` with ``lca``: the link stretched), the inertias ``Ip``, ``Ia`` (skipped
  when nominally zero, as for the paper's point masses: scaling zero tests nothing); then
  viscous damping and Coulomb friction added to both joints of the plant, 0.5, 1, 2 and 4 %
  of the plant's gravity-torque scale ``G = g (mp lcp + ma (lp + lca))`` [N m] (in N m s/rad
  and N m). No randomness.
- ``velocity_noise``: Gaussian noise of std σ = 0, 0.1, …, 0.5 rad/s on both measured joint
  rates at every control step (angles measured exactly, no filter).
- ``torque_noise``: Gaussian noise of std σ = 0, 0.22, …, 1.1 N m added to the applied
  elbow torque at every step.
- ``lag``: actuator response ``τ ← τ + κ (τcmd − τ)`` once per control step (``dt``),
  κ = 0.1, 0.25, 0.5, 1, 1.5, 2 (1: ideal; κ > 1 overshoots).
- ``delay``: the controller sees the state of ``d`` steps ago, ``d dt`` = 0, 10, 20, 30,
  40 ms (rounded to whole steps).
- ``pulses``: random pushes: ``pulses_per_joint`` (2) Gaussian pulses in time on **each**
  joint, the passive one included, as generalised torques, ``a exp(−(t − μ)²/(2 s²))`` with
  ``s`` uniform in [0.01, 0.05] s, ``μ`` uniform in its own slice of [0.5 s, t_final − 0.5 s]
  (so pulses on one joint do not overlap), ``|a|`` uniform in [0.5, 1] × the severity's
  peak, random sign; peaks 5, 10, 20, 40 % of ``G``. ``pulse_mode="tip"`` instead pushes
  the tip horizontally (``2 pulses_per_joint`` pulses of ``Fx``, peak × ``G / (lp + la)``
  [N]), which acts on both joints through ``Jᵀ F``.

The loop with noise, lag, delay and pulses is the compiled kernel of
:mod:`acrobot.batch.perturbed` (RK4 with zero-order hold as everywhere in the package; with
no perturbation it gives ``simulate_many``'s states bit for bit). Reproducibility: every
random draw is pre-generated with NumPy's ``default_rng`` seeded by
``SeedSequence(seed, spawn_key=(category, severity index, start index))`` (the starts by
``spawn_key=(0,)``), so the same seed gives the same scores on any machine and thread count,
a different seed different noise; every controller sees the same draws (common random
numbers, a fair comparison).

Where this differs from RealAIGym's ``double_pendulum`` robustness benchmark
------------------------------------------------------------------------------
- **Task**: balancing from perturbed upright starts, not swing-up from hanging followed by
  stabilisation; success is staying up (the "held" rule above) rather than the final state
  being near the goal.
- **Pulses are not clipped.** In RealAIGym the perturbation torques are added to the motor
  commands before each joint's torque limit is applied, so on the acrobot (shoulder limit
  0) the shoulder pulses are clipped away and the passive joint is never pushed (a known
  flaw). Here a pulse is an external generalised torque (or tip force) on the plant, after
  the actuator: the passive joint's pulses move it (``tests/test_robustness.py``).
- **Scales**: friction and pulse amplitudes are relative to the plant's gravity-torque
  scale ``G`` (149.6 N m for the paper's 15 kg acrobot, 24.5 N m for Spong's), since
  RealAIGym's absolute values are made for its own 0.6 kg robot; the noise levels (σ up to
  0.5 rad/s and 1.1 N m) are RealAIGym's, absolute.
- **Model mismatch** scales the physical parameters one at a time (RealAIGym varies its
  own parameter set: ``m1 r1``, ``m2 r2``, ``m2``, inertias, damping, Coulomb friction and
  motor inertia); no motor-inertia model here.
- **Velocity noise** is unfiltered (RealAIGym also offers low-pass and Kalman filters);
  torque noise is added after the lag and clipped by the torque limit; the lag is applied
  per integration step ``dt`` (1 ms by default), so κ's time constant depends on ``dt``.
"""

from __future__ import annotations

import csv
import io
import math
import time
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field, replace
from typing import Any

import numpy as np

from ..batch.engine import BLOCK_ROWS, BLOCK_STEPS
from ..batch.kernels import controller_spec
from ..batch.perturbed import run_perturbed
from ..criteria import ConvergenceCriterion
from ..params import AcrobotParams
from ..simulate import RUNAWAY_RATE

__all__ = [
    "CATEGORIES",
    "CATEGORY_TITLES",
    "MODEL_CASES",
    "RobustnessConfig",
    "RobustnessResult",
    "gravity_torque_scale",
    "robustness_benchmark",
    "robustness_size",
    "robustness_starts",
]

#: The categories, in the order of the score table.
CATEGORIES: tuple[str, ...] = (
    "model",
    "velocity_noise",
    "torque_noise",
    "lag",
    "delay",
    "pulses",
)
#: Titles of the categories for tables and figures.
CATEGORY_TITLES: dict[str, str] = {
    "nominal": "nominal",
    "model": "model mismatch",
    "velocity_noise": "velocity noise",
    "torque_noise": "torque noise",
    "lag": "torque response lag",
    "delay": "measurement delay",
    "pulses": "random pulses",
}
#: Sub-cases of ``model``: scaled parameters, then added friction.
MODEL_CASES: tuple[str, ...] = ("mp", "ma", "lp", "la", "Ip", "Ia", "damping", "coulomb")
#: spawn_key[0] of the random streams: 0 for the starts, then one per category.
_STREAM = {"starts": 0, **{c: i + 1 for i, c in enumerate(CATEGORIES)}}
#: Channel codes of :mod:`acrobot.batch.perturbed` pulses.
_CH_TAU_P, _CH_TAU_A, _CH_FX = 0, 1, 2


def gravity_torque_scale(params: AcrobotParams) -> float:
    """``G = g (mp lcp + ma (lp + lca))`` [N m]: the gravity torque about the base of the
    arm held straight and horizontal; the unit of the friction and pulse severities."""
    return params.g * (params.mp * params.lcp + params.ma * (params.lp + params.lca))


def _levels(value: Any, what: str, *, low: float, strict: bool) -> tuple[float, ...]:
    try:
        vals = tuple(float(v) for v in value)
    except (TypeError, ValueError):
        raise ValueError(f"{what}: expected a list of numbers, got {value!r}") from None
    if not vals:
        raise ValueError(f"{what}: needs at least one severity")
    for v in vals:
        if not math.isfinite(v) or (v <= low if strict else v < low):
            rel = ">" if strict else ">="
            raise ValueError(f"{what} must be finite and {rel} {low:g}, got {v:g}")
    return vals


@dataclass(frozen=True)
class RobustnessConfig:
    """What :func:`robustness_benchmark` runs (module docstring for the meaning).

    Parameters
    ----------
    n_starts : int
        Perturbed upright starts (20).
    start_deg : float
        Starts uniform in ``[-start_deg, start_deg]`` on θp and θa, at rest [deg] (2).
    t_final, dt : float
        Duration (10) and RK4 / control step (1e-3) [s].
    hold_deg : float
        A run is held while both wrapped angles stay below this [deg] (30).
    categories : tuple of str
        Subset of :data:`CATEGORIES` to run (all).
    model_factors : tuple of float
        Scale factors of the ``model`` category (> 0).
    damping, coulomb : tuple of float
        Added joint damping and Coulomb friction, fractions of ``G`` (>= 0).
    velocity_noise : tuple of float
        Std of the rate noise [rad/s] (>= 0).
    torque_noise : tuple of float
        Std of the torque noise [N m] (>= 0).
    lag : tuple of float
        Response κ per step (> 0).
    delay : tuple of float
        Measurement delays [s] (>= 0).
    pulse : tuple of float
        Peak pulse amplitudes, fractions of ``G`` (>= 0).
    pulses_per_joint : int
        Pulses on each joint per run (2).
    pulse_sigma : (float, float)
        Range of the pulse widths [s] (0.01, 0.05).
    pulse_mode : {"joints", "tip"}
        Generalised torques on both joints, or horizontal tip forces.
    torque_limit : float, optional
        Run-wide elbow torque limit [N m] (with a controller's own, the tighter wins).
    """

    n_starts: int = 20
    start_deg: float = 2.0
    t_final: float = 10.0
    dt: float = 1e-3
    hold_deg: float = 30.0
    categories: tuple[str, ...] = CATEGORIES
    model_factors: tuple[float, ...] = (0.75, 0.875, 1.125, 1.25)
    damping: tuple[float, ...] = (0.005, 0.01, 0.02, 0.04)
    coulomb: tuple[float, ...] = (0.005, 0.01, 0.02, 0.04)
    velocity_noise: tuple[float, ...] = (0.0, 0.1, 0.2, 0.3, 0.4, 0.5)
    torque_noise: tuple[float, ...] = (0.0, 0.22, 0.44, 0.66, 0.88, 1.1)
    lag: tuple[float, ...] = (0.1, 0.25, 0.5, 1.0, 1.5, 2.0)
    delay: tuple[float, ...] = (0.0, 0.01, 0.02, 0.03, 0.04)
    pulse: tuple[float, ...] = (0.05, 0.1, 0.2, 0.4)
    pulses_per_joint: int = 2
    pulse_sigma: tuple[float, float] = (0.01, 0.05)
    pulse_mode: str = "joints"
    torque_limit: float | None = None

    def __post_init__(self) -> None:
        n = self.n_starts
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
            raise ValueError(f"n_starts must be a positive integer, got {n!r}")
        for name in ("start_deg", "t_final", "dt", "hold_deg"):
            v = float(getattr(self, name))
            ok = math.isfinite(v) and (v >= 0 if name == "start_deg" else v > 0)
            if not ok:
                rel = ">= 0" if name == "start_deg" else "> 0"
                raise ValueError(f"{name} must be finite and {rel}, got {v:g}")
            object.__setattr__(self, name, v)
        if self.hold_deg > 180.0:
            raise ValueError(f"hold_deg must be at most 180, got {self.hold_deg:g}")
        if int(round(self.t_final / self.dt)) < 1:
            raise ValueError(f"t_final = {self.t_final:g} is shorter than dt = {self.dt:g}")
        cats = tuple(self.categories)
        bad = [c for c in cats if c not in CATEGORIES]
        if bad or not cats or len(set(cats)) != len(cats):
            raise ValueError(
                f"categories must be distinct names from {', '.join(CATEGORIES)}, got "
                f"{', '.join(map(str, cats)) or '(none)'}"
            )
        object.__setattr__(self, "categories", cats)
        specs = {
            "model_factors": ("model scale factors", 0.0, True),
            "damping": ("added damping", 0.0, False),
            "coulomb": ("added Coulomb friction", 0.0, False),
            "velocity_noise": ("velocity noise σ", 0.0, False),
            "torque_noise": ("torque noise σ", 0.0, False),
            "lag": ("torque response κ", 0.0, True),
            "delay": ("measurement delay", 0.0, False),
            "pulse": ("pulse amplitude", 0.0, False),
        }
        for name, (what, low, strict) in specs.items():
            object.__setattr__(self, name, _levels(getattr(self, name), what, low=low,
                                                   strict=strict))  # fmt: skip
        k = self.pulses_per_joint
        if isinstance(k, bool) or not isinstance(k, (int, np.integer)) or k < 1:
            raise ValueError(f"pulses_per_joint must be a positive integer, got {k!r}")
        sig = _levels(self.pulse_sigma, "pulse widths", low=0.0, strict=True)
        if len(sig) != 2 or not sig[0] <= sig[1]:
            raise ValueError(f"pulse_sigma must be (lo, hi) [s] with 0 < lo <= hi, got {sig}")
        object.__setattr__(self, "pulse_sigma", sig)
        if self.pulse_mode not in ("joints", "tip"):
            raise ValueError(f"pulse_mode must be 'joints' or 'tip', got {self.pulse_mode!r}")
        if self.torque_limit is not None and not float(self.torque_limit) > 0:
            raise ValueError(f"torque limit must be positive, got {self.torque_limit}")
        if "pulses" in cats and self.t_final <= 1.0:
            raise ValueError("the pulses category needs t_final > 1 s (pulses in [0.5, T-0.5])")

    @classmethod
    def quick(cls, **changes: Any) -> RobustnessConfig:
        """A small configuration for smoke tests and CI: 4 starts, 3 s, two severities per
        category (the mild and the hardest of the defaults), one per friction kind."""
        base = {
            "n_starts": 4,
            "t_final": 3.0,
            "model_factors": (0.75, 1.25),
            "damping": (0.02,),
            "coulomb": (0.02,),
            "velocity_noise": (0.25, 0.5),
            "torque_noise": (0.55, 1.1),
            "lag": (0.1, 2.0),
            "delay": (0.02, 0.04),
            "pulse": (0.1, 0.4),
            "pulses_per_joint": 1,
        }
        base.update(changes)
        return cls(**base)

    def replace(self, **changes: Any) -> RobustnessConfig:
        """A copy with some fields changed (validated again)."""
        return replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        """The fields as plain Python values."""
        return {k: list(v) if isinstance(v, tuple) else v for k, v in asdict(self).items()}


# ---------------------------------------------------------------------- the cases
@dataclass(frozen=True)
class _Case:
    category: str
    case: str  # model sub-case, else the category
    index: int  # severity index within the category (the random stream)
    level: float  # the configured severity
    value: float  # in physical units
    unit: str


def _model_plant(params: AcrobotParams, case: str, level: float, g_scale: float):
    if case in ("mp", "ma", "Ip", "Ia"):
        return params.replace(**{case: level * getattr(params, case)})
    if case == "lp":
        return params.replace(lp=level * params.lp, lcp=level * params.lcp)
    if case == "la":
        return params.replace(la=level * params.la, lca=level * params.lca)
    if case == "damping":
        b = level * g_scale
        return params.replace(damping_p=params.damping_p + b, damping_a=params.damping_a + b)
    c = level * g_scale
    return params.replace(coulomb_p=params.coulomb_p + c, coulomb_a=params.coulomb_a + c)


def _cases(cfg: RobustnessConfig, params: AcrobotParams, dt: float) -> list[_Case]:
    g_scale = gravity_torque_scale(params)
    out: list[_Case] = [_Case("nominal", "nominal", 0, 0.0, 0.0, "")]  # the reference
    for cat in cfg.categories:
        if cat == "model":
            i = 0
            for case in MODEL_CASES:
                if case in ("Ip", "Ia") and getattr(params, case) == 0.0:
                    continue  # scaling a zero inertia tests nothing
                if case == "damping":
                    levels, unit, scale = cfg.damping, "N m s/rad", g_scale
                elif case == "coulomb":
                    levels, unit, scale = cfg.coulomb, "N m", g_scale
                else:
                    levels, unit, scale = cfg.model_factors, "×", 1.0
                for lv in levels:
                    out.append(_Case(cat, case, i, lv, lv * scale, unit))
                    i += 1
        elif cat == "velocity_noise":
            out += [_Case(cat, cat, i, v, v, "rad/s") for i, v in enumerate(cfg.velocity_noise)]
        elif cat == "torque_noise":
            out += [_Case(cat, cat, i, v, v, "N m") for i, v in enumerate(cfg.torque_noise)]
        elif cat == "lag":
            out += [_Case(cat, cat, i, v, v, "κ") for i, v in enumerate(cfg.lag)]
        elif cat == "delay":
            out += [_Case(cat, cat, i, v, 1e3 * round(v / dt) * dt, "ms")
                    for i, v in enumerate(cfg.delay)]  # fmt: skip
        else:
            tip = cfg.pulse_mode == "tip"
            scale = g_scale / (params.lp + params.la) if tip else g_scale
            unit = "N" if tip else "N m"
            out += [_Case(cat, cat, i, v, v * scale, unit) for i, v in enumerate(cfg.pulse)]
    return out


def _rng(seed: int, *key: int) -> np.random.Generator:
    return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=tuple(key)))


def robustness_starts(seed: int, n_starts: int, start_deg: float) -> np.ndarray:
    """The perturbed upright starts, shape (n_starts, 4): θp, θa uniform in
    ``±start_deg`` [deg → rad], at rest; from the ``"starts"`` stream of ``seed``."""
    a = math.radians(start_deg)
    ang = _rng(seed, _STREAM["starts"]).uniform(-a, a, size=(n_starts, 2))
    return np.column_stack([ang, np.zeros((n_starts, 2))])


def _pulse_rows(cfg, case: _Case, seed: int, starts, t_final: float) -> np.ndarray:
    """Pulses ``(μ, σ, a, channel)`` of the start indices ``starts``, shape (len, m, 4)."""
    k = cfg.pulses_per_joint
    channels = [_CH_FX] * (2 * k) if cfg.pulse_mode == "tip" else [_CH_TAU_P] * k + [
        _CH_TAU_A] * k  # fmt: skip
    per_channel = len(channels) if cfg.pulse_mode == "tip" else k
    t0, t1 = 0.5, t_final - 0.5
    width = (t1 - t0) / per_channel
    starts = np.asarray(starts, dtype=np.int64)
    out = np.empty((starts.size, len(channels), 4))
    for row, s in enumerate(starts):
        rng = _rng(seed, _STREAM["pulses"], case.index, int(s))
        for j, ch in enumerate(channels):
            slot = j % per_channel
            mu = t0 + width * (slot + rng.uniform())
            sigma = rng.uniform(*cfg.pulse_sigma)
            amp = case.value * rng.uniform(0.5, 1.0) * (1.0 if rng.uniform() < 0.5 else -1.0)
            out[row, j] = (mu, sigma, amp, ch)
    return out


# ------------------------------------------------------------------------- result
@dataclass
class RobustnessResult:
    """Outcome of :func:`robustness_benchmark`.

    Attributes
    ----------
    names : list of str
        Controllers, in the order given.
    runs : dict of ndarray
        One entry per run (controller × case × start), arrays of equal length:
        ``controller``, ``category``, ``case`` (model sub-case, else the category), ``index``
        (severity index), ``level`` (configured severity), ``value`` and ``unit`` (the
        severity in physical units), ``start`` (index into ``starts``), ``held``,
        ``diverged``, ``converged`` (the criterion's box over the last ``hold`` s),
        ``max_dev_deg`` (largest wrapped ``max(|θp|, |θa|)``), ``max_abs_torque`` [N m],
        ``effort`` (``Σ u² dt`` [N² m² s]).
    starts : ndarray, shape (n_starts, 4)
    params : AcrobotParams
        The nominal plant (every controller's model).
    config : RobustnessConfig
    seed : int
    labels : dict
        Controller descriptions.
    info : dict
        ``elapsed`` [s], ``gravity_torque_scale`` [N m], ``skipped`` model cases,
        ``precision`` (the kernel: ``"exact"`` or ``"fast"``).
    """

    names: list[str]
    runs: dict[str, np.ndarray]
    starts: np.ndarray
    params: AcrobotParams
    config: RobustnessConfig
    seed: int
    labels: dict[str, str] = field(default_factory=dict)
    info: dict[str, Any] = field(default_factory=dict)

    # --------------------------------------------------------------- aggregation
    def levels(self) -> list[dict[str, Any]]:
        """Per (category, case, severity, controller): ``held`` (fraction), ``converged``
        (fraction), ``max_dev_deg`` (mean over the starts), ``max_abs_torque`` (median),
        ``runs``; in the order of the runs."""
        r = self.runs
        keys = list(zip(r["category"], r["case"], r["index"], r["controller"], strict=True))
        order: dict[tuple, list[int]] = {}
        for i, k in enumerate(keys):
            order.setdefault(k, []).append(i)
        out = []
        for (cat, case, idx, name), ii in order.items():
            ii = np.asarray(ii)
            out.append({
                "category": cat, "case": case, "index": int(idx), "controller": name,
                "level": float(r["level"][ii[0]]), "value": float(r["value"][ii[0]]),
                "unit": str(r["unit"][ii[0]]), "runs": int(ii.size),
                "held": float(np.mean(r["held"][ii])),
                "converged": float(np.mean(r["converged"][ii])),
                "max_dev_deg": float(np.mean(r["max_dev_deg"][ii])),
                "max_abs_torque": float(np.median(r["max_abs_torque"][ii])),
            })  # fmt: skip
        return out

    def scores(self) -> dict[str, dict[str, float]]:
        """``scores[controller][category]``: fraction held averaged over the category's
        severities; ``scores[controller]["mean"]``: the mean over the categories;
        ``scores[controller]["nominal"]``: the fraction held without any perturbation (a
        reference, not part of the mean)."""
        lv = self.levels()
        out: dict[str, dict[str, float]] = {}
        for name in self.names:
            row = {}
            for cat in ("nominal", *self.config.categories):
                vals = [d["held"] for d in lv if d["controller"] == name and d["category"] == cat]
                row[cat] = float(np.mean(vals)) if vals else math.nan
            row["mean"] = float(np.mean([row[c] for c in self.config.categories]))
            out[name] = row
        return out

    # --------------------------------------------------------------- formatting
    def describe(self) -> str:
        """One line: starts, run (and the kernel, if not the exact one), the held rule, the
        seed."""
        c = self.config
        kernel = ", fast SIMD kernel" if self.info.get("precision") == "fast" else ""
        return (
            f"{c.n_starts} starts within ±{c.start_deg:g}° of upright at rest, "
            f"t_final = {c.t_final:g} s, dt = {c.dt:g} s{kernel}, seed {self.seed}; held = not "
            f"diverged and |θp|, |θa| < {c.hold_deg:g}° (wrapped) throughout"
        )

    def _score_cells(self) -> tuple[list[str], list[list[str]]]:
        cats = ["nominal", *self.config.categories]
        head = ["controller", *(CATEGORY_TITLES[c] for c in cats), "mean"]
        sc = self.scores()
        body = [[n, *(f"{sc[n][c]:.3f}" for c in cats), f"{sc[n]['mean']:.3f}"]
                for n in self.names]  # fmt: skip
        return head, body

    def table(self) -> str:
        """Scores as an aligned plain-text table (fraction held; 1 = every run held)."""
        head, body = self._score_cells()
        widths = [max(len(r[j]) for r in [head, *body]) for j in range(len(head))]
        lines = ["  ".join(c.ljust(w) if j == 0 else c.rjust(w)
                           for j, (c, w) in enumerate(zip(r, widths, strict=True)))
                 for r in [head, *body]]  # fmt: skip
        return "\n".join([lines[0], "-" * len(lines[0]), *lines[1:]])

    def to_markdown(self) -> str:
        """Scores as Markdown, with the plant, the set-up and the rule stated."""
        head, body = self._score_cells()
        p = self.params
        out = [
            f"Robustness scores (fraction of runs held, averaged over severities). Plant: "
            f"mp = {p.mp:g} kg, ma = {p.ma:g} kg, lp = {p.lp:g} m, la = {p.la:g} m; "
            f"G = {self.info.get('gravity_torque_scale', math.nan):.4g} N m. "
            f"{self.describe()}.",
            "",
            "| " + " | ".join(head) + " |",
            "|" + "|".join(["---"] + ["---:"] * (len(head) - 1)) + "|",
            *("| " + " | ".join(r) + " |" for r in body),
        ]
        out += [
            "",
            "nominal: no perturbation (a reference, not in the mean); mean: of the "
            "category scores.",
        ]
        skipped = self.info.get("skipped") or []
        if skipped:
            out += ["", f"Model cases skipped (zero nominal value): {', '.join(skipped)}."]
        return "\n".join(out) + "\n"

    def scores_csv(self) -> str:
        """Scores as CSV: one row per controller, a column per category and ``mean``."""
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        cats = ["nominal", *self.config.categories]
        w.writerow(["controller", *cats, "mean"])
        sc = self.scores()
        for n in self.names:
            w.writerow([n, *(repr(sc[n][c]) for c in cats), repr(sc[n]["mean"])])
        return buf.getvalue()

    def levels_csv(self) -> str:
        """:meth:`levels` as CSV, one row per (category, case, severity, controller)."""
        cols = ("category", "case", "index", "level", "value", "unit", "controller", "runs",
                "held", "converged", "max_dev_deg", "max_abs_torque")  # fmt: skip
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(cols)
        for d in self.levels():
            w.writerow([repr(d[c]) if isinstance(d[c], float) else d[c] for c in cols])
        return buf.getvalue()


# ------------------------------------------------------------------------ the runs
#: Bytes kept per run in a :class:`RobustnessResult` and its aggregation (the 14 ``runs``
#: columns, 8 bytes each or 1 for the flags, and the kernel outputs they are made from).
BYTES_PER_RUN = 160


def robustness_size(
    config: RobustnessConfig, params: AcrobotParams, n_controllers: int
) -> dict[str, int]:
    """What :func:`robustness_benchmark` would compute, before computing it.

    Returns
    -------
    dict
        ``cases`` (perturbation cases, the nominal one included), ``runs`` (cases x
        controllers x starts), ``steps`` (trajectory-steps), ``bytes`` (an estimate of the
        memory of the result: ``runs * BYTES_PER_RUN``; the working memory of the blocks is
        bounded apart from it).
    """
    n = int(round(config.t_final / config.dt))
    cases = len(_cases(config, params, config.dt))
    runs = cases * int(n_controllers) * config.n_starts
    return {"cases": cases, "runs": runs, "steps": runs * n, "bytes": runs * BYTES_PER_RUN}


def robustness_benchmark(
    controllers: Mapping[str, Any],
    params: AcrobotParams,
    config: RobustnessConfig | None = None,
    seed: int = 0,
    *,
    workers: int | None = None,
    labels: Mapping[str, str] | None = None,
    criterion: ConvergenceCriterion | None = None,
    progress: bool | None = None,
    precision: str = "exact",
) -> RobustnessResult:
    """Run every controller through every category and severity of ``config``.

    Parameters
    ----------
    controllers : mapping name -> controller
        Built-in controllers (with a compiled twin: ``kernel_spec()``), each built on the
        nominal model ``params`` (they keep it under model mismatch).
    params : AcrobotParams
        The nominal plant.
    config : RobustnessConfig, optional
        Default ``RobustnessConfig()``; :meth:`RobustnessConfig.quick` for a smoke test.
    seed : int
        Seed of every random draw (>= 0).
    workers : int, optional
        numba threads (default all); the results do not depend on it.
    labels : mapping name -> str, optional
        Controller descriptions.
    criterion : ConvergenceCriterion, optional
        For the reported ``converged`` (not the score); default ``ConvergenceCriterion()``.
    progress : bool, optional
        tqdm bar (trajectory-steps) on stderr; default only when stderr is a terminal.
    precision : {"exact", "fast"}
        The perturbed-loop kernel (:func:`acrobot.batch.perturbed.run_perturbed`):
        ``"exact"`` (default) the scalar one, ``"fast"`` the SIMD one of
        :mod:`acrobot.batch.simd_perturbed` (every category; equal to rounding, so a run on
        the edge of being held may differ). ``info["precision"]`` and :meth:`describe`
        say which ran.

    Runs are computed in blocks of about :data:`acrobot.batch.engine.BLOCK_STEPS`
    trajectory-steps, the random draws of a block only (bounded working memory, Ctrl-C
    honoured between two blocks); the results do not depend on the blocks.

    Returns
    -------
    RobustnessResult

    Raises
    ------
    ValueError
        No controllers, a controller without a compiled twin, a bad seed, config or
        precision.
    """
    if precision not in ("exact", "fast"):
        raise ValueError(f"precision must be 'exact' or 'fast', got {precision!r}")
    cfg = RobustnessConfig() if config is None else config
    if not isinstance(cfg, RobustnessConfig):
        raise ValueError(f"config must be a RobustnessConfig, got {config!r}")
    if not isinstance(params, AcrobotParams):
        raise ValueError(f"params must be AcrobotParams, got {type(params).__name__}")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
    seed = int(seed)
    if not isinstance(controllers, Mapping) or not controllers:
        raise ValueError("controllers must be a non-empty mapping name -> controller")
    names = list(controllers)
    specs = []
    for name in names:
        spec = controller_spec(controllers[name])
        if spec is None:
            raise ValueError(f"controller {name!r} has no compiled twin (kernel_spec)")
        specs.append(spec)
    crit = ConvergenceCriterion() if criterion is None else criterion

    dt = cfg.dt
    n = int(round(cfg.t_final / dt))
    t_final = n * dt
    starts = robustness_starts(seed, cfg.n_starts, cfg.start_deg)
    S, C = cfg.n_starts, len(names)
    # rows of a case, controller-major: row j = c S + s (built per block, not all at once)
    nominal = params.plant_array()[None, :]
    limit = math.inf if cfg.torque_limit is None else float(cfg.torque_limit)
    g_scale = gravity_torque_scale(params)
    cases = _cases(cfg, params, dt)
    skipped = [c for c in ("Ip", "Ia") if "model" in cfg.categories and getattr(params, c) == 0]

    rows = C * S  # per case, controller-major: row c S + s
    total = len(cases) * rows
    k_fail = np.empty(total, dtype=np.int64)
    last_out = np.empty(total, dtype=np.int64)
    max_dev = np.empty(total)
    max_abs_torque = np.empty(total)
    effort = np.empty(total)
    # rows per compiled call: about BLOCK_STEPS trajectory-steps (Ctrl-C between calls,
    # noise drawn per block: the working memory stays bounded whatever n_starts)
    block = max(1, min(BLOCK_ROWS, BLOCK_STEPS // (n + 1)))
    t0 = time.perf_counter()
    bar = _progress_bar(progress, total * n, "robustness")
    try:
        for ci, case in enumerate(cases):
            p_rows = nominal
            if case.category == "model":
                p_rows = _model_plant(params, case.case, case.level, g_scale).plant_array()[None]
            for j0 in range(0, rows, block):
                j1 = min(rows, j0 + block)
                c_b, s_b = np.divmod(np.arange(j0, j1), S)
                out = _run_case_block(case, p_rows, specs, starts[s_b], c_b, s_b, cfg, seed,
                                      n, dt, t_final, crit, limit, workers,
                                      precision)  # fmt: skip
                at = slice(ci * rows + j0, ci * rows + j1)
                k_fail[at] = out["k_fail"]
                last_out[at] = out["last_out"]
                max_dev[at] = out["max_dev"]
                max_abs_torque[at] = out["max_abs_torque"]
                effort[at] = out["effort"]
                bar.update((j1 - j0) * n)
    finally:
        bar.close()
    elapsed = time.perf_counter() - t0

    def per_case(values, dtype=None) -> np.ndarray:
        return np.repeat(np.array(values, dtype=dtype), rows)

    t = np.arange(n + 1) * dt
    diverged = k_fail >= 0
    settle = t[np.clip(last_out + 1, 0, n)]
    converged = ~diverged & (last_out != n) & (t[-1] - settle >= crit.hold - 1e-12)
    runs = {
        "controller": np.tile(np.repeat(np.array(names, dtype=object), S), len(cases)),
        "category": per_case([c.category for c in cases], object),
        "case": per_case([c.case for c in cases], object),
        "index": per_case([c.index for c in cases]),
        "level": per_case([c.level for c in cases]),
        "value": per_case([c.value for c in cases]),
        "unit": per_case([c.unit for c in cases], object),
        "start": np.tile(np.arange(S), C * len(cases)),
        "held": ~diverged & (max_dev < math.radians(cfg.hold_deg)),
        "diverged": diverged,
        "converged": converged,
        "max_dev_deg": np.degrees(max_dev),
        "max_abs_torque": max_abs_torque,
        "effort": effort,
    }
    lab = {k: (labels or {}).get(k, repr(controllers[k])) for k in names}
    return RobustnessResult(
        names=names,
        runs=runs,
        starts=starts,
        params=params,
        config=cfg,
        seed=seed,
        labels=lab,
        info={
            "elapsed": elapsed,
            "gravity_torque_scale": g_scale,
            "skipped": skipped,
            "steps": len(k_fail) * n,
            "precision": precision,
        },  # fmt: skip
    )


def _run_case_block(case: _Case, p_rows, specs, x0s, c_idx, s_idx, cfg, seed, n, dt,
                    t_final, crit, limit, workers, precision) -> dict[str, np.ndarray]:  # fmt: skip
    """Rows ``x0s`` (controllers ``c_idx``, starts ``s_idx``) of one case: the perturbation's
    draws for those starts only (each start has its own random stream, so a block draws
    exactly what the whole case would), then the perturbed kernel."""
    kw: dict[str, Any] = {}
    starts, local = np.unique(s_idx, return_inverse=True)
    stream = _STREAM.get(case.category, 0)
    if case.category == "velocity_noise":
        kw["vnoise"] = np.stack([case.level * _rng(seed, stream, case.index, int(s))
                                 .standard_normal((n + 1, 2)) for s in starts])  # fmt: skip
        kw["v_idx"] = local
    elif case.category == "torque_noise":
        kw["tnoise"] = np.stack([case.level * _rng(seed, stream, case.index, int(s))
                                 .standard_normal(n + 1) for s in starts])  # fmt: skip
        kw["t_idx"] = local
    elif case.category == "lag":
        kw["lags"] = case.level
    elif case.category == "delay":
        kw["delays"] = int(round(case.level / dt))
    elif case.category == "pulses":
        kw["pulses"] = _pulse_rows(cfg, case, seed, starts, t_final)
        kw["q_idx"] = local
    return run_perturbed(p_rows, specs, x0s, n, dt, c_idx=c_idx, runaway=RUNAWAY_RATE,
                         ang_tol=crit.angle_tol, rate_tol=crit.rate_tol, torque_limit=limit,
                         workers=workers, precision=precision, **kw)  # fmt: skip


def _progress_bar(enabled: bool | None, total: int, label: str):
    """tqdm bar on stderr counting trajectory-steps; by default only on a terminal."""
    import sys

    from tqdm import tqdm

    show = sys.stderr.isatty() if enabled is None else bool(enabled)
    return tqdm(total=total, unit="step", unit_scale=True, desc=label, file=sys.stderr,
                disable=not show, dynamic_ncols=True, leave=False)  # fmt: skip
