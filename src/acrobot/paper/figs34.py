"""Sections "Fig. 3" and "Fig. 4": the paper's two examples with the printed gains (sec. IV).

Fig. 3: from ``θp = 10°, θa = −35°`` at rest, "an initial crossover between the θa and θp",
then a torque that "oscillates with diminishing amplitude" to upright. Fig. 4: upright at rest,
"a 5N force at the endpoint of the distal linkage for 3 seconds", then back to upright. Both
variants; each run summarised by :func:`~acrobot.analysis.outcomes.run_summary`.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..analysis.outcomes import RunSummary, run_summary
from ..controllers import ComSip
from ..controllers.com_sip import PAPER_GAINS
from ..params import AcrobotParams
from ..simulate import Push, simulate
from . import markdown as md
from .config import FIG3_X0_DEG, FIG4_PUSH, VARIANT_NAMES, ReproConfig
from .section import Section, SectionSpec

__all__ = [
    "section_fig3",
    "section_fig4",
    "summary_row",
    "SUMMARY_HEADERS",
    "SPEC_FIG3",
    "SPEC_FIG4",
]

#: Columns of :func:`summary_row`.
SUMMARY_HEADERS = [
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


def summary_row(name: str, s: RunSummary) -> list[str]:
    """A table row of a :func:`~acrobot.analysis.outcomes.run_summary`."""
    settle = f"yes, settles at {s.settle:.3g} s" if s.converged else "no"
    settle5 = f"yes, {s.settle5:.3g} s" if s.converged5 else "no"
    w = s.window
    return [
        name,
        settle,
        settle5,
        md.yes(w["com_2"]),
        md.yes(w["ths_2"]),
        f"[{md.deg(s.ths_min)}, {md.deg(s.ths_max)}]",
        f"[{md.g(s.rs_min)}, {md.g(s.rs_max)}]",
        f"[{md.deg(s.thp_min)}, {md.deg(s.thp_max)}]",
        f"[{md.deg(s.tha_min)}, {md.deg(s.tha_max)}]",
        f"{md.g(s.tha_turns)} ({'helicopter' if s.helicopter else 'no helicopter'})",
        md.g(s.tau_peak, 4),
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
        ctrl = ComSip(params, gains=PAPER_GAINS, variant=variant)
        tr = simulate(params, ctrl, x0, cfg.fig3_t, cfg.dt, engine="compiled")
        s = run_summary(tr, ctrl.r_des, cfg.hold, last=5.0)  # type: ignore[arg-type]  # r_des is a float after __post_init__
        data[variant] = s.to_dict()
        rows.append(summary_row(variant, s))
        figures[f"fig3_{variant}.png"] = plot_trajectory(
            tr, title=f"Fig. 3 ({variant}): gains {md.gains(PAPER_GAINS)}, θp = 10°, θa = −35°"
        )
    body = [
        f"Printed gains {md.gains(PAPER_GAINS)}, θp = 10°, θa = −35° at rest, {cfg.fig3_t:g} s, "
        f"RK4 at dt = {cfg.dt:g} s with the torque held over each step. 'Settles' is the "
        "project's criterion (joint box held over the last 2 s, settle time = entry into the "
        "box for good); the CoM columns judge the last 2 s; ranges are over the last 5 s "
        "(angles unwrapped, rs = CoM distance from the base, r_des = "
        f"{md.g(params.r_upright, 7)} m).",
        "",
        md.table(SUMMARY_HEADERS, rows),
    ]
    for variant in VARIANT_NAMES:
        body += ["", md.figure(f"fig3_{variant}.png", f"Fig. 3, {variant} variant.")]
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
    rows, figures = [], {}
    data: dict[str, dict[str, Any]] = {}
    for variant in VARIANT_NAMES:
        ctrl = ComSip(params, gains=PAPER_GAINS, variant=variant)
        data[variant] = {}
        for name, push in cases.items():
            tr = simulate(
                params, ctrl, np.zeros(4), cfg.fig4_t, cfg.dt, push=push, engine="compiled"
            )
            s = run_summary(tr, ctrl.r_des, cfg.hold, last=5.0)  # type: ignore[arg-type]  # r_des is a float after __post_init__
            during = tr.t < p.t_end
            data[variant][name] = s.to_dict() | {
                "ths_push_max": float(np.max(np.abs(tr.sip[during, 0])))
            }
            rows.append(summary_row(f"{variant}, {name}", s))
            if name == "+x, 3 s":
                figures[f"fig4_{variant}.png"] = plot_trajectory(
                    tr,
                    title=f"Fig. 4 ({variant}): 5 N at the tip (+x) for 3 s, gains "
                    f"{md.gains(PAPER_GAINS)}",
                )
    body = [
        f"Upright at rest, printed gains {md.gains(PAPER_GAINS)}, {cfg.fig4_t:g} s at dt = "
        f"{cfg.dt:g} s. The paper gives no direction for its 5 N force (`docs/reading.md`, "
        "defect 6): taken **horizontal at the distal tip, +x** (to the right), over "
        f"[{p.t_start:g}, {p.t_end:g}) s (shaded in the figures), mapped to the joints by the "
        "tip Jacobian. The −x push and a push that never ends (the paper: the system would "
        "then settle in a statically unstable posture balancing it) are run too.",
        "",
        md.table(SUMMARY_HEADERS, rows),
    ]
    for variant in VARIANT_NAMES:
        body += [
            "",
            md.figure(f"fig4_{variant}.png", f"Fig. 4, {variant} variant (push shaded)."),
        ]
    return Section("fig4", "Fig. 4: a 5 N push for 3 s", "\n".join(body), figures, data)


SPEC_FIG3 = SectionSpec("fig3", lambda ctx: section_fig3(ctx.cfg, ctx.params))
SPEC_FIG4 = SectionSpec("fig4", lambda ctx: section_fig4(ctx.cfg, ctx.params))
