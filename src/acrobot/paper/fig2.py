"""Section "Fig. 2": two time scales of the CoM angle (end of the paper's sec. II).

Gains ``(200, 100, 0, 100)`` from ``θp = 28°, θa = 0`` at rest: the elbow "spins like the blades
of a fan" and θs "resembles the combination of two waveforms". :func:`section_fig2` measures
the two dominant frequencies, the θa rotation and the decay of the slow envelope
(:func:`~acrobot.analysis.kapitza.fig2.fig2_spectrum`), and the same run at the step of the
other sections (:func:`~acrobot.analysis.kapitza.fig2.step_check`; ``docs/reading.md``,
defect 9).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..analysis.kapitza.fig2 import (
    FIG2_GAINS,
    FIG2_X0_DEG,
    Fig2Data,
    StepCheck,
    fig2_spectrum,
    step_check,
)
from ..controllers import ComSip
from ..params import AcrobotParams
from . import markdown as md
from .config import VARIANT_NAMES, ReproConfig
from .section import Section, SectionSpec

__all__ = ["fig2_runs", "section_fig2", "SPEC"]

_TWO_PI = 2.0 * math.pi


def fig2_runs(cfg: ReproConfig, params: AcrobotParams) -> dict[str, Fig2Data]:
    """The Fig. 2 run of each variant at ``cfg.fig2_dt`` for ``cfg.fig2_t`` s."""
    return {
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


def _info(d: Fig2Data) -> dict[str, Any]:
    """The headline numbers of one Fig. 2 run (frequencies [Hz], amplitudes [rad])."""
    env = d.envelope
    fast = d.fast if d.fast is not None else (math.nan, math.nan)
    slow = d.slow if d.slow is not None else (math.nan, math.nan)
    return {
        "fast_hz": fast[0],
        "fast_amp": fast[1],
        "slow_hz": slow[0],
        "slow_amp": slow[1],
        "ratio": fast[0] / slow[0] if slow[0] > 0 else math.nan,
        "theta_a_rate": d.theta_a_rate,
        "tha_turns": float(np.ptp(d.traj.x[:, 1])) / _TWO_PI,
        "decay_rate": env.decay_rate,
        "decays": bool(env.decays),
        "lobe_hz": env.lobe_frequency,
        "n_lobes": int(len(env.peaks)),
        "two_peaks": d.fast is not None and d.slow is not None,
    }


def _row(cfg: ReproConfig, variant: str, info: dict[str, Any], c: StepCheck) -> list[str]:
    coarse_txt = (
        f"the CoM falls (abs(θs) > 90°) at t = {c.t_fell:.3g} s, joint rates up to "
        f"{md.g(c.rate_max)} rad/s"
        if math.isfinite(c.t_fell)
        else f"stays up, joint rates up to {md.g(c.rate_max)} rad/s"
    ) + (" (diverged)" if c.diverged else "")
    coarse_txt += (
        f"; at dt = {cfg.fig2_dt:g} s: max abs(θs) {md.deg(c.fine_ths_max)}, rates up to "
        f"{md.g(c.fine_rate_max)} rad/s"
    )
    return [
        variant,
        f"{md.g(info['fast_hz'], 4)} Hz, {md.deg(info['fast_amp'])}",
        f"{md.g(info['slow_hz'], 4)} Hz, {md.deg(info['slow_amp'])}",
        md.g(info["ratio"]),
        f"{md.g(info['theta_a_rate'], 4)} Hz ({md.g(info['tha_turns'])} turns)",
        f"{md.g(info['decay_rate'])} 1/s over {info['n_lobes']} lobes",
        md.g(info["lobe_hz"]),
        md.yes(info["decays"]),
        coarse_txt,
    ]


def section_fig2(cfg: ReproConfig, params: AcrobotParams) -> Section:
    """Fig. 2: θs of gains (200, 100, 0, 100) from θp = 28°, θa = 0 at rest, both variants.

    :func:`~acrobot.analysis.kapitza.fig2.fig2_spectrum` at ``cfg.fig2_dt`` (the run blows up
    at ``cfg.dt`` under the zero-order hold: checked and reported), its two dominant θs
    frequencies and amplitudes, the θa rotation rate and the envelope decay of the slow part.
    ``data``: per variant the headline numbers; ``fig2`` the runs (:class:`Fig2Data`),
    ``coarse`` the check at ``cfg.dt``.
    """
    from ..viz.kapitza import plot_fig2

    x0 = np.radians(np.asarray(FIG2_X0_DEG, dtype=float))
    runs = fig2_runs(cfg, params)
    rows, figures = [], {}
    data: dict[str, Any] = {"fig2": runs, "coarse": {}}
    for variant, d in runs.items():
        ctrl = ComSip(params, gains=FIG2_GAINS, variant=variant)
        c = step_check(params, ctrl, x0, cfg.fig2_t, cfg.dt, d.traj, cfg.fig2_record)
        data[variant] = _info(d)
        data["coarse"][variant] = c.to_dict()
        rows.append(_row(cfg, variant, data[variant], c))
        figures[f"fig2_{variant}.png"] = plot_fig2(
            d,
            title=f"Fig. 2 ({variant}): gains {md.gains(FIG2_GAINS)}, θp = 28°, θa = 0, "
            f"RK4 dt = {cfg.fig2_dt:g} s",
        )
    body = [
        f"Gains (Kpθ, Kdθ, Kpr, Kdr) = {md.gains(FIG2_GAINS)}, θp = 28°, θa = 0 at rest, "
        f"{cfg.fig2_t:g} s, RK4 with the torque held over each step (zero-order hold) at "
        f"**dt = {cfg.fig2_dt:g} s**, recorded every {cfg.fig2_record} steps. Spectrum: "
        "`fig2_spectrum` (Hann window, mean and trend removed); fast and slow = the two "
        "strongest θs peaks at least a factor 3 apart in frequency. Envelope: the slow part "
        "(moving average over one fast period) cut into lobes at its crossings of the final "
        "value, one peak per lobe, a least-squares exponential through the peaks (positive "
        "rate: decays). The last column is the same run at the step of every other section "
        f"(dt = {cfg.dt:g} s): this fast 'fan' run needs the finer step.",
        "",
        md.table(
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
            md.figure(f"fig2_{variant}.png", f"Fig. 2, {variant} variant: θs and its spectrum."),
        ]
    return Section(
        "fig2", "Fig. 2: two time scales of the CoM angle", "\n".join(body), figures, data
    )


SPEC = SectionSpec("fig2", lambda ctx: section_fig2(ctx.cfg, ctx.params))
