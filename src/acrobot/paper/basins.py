"""Sections on the claim "from any initial angular position or velocity" (sec. IV).

"The control law was able to bring the system to an inverted equilibrium position from any
initial angular position or velocity", with a "helicopter" motion "with θp > 60, θa = 0 or
with both linkages parallel to the ground". Basin maps
(:func:`~acrobot.analysis.outcomes.judged_basin`, resumable stores under ``DIR/stores``)
judged by every criterion of :data:`~acrobot.analysis.outcomes.CRITERIA` over the window that
follows the horizon, for the printed and the tuned gains of both variants:

- :func:`section_rest`: at rest over the whole angle range, and the helicopter region;
- :func:`section_velocity`: with initial velocities (and the mirror symmetry that halves them);
- :func:`section_horizon`: against the horizon and the tolerance (true convergence or lingering);
- :func:`section_line`: the θp line at θa = 0 of the helicopter remark.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..analysis.outcomes import (
    CRITERIA,
    CRITERION_LABELS,
    BasinRun,
    judged_basin,
    mirror_check,
    outcome_categories,
    sub_run,
)
from ..controllers import ComSip
from ..controllers.com_sip import PAPER_GAINS
from ..grids import Torus, torus
from ..params import AcrobotParams
from . import markdown as md
from .config import VARIANT_NAMES, ReproConfig
from .section import Section, SectionSpec
from .stores import basin_store

__all__ = [
    "combos",
    "section_horizon",
    "section_line",
    "section_rest",
    "section_velocity",
    "SPEC_HORIZON",
    "SPEC_LINE",
    "SPEC_REST",
    "SPEC_VELOCITY",
]

_TWO_PI = 2.0 * math.pi
_FRACTION_HEADERS = (
    ["map flag: joint 2° over [T−2, T]"]
    + [CRITERION_LABELS[n] for n in CRITERIA]
    + ["helicopter (whole run)", "elbow spinning in window", "diverged"]
)
Tuned = Mapping[str, Sequence[float]] | None


def _angle_axis(n: int) -> Torus:
    return torus(int(n))


def _subgrid_axis(n: int, step: int) -> Torus:
    """Every ``step``-th point of the ``n``-point torus: the half-open part of the turn that
    holds them (the same floats as the at-rest grid's, so its maps can be reused)."""
    m = -(-n // step)
    return Torus(m, -180.0, -180.0 + m * step * (360.0 / n))


#: The single angle 0 of the elbow line (recorded as the one-point half-open [0°, 1°) that
#: the stores of the line have always held).
_ZERO_AXIS = Torus(1, 0.0, 1.0)


def combos(tuned: Tuned) -> list[tuple[str, str, tuple]]:
    """(variant, gain-set name, gains): the printed gains of each variant, then the tuned."""
    out = [(v, "printed", tuple(PAPER_GAINS)) for v in VARIANT_NAMES]
    out += [(v, "tuned", tuple(tuned[v])) for v in VARIANT_NAMES if tuned and v in tuned]
    return out


def _run(
    cfg: ReproConfig,
    params: AcrobotParams,
    ctrl: ComSip,
    label: str,
    thp: Torus,
    tha: Torus,
    velocities: Sequence[Sequence[float]],
    t_final: float,
    stores: Path | None,
    precision: str = "exact",
) -> BasinRun:
    return judged_basin(
        params, ctrl, label, thp, tha, velocities, t_final, cfg.dt, cfg.hold,
        store=basin_store(stores, label), chunk_rows=cfg.chunk_rows, workers=cfg.workers,
        precision=precision,
    )  # fmt: skip


def _spot_check(
    cfg: ReproConfig, params: AcrobotParams, ctrl: ComSip, run: BasinRun, t_final: float
) -> tuple[int, int]:
    """(rows whose outcome is identical, rows checked): rows of the map (seeded draw) rerun on
    the exact kernel; converged, helicopter and diverged compared. ``cfg.spot_checks`` rows of
    a map at the at-rest horizon, and the same exact run time on a longer one (half the rows
    at twice the horizon: ``round(spot_checks · rest_t / t_final)``)."""
    from ..batch import simulate_many

    ds = run.ds
    thp = np.radians(np.asarray(ds["theta_p"].values))
    tha = np.radians(np.asarray(ds["theta_a"].values))
    rates = np.c_[np.asarray(ds["dthp"].values), np.asarray(ds["dtha"].values)]
    v, p, a = np.meshgrid(np.arange(len(rates)), thp, tha, indexing="ij")
    x0 = np.c_[p.ravel(), a.ravel(), rates[v.ravel()]]
    k = max(1, round(cfg.spot_checks * min(1.0, cfg.rest_t / t_final)))
    pick = np.random.default_rng(0).choice(len(x0), min(k, len(x0)), replace=False)
    exact = simulate_many(params, ctrl, x0[pick], t_final, cfg.dt, workers=cfg.workers)
    same = np.ones(len(pick), dtype=bool)
    for flag in ("converged", "helicopter", "diverged"):
        same &= np.asarray(ds[flag].values).reshape(-1)[pick] == getattr(exact, flag)
    return int(same.sum()), int(len(pick))


def _kernel_text(cfg: ReproConfig, checks: Sequence[tuple[int, int]], longer: bool = False) -> str:
    """What the maps ran on, and the exact spot checks' agreement (``longer``: some maps have
    a longer horizon than the at-rest maps, with proportionally fewer rows checked)."""
    if cfg.basin_precision != "fast":
        return "Kernel: the exact one."
    same, n = sum(c[0] for c in checks), sum(c[1] for c in checks)
    return (
        'Kernel: the SIMD one (`precision="fast"`: the same scheme, rounding differs; a '
        "chaotic row's outcome may differ); the window judgement on the exact kernel from the "
        f"map's final states. Exact spot check: {cfg.spot_checks} rows of each map rerun on the "
        "exact kernel"
        + (
            f" (of a map with a longer horizon than {cfg.rest_t:g} s, proportionally fewer: the "
            "same exact run time)"
            if longer
            else ""
        )
        + f": {same} of {n} with identical outcomes (converged, helicopter, diverged)."
    )


def _fraction_cells(run: BasinRun, velocity: int | None = None) -> list[str]:
    cells = [md.pct(run.fraction("converged", velocity))]
    cells += [md.pct(run.fraction(name, velocity)) for name in CRITERIA]
    cells += [
        md.pct(run.fraction("helicopter", velocity)),
        md.pct(run.fraction("spin", velocity)),
        md.pct(run.fraction("diverged", velocity)),
    ]
    return cells


def _criteria_text(cfg: ReproConfig) -> str:
    items = "; ".join(f"**{CRITERION_LABELS[k]}**: {v[0]}" for k, v in CRITERIA.items())
    return (
        f"Criteria, each held at every sample of the {cfg.hold:g} s window [T, T + "
        f"{cfg.hold:g}] that follows the horizon T (runs continued from their state at T): "
        f"{items}. 'Helicopter' = the elbow angle θa (unwrapped) swept more than 2π during "
        "the run; 'elbow spinning in window' = it still sweeps more than 2π within the window."
    )


def _panel(name: str, run: BasinRun, k: int) -> tuple:
    """(title, θp, θa, categories, helicopter) of velocity slice ``k`` for the outcome maps."""
    return (
        name,
        np.asarray(run.ds["theta_p"].values),
        np.asarray(run.ds["theta_a"].values),
        outcome_categories(run)[k],
        np.asarray(run.ds["helicopter"].values)[k],
    )


def _band_rows(runs: dict[tuple[str, str], BasinRun], bands: list) -> list[list[str]]:
    """Helicopter / θs 2° fractions by band of initial |θp| (all θa)."""
    rows = []
    for (variant, gname), run in runs.items():
        thp = np.abs(np.asarray(run.ds["theta_p"].values))
        heli = np.asarray(run.ds["helicopter"].values)[0]
        ths2 = run.tail["ths_2"][0]
        cells = [variant, gname]
        for lo, hi in bands:
            sel = (thp >= lo) & (thp < hi)
            cells.append(
                f"{md.pct(float(heli[sel].mean()))} / {md.pct(float(ths2[sel].mean()))}"
                if sel.any()
                else "–"
            )
        rows.append(cells)
    return rows


def section_rest(
    cfg: ReproConfig, params: AcrobotParams, tuned: Tuned = None, stores: Path | None = None
) -> Section:
    """Basin maps at rest over θp, θa ∈ [−180°, 180°), both variants, printed and tuned gains."""
    from ..viz.basin import plot_basin
    from ..viz.outcomes import plot_outcome_maps

    runs: dict[tuple[str, str], BasinRun] = {}
    rows, figures, checks = [], {}, []
    for variant, gname, g in combos(tuned):
        ctrl = ComSip(params, gains=tuple(float(v) for v in g), variant=variant)
        axis = _angle_axis(cfg.rest_n)
        run = _run(
            cfg, params, ctrl, f"rest-{variant}-{gname}", axis, axis, [(0.0, 0.0)], cfg.rest_t,
            stores, cfg.basin_precision,
        )  # fmt: skip
        if cfg.basin_precision == "fast":
            checks.append(_spot_check(cfg, params, ctrl, run, cfg.rest_t))
        runs[(variant, gname)] = run
        rows.append([variant, f"{gname} {md.gains(g)}", *_fraction_cells(run)])
    bands = [(0.0, 30.0), (30.0, 60.0), (60.0, 90.0), (90.0, 180.1)]
    figures["rest_maps.png"] = plot_outcome_maps(
        [_panel(f"{v}, {gn}", run, 0) for (v, gn), run in runs.items()],
        ncols=2,
        title=f"At rest, horizon {cfg.rest_t:g} s, judged over [{cfg.rest_t:g}, "
        f"{cfg.rest_t + cfg.hold:g}] s",
    )
    for (variant, gname), run in runs.items():
        figures[f"rest_basin_{variant}_{gname}.png"] = plot_basin(run.ds)
    n = cfg.rest_n
    body = [
        f"Grid {n} × {n} of initial (θp, θa) over [−180°, 180°) ({360.0 / n:.3g}° steps), at "
        f"rest, horizon T = {cfg.rest_t:g} s, RK4 at dt = {cfg.dt:g} s (batch engine, resumable "
        "Zarr stores). 'printed' = the paper's gains, 'tuned' = the section 'Gains tuned for "
        "the whole range'. " + _criteria_text(cfg),
        "",
        _kernel_text(cfg, checks),
        "",
        md.table(["variant", "gains", *_FRACTION_HEADERS], rows),
        "",
        "The helicopter region, by band of initial abs(θp) (all θa): helicopter fraction / "
        "θs 2° fraction.",
        "",
        md.table(
            ["variant", "gains"] + [f"{lo:g}° ≤ abs(θp) < {min(hi, 180):g}°" for lo, hi in bands],
            _band_rows(runs, bands),
        ),
        "",
        md.figure(
            "rest_maps.png",
            "Outcome of every initial state at rest (colour: the "
            "strictest criterion met; dots: helicopter).",
        ),
    ]
    for variant, gname in runs:
        body += [
            "",
            md.figure(
                f"rest_basin_{variant}_{gname}.png",
                f"`plot_basin` of the {variant}, {gname} map (joint criterion over [T−2, T]).",
            ),
        ]
    data = {"runs": runs, "bands": bands, "spot_checks": checks}
    return Section("rest", "From any initial position (at rest)", "\n".join(body), figures, data)


def section_velocity(
    cfg: ReproConfig, params: AcrobotParams, tuned: Tuned = None, stores: Path | None = None
) -> Section:
    """Basin maps with initial velocities (slices ``cfg.velocities``), and the mirror check."""
    from ..viz.outcomes import plot_outcome_maps

    runs: dict[tuple[str, str], BasinRun] = {}
    rows, checks = [], []
    mirror: dict[tuple[str, str], tuple[int, int]] = {}
    for variant, gname, g in combos(tuned):
        ctrl = ComSip(params, gains=tuple(float(v) for v in g), variant=variant)
        axis = _angle_axis(cfg.vel_n)
        run = _run(
            cfg, params, ctrl, f"vel-{variant}-{gname}", axis, axis, cfg.velocities, cfg.vel_t,
            stores, cfg.basin_precision,
        )  # fmt: skip
        if cfg.basin_precision == "fast":
            checks.append(_spot_check(cfg, params, ctrl, run, cfg.vel_t))
        runs[(variant, gname)] = run
        for k, (a, b) in enumerate(cfg.velocities):
            rows.append([variant, gname, f"({a:g}, {b:g})", *_fraction_cells(run, k)])
        mirror[(variant, gname)] = mirror_check(
            params, ctrl, cfg.mirror_n, cfg.velocities[0], cfg.vel_t, cfg.dt, cfg.hold,
            cfg.workers,
        )  # fmt: skip
    panels = [
        _panel(f"{v}, {gn}, (θ̇p, θ̇a) = ({a:g}, {b:g})", run, k)
        for (v, gn), run in runs.items()
        for k, (a, b) in enumerate(cfg.velocities)
    ]
    figures = {
        "velocity_maps.png": plot_outcome_maps(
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
        + f" ({cfg.mirror_n} × {cfg.mirror_n} angles, velocity {md.gains(cfg.velocities[0])} "
        "against its opposite, every criterion).",
        "",
        _kernel_text(cfg, checks),
        "",
        md.table(["variant", "gains", "(θ̇p, θ̇a)", *_FRACTION_HEADERS], rows),
        "",
        md.figure("velocity_maps.png", "Outcome of every initial state, per velocity slice."),
    ]
    return Section(
        "velocity", "… or velocity", "\n".join(body), figures, {"runs": runs, "mirror": mirror}
    )


def section_horizon(
    cfg: ReproConfig,
    params: AcrobotParams,
    tuned: Tuned = None,
    stores: Path | None = None,
    rest: dict[tuple[str, str], BasinRun] | None = None,
) -> Section:
    """Converged fractions against the horizon and the tolerance, on a coarser grid.

    Every ``cfg.horizon_step``-th point of the at-rest grid; the first horizon is taken from
    the at-rest maps (``rest``) when it is their horizon and the grid points are the same
    floats, else computed.
    """
    from ..viz.outcomes import plot_horizon_curves

    axis = _subgrid_axis(cfg.rest_n, cfg.horizon_step)
    rows: list[list[str]] = []
    checks: list[tuple[int, int]] = []
    data: dict[str, Any] = {"runs": {}, "persist": {}}
    h0, h1 = cfg.horizons[0], cfg.horizons[-1]
    for variant, gname, g in combos(tuned):
        ctrl = ComSip(params, gains=tuple(float(v) for v in g), variant=variant)
        per_h = {}
        for hz in cfg.horizons:
            run = None
            if rest is not None and (variant, gname) in rest and hz == cfg.rest_t:
                run = sub_run(rest[(variant, gname)], cfg.horizon_step, axis)
            if run is None:
                label = f"hor-{variant}-{gname}-{hz:g}s"
                run = _run(cfg, params, ctrl, label, axis, axis, [(0.0, 0.0)], hz, stores,
                           cfg.basin_precision)  # fmt: skip
                if cfg.basin_precision == "fast":
                    checks.append(_spot_check(cfg, params, ctrl, run, hz))
            per_h[hz] = run
            rows.append([variant, gname, f"{hz:g}", *_fraction_cells(run)])
        data["runs"][(variant, gname)] = per_h
        persist = {}
        for name in CRITERIA:
            a0, a1 = per_h[h0].tail[name], per_h[h1].tail[name]
            persist[name] = (int(a0.sum()), int((a0 & a1).sum()), int((~a0 & a1).sum()))
        data["persist"][(variant, gname)] = persist
    persist_rows = [
        [variant, gname] + [f"{a} → {b} (+{c})" for a, b, c in per.values()]
        for (variant, gname), per in data["persist"].items()
    ]
    curves = {
        f"{variant}, {gname}": {
            **{
                CRITERION_LABELS[name]: [100 * per_h[h].fraction(name) for h in cfg.horizons]
                for name in CRITERIA
            },
            "helicopter": [100 * per_h[h].fraction("helicopter") for h in cfg.horizons],
        }
        for (variant, gname), per_h in data["runs"].items()
    }
    figures = {"horizon.png": plot_horizon_curves(cfg.horizons, curves)}
    m = axis.n
    body = [
        f"Grid {m} × {m} (one point in {cfg.horizon_step} of the at-rest grid along each angle, "
        f"{cfg.horizon_step * 360.0 / cfg.rest_n:.3g}° steps), at rest, horizons "
        + ", ".join(f"{h:g}" for h in cfg.horizons)
        + " s; each horizon judged over the window that follows it. Tolerances: joint 2°/0.05 "
        "rad/s against 5°/0.2 rad/s, CoM angle 2° against 5°.",
        "",
        _kernel_text(cfg, checks, longer=max(cfg.horizons) > cfg.rest_t)
        + " (The first horizon's maps are the at-rest maps'.)",
        "",
        md.table(["variant", "gains", "horizon T [s]", *_FRACTION_HEADERS], rows),
        "",
        f"True convergence against lingering: for each criterion, the runs meeting it at "
        f"{h0:g} s → how many of them still meet it at {h1:g} s (+ runs meeting it at "
        f"{h1:g} s only).",
        "",
        md.table(["variant", "gains"] + [CRITERION_LABELS[n] for n in CRITERIA], persist_rows),
        "",
        md.figure("horizon.png", "Fraction meeting each criterion against the horizon."),
    ]
    return Section("horizon", "Horizon and tolerance", "\n".join(body), figures, data)


_PARALLEL_DEG = [[90, 0, 0, 0], [-90, 0, 0, 0], [90, 180, 0, 0], [-90, 180, 0, 0]]
_LINE_HEADERS = [
    "variant",
    "gains",
    "helicopter, abs(θp) ≤ 60°",
    "helicopter, abs(θp) > 60°",
    "smallest abs(θp) with helicopter",
    "θs 2°, abs(θp) > 60°",
    "joint 2°, abs(θp) > 60°",
    "links parallel to the ground",
]


def _line_info(cfg: ReproConfig, params: AcrobotParams, ctrl: ComSip, run: BasinRun) -> dict:
    """Helicopter fractions below and above |θp| = 60° on the line, and the parallel states."""
    from ..batch import simulate_many

    thp = np.asarray(run.ds["theta_p"].values)
    heli = np.asarray(run.ds["helicopter"].values)[0, :, 0]
    ths2 = run.tail["ths_2"][0, :, 0]
    j2 = run.tail["joint_2"][0, :, 0]
    far = np.abs(thp) > 60.0
    near = ~far
    xs = np.radians(np.array(_PARALLEL_DEG, dtype=float))
    par = simulate_many(params, ctrl, xs, cfg.rest_t, cfg.dt, workers=cfg.workers)
    return {
        "heli_far": float(heli[far].mean()) if far.any() else math.nan,
        "heli_near": float(heli[near].mean()) if near.any() else math.nan,
        "first_heli_deg": float(np.min(np.abs(thp[heli]))) if heli.any() else math.nan,
        "ths2_far": float(ths2[far].mean()) if far.any() else math.nan,
        "j2_far": float(j2[far].mean()) if far.any() else math.nan,
        "parallel_heli": int(par.helicopter.sum()),
        "parallel_conv": int(par.converged.sum()),
    }


def section_line(
    cfg: ReproConfig, params: AcrobotParams, tuned: Tuned = None, stores: Path | None = None
) -> Section:
    """The paper's remark: helicopter for θp > 60° (θa = 0), or with links parallel to the ground.

    A line of ``cfg.line_n`` initial θp over [−180°, 180°) at θa = 0, at rest, horizon
    ``cfg.rest_t``; and the four "parallel to the ground" states θp = ±90°, θa ∈ {0, 180°}.
    """
    from ..viz.outcomes import plot_elbow_travel

    runs, rows, data = {}, [], {}
    for variant, gname, g in combos(tuned):
        ctrl = ComSip(params, gains=tuple(float(v) for v in g), variant=variant)
        run = _run(
            cfg, params, ctrl, f"line-{variant}-{gname}", _angle_axis(cfg.line_n), _ZERO_AXIS,
            [(0.0, 0.0)], cfg.rest_t, stores,
        )  # fmt: skip
        runs[(variant, gname)] = run
        info = data[(variant, gname)] = _line_info(cfg, params, ctrl, run)
        first = info["first_heli_deg"]
        rows.append(
            [
                variant,
                gname,
                md.pct(info["heli_near"]),
                md.pct(info["heli_far"]),
                md.deg(math.radians(first)) if math.isfinite(first) else "none",
                md.pct(info["ths2_far"]),
                md.pct(info["j2_far"]),
                f"{info['parallel_heli']}/4 helicopter, {info['parallel_conv']}/4 joint 2°",
            ]
        )
    travel = {
        f"{variant}, {gname}": (
            np.asarray(run.ds["theta_p"].values),
            np.asarray(run.ds["theta_a_range"].values)[0, :, 0] / _TWO_PI,
        )
        for (variant, gname), run in runs.items()
    }
    figures = {"helicopter_line.png": plot_elbow_travel(travel)}
    body = [
        f"{cfg.line_n} initial θp over [−180°, 180°) ({360.0 / cfg.line_n:.3g}° steps) at "
        f"θa = 0, at rest, horizon {cfg.rest_t:g} s (judged as at rest); 'parallel to the "
        "ground' = (θp, θa) = (±90°, 0) and (±90°, 180°).",
        "",
        md.table(_LINE_HEADERS, rows),
        "",
        md.figure("helicopter_line.png", "Elbow travel (turns) against the initial θp (θa = 0)."),
    ]
    return Section(
        "line",
        "The helicopter remark (θp > 60°)",
        "\n".join(body),
        figures,
        {"runs": runs, "info": data},
    )


SPEC_REST = SectionSpec(
    "rest", lambda c: section_rest(c.cfg, c.params, c.tuned, c.stores), needs=("tune",)
)
SPEC_VELOCITY = SectionSpec(
    "velocity", lambda c: section_velocity(c.cfg, c.params, c.tuned, c.stores), needs=("tune",)
)
SPEC_HORIZON = SectionSpec(
    "horizon",
    lambda c: section_horizon(c.cfg, c.params, c.tuned, c.stores, c.data("rest")["runs"]),
    needs=("tune", "rest"),
)
SPEC_LINE = SectionSpec(
    "line", lambda c: section_line(c.cfg, c.params, c.tuned, c.stores), needs=("tune",)
)
