"""Section "The denominator of eq. (25)": the paper's "always nonzero" (defect 7), measured.

:func:`~acrobot.analysis.denominator.denominator_study` over the whole state space, drawn by
:func:`~acrobot.viz.denominator.plot_denominator`.
"""

from __future__ import annotations

from ..analysis.denominator import denominator_study
from ..analysis.kapitza.fig2 import FIG2_GAINS
from ..controllers import ComSip
from ..controllers.com_sip import PAPER_GAINS
from ..params import AcrobotParams
from . import markdown as md
from .config import VARIANT_NAMES, ReproConfig
from .section import Section, SectionSpec

__all__ = ["section_denominator", "SPEC"]


def section_denominator(cfg: ReproConfig, params: AcrobotParams) -> Section:
    """The denominator ``A + Mp P`` of eq. (25) over the state space.

    Evaluated by the controller's own compiled core on a ``cfg.den_n``² grid of angles at rest;
    its dependence on the rates (``cfg.den_samples`` random states, rates within ±10 rad/s),
    on θp (spread along θp at fixed θa) and on the variant and gains (checked against
    :meth:`ComSip.terms`); its minimum magnitude refined by a bounded scalar minimisation in θa.
    """
    from ..viz.denominator import plot_denominator

    ctrls = [
        ComSip(params, gains=g, variant=v) for v in VARIANT_NAMES for g in (PAPER_GAINS, FIG2_GAINS)
    ]
    d = denominator_study(params, cfg.den_n, cfg.den_samples, ctrls)
    rows = [
        [
            "min abs(A + Mp P) on the grid",
            md.g(d.min_grid, 6),
            f"θp = {d.min_thp_deg:.4g}°, θa = {d.min_tha_deg:.4g}°",
        ],
        [
            "refined minimum (bounded search in θa)",
            md.g(d.min_refined, 6),
            f"θa = {round(d.min_refined_tha_deg, 4) + 0.0:.4f}° (links aligned)",
        ],
        ["max abs(A + Mp P)", md.g(d.max, 4), f"θa = {d.max_tha_deg:.4g}°"],
        ["sign over the grid", d.sign, ""],
        [
            "max change with the rates (±10 rad/s)",
            md.g(d.rate_dependence),
            f"{cfg.den_samples} states",
        ],
        ["max spread along θp at fixed θa", md.g(d.thp_dependence), "depends on θa only"],
        [
            "max difference to ComSip.terms (both variants, printed and Fig. 2 gains)",
            md.g(d.variant_gain_dependence),
            "independent of variant and gains",
        ],
        ["fraction of the grid below twice the minimum", md.pct(d.fraction_below_twice_min), ""],
    ]
    figures = {"denominator.png": plot_denominator(d.ang, d.den)}
    body = [
        f"`A + Mp P` (the denominator of (25); dimensionless) computed by the controller's own "
        f"compiled core on a {cfg.den_n} × {cfg.den_n} grid of (θp, θa) over [−180°, 180°) "
        f"({360.0 / cfg.den_n:.3g}° steps) at rest.",
        "",
        md.table(["quantity", "value", "where / how"], rows),
        "",
        md.figure("denominator.png", "abs(A + Mp P) over (θp, θa), and against θa."),
    ]
    return Section(
        "denominator", "The denominator of eq. (25)", "\n".join(body), figures, d.to_dict()
    )


SPEC = SectionSpec("denominator", lambda ctx: section_denominator(ctx.cfg, ctx.params))
