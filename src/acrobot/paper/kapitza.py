"""Sections on the paper's proof (sec. III): the Kapitza analysis of the Acrobot, and the
classic Kapitza pendulum the method is validated on.

:func:`section_kapitza`: the effective potentials (eq. 47) of the Fig. 2 run
(:mod:`acrobot.analysis.kapitza.acrobot`) and the prediction "the minimum of U_eff is at
upright" against convergence over a grid. :func:`section_pendulum`: the thresholds of the
inverted pendulum on a vibrated pivot by three methods (:mod:`acrobot.analysis.kapitza.pendulum`)
against the textbook criterion.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..analysis.kapitza.fig2 import Fig2Data
from ..analysis.kapitza.pendulum import pendulum_threshold_omega, stability_chart
from ..analysis.kapitza.prediction import kapitza_prediction_vs_convergence
from ..controllers import ComSip
from ..controllers.com_sip import PAPER_GAINS
from ..params import AcrobotParams
from . import markdown as md
from .config import VARIANT_NAMES, ReproConfig
from .fig2 import fig2_runs
from .section import Section, SectionSpec

__all__ = ["section_kapitza", "section_pendulum", "SPEC_KAPITZA", "SPEC_PENDULUM"]

_POTENTIAL_HEADERS = [
    "variant",
    "fast ω",
    "tangential U_eff min",
    "measured slow-force min",
    "simulated slow θs",
    "radial U_eff min",
    "simulated slow rs",
    "predicted stable",
]
_PENDULUM_HEADERS = [
    "a/l",
    "textbook [rad/s]",
    "Floquet [rad/s]",
    "effective [rad/s]",
    "simulate [rad/s]",
    "effective vs Floquet",
    "simulate vs Floquet",
    "textbook vs Floquet",
]


def _potential_row(variant: str, d: Fig2Data) -> tuple[dict[str, Any], list[str]]:
    k = d.analysis
    tg, rd = k.tangential, k.radial
    info = {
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
    row = [
        variant,
        f"{md.g(k.omega, 4)} rad/s ({k.omega_source})",
        f"{md.deg(tg.X_min)}{'' if tg.interior else ' (edge of range)'}",
        md.deg(tg.X_min_slow),
        md.deg(tg.X_sim),
        f"{md.g(rd.X_min, 4)} m{'' if rd.interior else ' (edge)'}",
        f"{md.g(rd.X_sim, 4)} m",
        md.yes(k.predicted_stable),
    ]
    return info, row


def _confusion(cfg: ReproConfig, params: AcrobotParams) -> tuple[dict, list[list[Any]], int]:
    """The prediction-vs-convergence matrices of both variants on the ``kapitza_n``² grid."""
    th = np.radians(np.linspace(-180.0, 180.0, cfg.kapitza_n, endpoint=False))
    x0s = np.array([[a, b, 0.0, 0.0] for a in th for b in th])
    data, rows = {}, []
    for variant in VARIANT_NAMES:
        res = kapitza_prediction_vs_convergence(
            params,
            ComSip(params, gains=PAPER_GAINS, variant=variant),
            x0s,
            cfg.kapitza_t,
            cfg.dt,
            record_every=1,
            workers=cfg.workers,
        )
        status = {s: int(np.sum(res.status == s)) for s in sorted(set(res.status))}
        data[variant] = {
            "joint": res.confusion,
            "slow": res.confusion_slow,
            "status": status,
            "n": int(x0s.shape[0]),
        }
        for actual, cm in (
            ("joint 2° converged", res.confusion),
            ("slow θs within 2° (CoM balanced)", res.confusion_slow),
        ):
            rows.append(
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
    return data, rows, int(x0s.shape[0])


def section_kapitza(
    cfg: ReproConfig, params: AcrobotParams, fig2: dict[str, Fig2Data] | None = None
) -> Section:
    """Effective potentials of the Fig. 2 run and the Kapitza prediction over a grid.

    ``fig2``: the ``Fig2Data`` per variant of the section "Fig. 2" (recomputed if absent).
    The prediction-vs-convergence matrix uses the printed gains on a ``cfg.kapitza_n``² grid
    at rest, ``cfg.kapitza_t`` s at ``cfg.dt``, every sample analysed.
    """
    from ..viz.kapitza import plot_effective_potential

    if fig2 is None:
        fig2 = fig2_runs(cfg, params)
    rows, figures = [], {}
    data: dict[str, Any] = {"fig2": {}}
    for variant, d in fig2.items():
        data["fig2"][variant], row = _potential_row(variant, d)
        rows.append(row)
        figures[f"kapitza_potentials_{variant}.png"] = plot_effective_potential(
            d.analysis,
            title=f"Fig. 2 case ({variant}): U, U_eff (47) and the measured slow potential",
        )
    data["confusion"], conf_rows, _ = _confusion(cfg, params)
    body = [
        "The Fig. 2 run (section 'Fig. 2') analysed by `kapitza_analysis`: equivalent "
        "tangential and radial forces at the CoM (the base reaction on the CoM point), split "
        "at the fast period (moving average over one period), Fourier coefficients of the fast "
        "part over sliding one-period windows binned by the slow coordinate, and "
        "U_eff = U + Σ (a_k² + b_k²)/(4 m ω² k²) (eq. 47) with U = gravity. The prediction "
        "'stable' needs a clear fast forcing and an interior tangential minimum within 2° of "
        "upright.",
        "",
        md.table(_POTENTIAL_HEADERS, rows),
        "",
        f"Prediction ('U_eff has its minimum at upright') against the outcome, printed gains "
        f"{md.gains(PAPER_GAINS)}, {cfg.kapitza_n} × {cfg.kapitza_n} initial (θp, θa) over "
        f"[−180°, 180°) at rest, {cfg.kapitza_t:g} s at dt = {cfg.dt:g} s, every sample "
        "analysed (positive = stable):",
        "",
        md.table(["variant", "actual", "TP", "FP", "FN", "TN", "analysis status"], conf_rows),
    ]
    for variant in fig2:
        body += [
            "",
            md.figure(
                f"kapitza_potentials_{variant}.png",
                f"Effective potentials of the Fig. 2 run ({variant}).",
            ),
        ]
    return Section("kapitza", "Kapitza analysis of the Acrobot", "\n".join(body), figures, data)


def _threshold_row(rec: dict[str, float]) -> list[str]:
    w_f, w_e, w_s, w_t = rec["floquet"], rec["effective"], rec["simulate"], rec["textbook"]
    return [
        md.g(rec["ratio"]),
        md.g(w_t, 5),
        md.g(w_f, 5),
        md.g(w_e, 5),
        md.g(w_s, 5),
        f"{100 * (w_e / w_f - 1):+.3f} %",
        f"{100 * (w_s / w_f - 1):+.3f} %" if math.isfinite(w_s) else "–",
        f"{100 * (w_t / w_f - 1):+.3f} %",
    ]


def _worst(recs: list[dict[str, float]], key: str) -> float:
    """Largest ``|threshold / Floquet − 1|`` of method ``key`` over ``recs`` (NaN if none)."""
    return max((abs(rec[key] / rec["floquet"] - 1) for rec in recs), default=math.nan)


def section_pendulum(cfg: ReproConfig) -> Section:
    """The classic Kapitza pendulum (l = 1 m, g = 9.81 m/s²): three methods, the textbook.

    Thresholds ``pendulum_threshold_omega`` by the Floquet, effective-potential and simulation
    methods for ``cfg.pendulum_ratios`` (simulation for ``cfg.pendulum_sim_ratios``), their
    errors against Floquet (the exact linear boundary), the textbook ``a²ω² > 2 g l``; the
    Floquet chart over a grid of ``a/l`` and ``ω``.
    """
    from ..viz.kapitza import plot_pendulum_chart

    length, g = 1.0, 9.81
    data: dict[str, Any] = {"rows": []}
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
        data["rows"].append(
            {"ratio": r, "floquet": w_f, "effective": w_e, "simulate": w_s, "textbook": w_t}
        )
    recs = data["rows"]
    ratios = np.linspace(0.005, max(cfg.pendulum_ratios) * 1.5, cfg.chart_ratios)
    all_w = [x for rec in recs for x in (rec["floquet"], rec["textbook"])]
    omegas = np.geomspace(0.5 * min(all_w), 2.0 * max(all_w), cfg.chart_omegas)
    chart = stability_chart(ratios, omegas, length, g, "floquet")
    figures = {"kapitza_pendulum.png": plot_pendulum_chart(ratios, omegas, chart, recs, length, g)}
    small = [rec for rec in recs if rec["ratio"] <= 0.05 + 1e-12]
    data["eff_err_small"] = _worst(small, "effective")
    data["text_err_small"] = _worst(small, "textbook")
    data["sim_err"] = _worst([rec for rec in recs if math.isfinite(rec["simulate"])], "simulate")
    data["eff_err_max"] = max(abs(rec["effective"] / rec["floquet"] - 1) for rec in recs)
    body = [
        "Rigid inverted pendulum, l = 1 m, g = 9.81 m/s², pivot moving vertically as a cos ωt. "
        "Threshold ω above which upright is stable: **Floquet** (monodromy of the linearised "
        "equation over one period, the exact linear boundary), **effective** (the project's "
        "own eq. (47) code on the sampled pivot forcing), **simulate** (the nonlinear "
        "pendulum from 0.05 rad), and the **textbook** first-order criterion a²ω² = 2gl.",
        "",
        md.table(_PENDULUM_HEADERS, [_threshold_row(rec) for rec in recs]),
        "",
        f"Largest error of the effective method against Floquet for a/l ≤ 0.05: "
        f"{md.pct3(data['eff_err_small'])}; over all a/l above: "
        f"{md.pct3(data['eff_err_max'])}. "
        f"Simulation against Floquet: at most {md.pct3(data['sim_err'])}.",
        "",
        md.figure(
            "kapitza_pendulum.png",
            "Stability chart: Floquet-stable region (shaded), "
            "thresholds of the three methods and the textbook criterion.",
        ),
    ]
    return Section("pendulum", "The classic Kapitza pendulum", "\n".join(body), figures, data)


SPEC_KAPITZA = SectionSpec(
    "kapitza",
    lambda ctx: section_kapitza(ctx.cfg, ctx.params, ctx.data("fig2")["fig2"]),
    needs=("fig2",),
)
SPEC_PENDULUM = SectionSpec("pendulum", lambda ctx: section_pendulum(ctx.cfg))
