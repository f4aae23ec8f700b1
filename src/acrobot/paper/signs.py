"""Sections "Other gain signs" and "Kpr and the posture".

The paper prints ``Kvr = −900`` beside three positive gains, and never states its sign
convention for the radial terms (``docs/reading.md``, defect 14): :func:`section_signs` runs
every sign pattern of the printed magnitudes, so that each convergence claim can be checked
"with another gain sign". Sec. III: "if Kpr is set to zero the final statically unstable
equilibrium position of the Acrobot may correspond to one in which the Acrobot is 'hunched
over'": :func:`section_posture` compares Kpr = 0 with the printed Kpr from the Fig. 3 state.
"""

from __future__ import annotations

import itertools

import numpy as np

from ..analysis.outcomes import run_summary, tail_pass
from ..analysis.structure import linear_eigs
from ..controllers import ComSip
from ..controllers.com_sip import PAPER_GAINS
from ..params import AcrobotParams
from ..simulate import simulate
from . import markdown as md
from .config import FIG3_X0_DEG, FIG4_PUSH, VARIANT_NAMES, ReproConfig
from .section import Section, SectionSpec

__all__ = ["section_posture", "section_signs", "SPEC_POSTURE", "SPEC_SIGNS"]

_SIGN_HEADERS = [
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
]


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
            ctrl = ComSip(params, gains=g, variant=variant)
            ev, _ = linear_eigs(params, ctrl)
            res = simulate_many(
                params, ctrl, x0s, cfg.rest_t, cfg.dt, push=pushes, workers=cfg.workers
            )
            tail = tail_pass(
                params,
                ctrl,
                res.x_final,
                ~res.diverged,
                cfg.hold,
                cfg.dt,
                ctrl.r_des,  # type: ignore[arg-type]  # r_des is a float after __post_init__
                cfg.workers,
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
                    md.gains(g),
                    md.g(info["max_re"], 3),
                    md.yes(info["fig3"]),
                    md.yes(info["fig3_ths"]),
                    md.yes(info["fig4"]),
                    md.yes(info["near"]),
                    md.pct(info["grid_j2"]),
                    md.pct(info["grid_ths2"]),
                    md.pct(info["grid_div"]),
                ]
            )
    body = [
        f"Every sign pattern of the printed magnitudes {md.gains(mags)}, {cfg.rest_t:g} s "
        f"at dt = {cfg.dt:g} s, judged over the {cfg.hold:g} s after it; the grid is "
        f"{cfg.sign_n} × {cfg.sign_n} initial (θp, θa) over [−180°, 180°) at rest. "
        "'max Re λ' is the largest real part of the linearisation at upright.",
        "",
        md.table(_SIGN_HEADERS, rows),
    ]
    return Section("signs", "Other gain signs", "\n".join(body), {}, data)


def section_posture(cfg: ReproConfig, params: AcrobotParams) -> Section:
    """The Fig. 3 state with Kpr = 0 against the printed Kpr: the CoM radius and the posture.

    ``data[variant]["kpr0"]`` and ``["kpr"]``: ``rs_mean`` [m] and ``rate_max`` [rad/s] over
    the last 5 s, the final state ``x_end`` and CoM angle ``ths_end`` [rad].
    """
    data = {}
    x0 = np.radians(np.asarray(FIG3_X0_DEG, dtype=float))
    rows = []
    for variant in VARIANT_NAMES:
        out = {}
        for kpr in (0.0, PAPER_GAINS[2]):
            g = (PAPER_GAINS[0], PAPER_GAINS[1], kpr, PAPER_GAINS[3])
            ctrl = ComSip(params, gains=g, variant=variant)
            tr = simulate(params, ctrl, x0, cfg.fig3_t, cfg.dt, engine="compiled")
            s = run_summary(tr, ctrl.r_des, cfg.hold, last=5.0)  # type: ignore[arg-type]  # r_des is a float after __post_init__
            key = "kpr0" if kpr == 0 else "kpr"
            out[key] = {
                "rs_mean": s.rs_mean,
                "rate_max": s.rate_max,
                "x_end": tr.x[-1].copy(),
                "ths_end": float(tr.sip[-1, 0]),
            }
            rows.append(
                [
                    variant,
                    md.gains(g),
                    md.g(s.rs_mean, 4),
                    f"[{md.g(s.rs_min, 3)}, {md.g(s.rs_max, 3)}]",
                    md.g(s.rate_max, 3),
                    f"θp = {md.deg(tr.x[-1, 0])}, θa = {md.deg(tr.x[-1, 1])}, θs = "
                    f"{md.deg(float(tr.sip[-1, 0]))}",
                ]
            )
        data[variant] = out
    body = [
        f"From the Fig. 3 state, {cfg.fig3_t:g} s: the CoM radius over the last 5 s with and "
        f"without the radial stiffness Kpr (r_des = {md.g(params.r_upright, 7)} m), and the "
        "final posture ('at rest': joint rates below 0.05 rad/s over the last 5 s).",
        "",
        md.table(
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


SPEC_SIGNS = SectionSpec("signs", lambda ctx: section_signs(ctx.cfg, ctx.params))
SPEC_POSTURE = SectionSpec("claims_runs", lambda ctx: section_posture(ctx.cfg, ctx.params))
