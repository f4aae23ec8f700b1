"""Section "What brings the paper's Acrobot to upright": designs found by the project's search.

The paper's goal is balance from any initial position or velocity; its law alone never
brings the joints to rest (sections on the basins). This section reads the committed design
files (``designs/paper/*.json``, made by ``acrobot tune --write-design``: the search is not
redone here) and measures each one:

- on the torus at rest, the velocity slices and random 4-D states, with every failing state
  listed by kind (:mod:`acrobot.analysis.almost_global`);
- against the torque limit (the Pareto figure), with the printed-gain ComSip and Spong's
  defaults as reference points;
- LQR's verified catch region ``x̃ᵀ S x̃ < ρ`` under each limit
  (:func:`acrobot.analysis.roa.estimate_lqr_roa`) and the mode switches of the best
  switching design (chattering);
- the outcome of random map states replayed under MuJoCo's integrator.

Topology first: no continuous state feedback makes upright globally asymptotically stable
on the torus (Bhat and Bernstein 2000), so the target is almost-global: everything except
equilibria and separatrices that the failure list names.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..analysis.almost_global import (
    evaluate_set,
    mujoco_agreement,
    random_states,
    spot_check,
    torus_states,
    verify_design,
)
from ..analysis.roa import box_stop_certificate, estimate_lqr_roa, mode_switches
from ..analysis.robustness import RobustnessConfig, robustness_benchmark
from ..batch import simulate_many
from ..controllers import make_controller
from ..design import Design, load
from ..params import AcrobotParams
from . import markdown as md
from .config import ReproConfig
from .section import Section, SectionSpec
from .upright_planning import (
    _add_planning_curves,
    _lowest,
    _planning_data,
    _planning_markdown,
    _torus_of,
    planning_rows,
)

__all__ = ["DESIGNS_DIR", "keeps_state", "load_designs", "section_upright", "SPEC"]

#: Where the committed design files live (the repository's ``designs/paper``).
DESIGNS_DIR = Path(__file__).resolve().parents[3] / "designs" / "paper"


def _design_files(directory: Path | None = None, params: AcrobotParams | None = None):
    """``(path, design)`` of every design file of ``directory`` (default :data:`DESIGNS_DIR`)
    made for the plant ``params``, sorted by family and torque limit (largest first)."""
    d = DESIGNS_DIR if directory is None else Path(directory)
    out = [(p, load(p)) for p in sorted(d.glob("*.json"))] if d.is_dir() else []
    if params is not None:
        out = [(p, x) for p, x in out if x.params == params]
    return sorted(out, key=lambda px: (px[1].family, -(px[1].torque_limit or math.inf),
                                       px[0].name))  # fmt: skip


def load_designs(directory: Path | None = None, params: AcrobotParams | None = None):
    """Every design file of ``directory`` (default :data:`DESIGNS_DIR`) made for the plant
    ``params``, sorted by family and torque limit (largest first)."""
    return [x for _, x in _design_files(directory, params)]


def keeps_state(design: Design) -> bool:
    """Whether a design's controller keeps a state between control updates (a planning
    controller such as ``mpc``: its plan lives in the row's state).

    Such designs cost about a core-second of planning per 30 s run (against microseconds for a
    static law), so this section does not verify them on its full sets; their measurements
    are ``docs/reproduction/planning/README.md``. Read from the controller's ``state0``
    (through torque-limit wrappers), without compiling it.
    """
    c: object = design.controller
    while getattr(c, "inner", None) is not None and getattr(c, "state0", None) is None:
        c = getattr(c, "inner")  # noqa: B009  (mypy: a Controller has no declared inner)
    return np.size(getattr(c, "state0", ())) > 0


def _effective_limit(design: Design) -> float | None:
    """The torque limit that binds in a design's runs [N m]: the smaller of the run's and the
    controller's own ``limit`` (spong's and mpc's torque ends in that clip); None for none."""
    lim = min(design.torque_limit or math.inf, design.values.get("limit", math.inf))
    return None if math.isinf(lim) else lim


def _run_key(design: Design) -> str:
    """What decides a design's runs: the family, its values and the effective torque limit
    (the smaller of the run's and the controller's own ``limit``). Designs with equal keys give
    identical rows (e.g. a Spong design whose own limit of 500 N m binds under a run limit of
    1000 N m), so each key is verified once."""
    return json.dumps([design.family, sorted(design.values.items()), _effective_limit(design),
                       design.options], sort_keys=True, default=str)  # fmt: skip


def _best(designs: list[Design]) -> Design | None:
    """The design with the best converged fraction recorded in its file; ties: the larger
    design set, then the lower torque limit."""
    scored = [d for d in designs if "fraction" in d.scores]
    if not scored:
        return None
    return max(scored, key=lambda d: (d.scores["fraction"], d.scores.get("n", 0),
                                      -(d.torque_limit or math.inf)))  # fmt: skip


def _verify(cfg: ReproConfig, params: AcrobotParams, design: Design, exact_torus: bool):
    """A design on the full sets: the SIMD kernel with early stopping inside its catch LQR's
    verified region (a row stops at min(ρ, box level): the box level's cheap check suffices),
    the torus at rest on the exact kernel when ``exact_torus``. Returns the verification and
    the kernel's description."""
    lim = _effective_limit(design)
    stop = box_stop_certificate(params, design.controller, lim, cfg.dt)
    ver = verify_design(params, design.controller, torque_limit=design.torque_limit,
                        n_torus=cfg.upright_n, n_slice=cfg.upright_slice_n,
                        n_random=cfg.upright_random, t_final=cfg.upright_t, dt=cfg.dt,
                        rates=cfg.velocities, precision="fast", stop=stop,
                        torus_precision="exact" if exact_torus else None)  # fmt: skip
    kernel = "SIMD" + (", early stop" if stop is not None else "")
    return ver, ("exact (torus), " + kernel + " (others)") if exact_torus else kernel


def _verify_all(cfg: ReproConfig, params: AcrobotParams, designs: list[Design], best: Design,
                best_ver) -> list[dict[str, Any]]:  # fmt: skip
    """Every design (at a limit of ``cfg.upright_limits``) on the full sets at its own torque
    limit, and its robustness score.

    The best design's verification is ``best_ver`` (:func:`_verify` with the torus at rest on
    the exact kernel); the others run on the SIMD kernel with early stopping inside their catch
    LQR's verified region (outcomes agree with the exact kernel except on chaotic rows; stopped
    rows keep the full run's outcome). Designs whose runs are identical (:func:`_run_key`) are
    run once and share the row.
    """
    rows = []
    done: dict[str, dict[str, Any]] = {}
    rob_cfg = RobustnessConfig.quick() if cfg.quick else RobustnessConfig()
    # the designs at the run's limits (all of them in the full run; 500 and 150 N m quick)
    for d in [d for d in designs if d is best or d.torque_limit in cfg.upright_limits]:
        key = _run_key(d)
        if key in done and d is not best:
            rows.append(dict(done[key], torque_limit=d.torque_limit,
                             kernel=done[key]["kernel"] + ", same runs as above"))  # fmt: skip
            continue
        if d is best:
            ver, kernel = best_ver
        else:
            ver, kernel = _verify(cfg, params, d, exact_torus=False)
        table = ver.rows()
        rob = robustness_benchmark(params, {"design": d.controller},
                                   rob_cfg.replace(torque_limit=_effective_limit(d)), seed=0,
                                   workers=cfg.workers, progress=False)  # fmt: skip
        done[key] = {
            "family": d.family,
            "torque_limit": d.torque_limit,
            "fractions": [t["fraction"] for t in table],
            "sets": [t["set"] for t in table],
            "settle_median": table[0]["settle_median"],
            "settle_p90": table[0]["settle_p90"],
            "peak_torque": max(t["peak_torque"] for t in table),
            "robustness": rob.scores()["design"]["mean"],
            "kernel": kernel,
        }  # fmt: skip
        rows.append(done[key])
    return rows


def _pareto(cfg: ReproConfig, params: AcrobotParams, designs: list[Design],
            rows: list[dict[str, Any]]) -> dict[str, Any]:  # fmt: skip
    """Converged fraction on the verification torus at rest per family and torque limit:
    each family's design for the limit (its verification, ``rows``) or, failing that, its
    best design clipped to the limit (SIMD kernel)."""
    x0 = torus_states(cfg.upright_n)
    curves: dict[str, tuple[list[float], list[float]]] = {}
    for fam in sorted({d.family for d in designs}):
        own = [d for d in designs if d.family == fam]
        lims, fracs = [], []
        for lim in cfg.upright_limits:
            row = next((r for r in rows if r["family"] == fam and r["torque_limit"] == lim),
                       None)  # fmt: skip
            if row is not None:
                frac = row["fractions"][0]
            else:
                d = _best(own) or own[0]
                r = simulate_many(params, d.controller, x0, cfg.upright_t, dt=cfg.dt,
                                  torque_limit=lim, workers=cfg.workers,
                                  precision="fast")  # fmt: skip
                frac = float(r.converged.mean())
            lims.append(lim)
            fracs.append(frac)
        curves[fam] = (lims, fracs)
    refs = {}
    for label, ctrl, ref_lim in (
        ("comsip, paper's printed gains", make_controller("comsip", params), None),
        ("spong, Drake's gains (±20 N m)", make_controller("spong", params), 20.0),
    ):
        r = simulate_many(params, ctrl, x0, cfg.upright_t, dt=cfg.dt, torque_limit=ref_lim,
                          workers=cfg.workers, precision="fast")  # fmt: skip
        peak = float(np.nanmax(r.max_abs_torque))
        refs[label] = (ref_lim or peak, float(r.converged.mean()))
    return {"curves": curves, "references": refs, "n": cfg.upright_n}


def section_upright(cfg: ReproConfig, params: AcrobotParams, designs_dir=None) -> Section:
    """Measure the committed designs (module docstring)."""
    from ..viz.almost_global import plot_outcome_map, plot_pareto

    files = _design_files(designs_dir, params)
    planning = [(p, d) for p, d in files if keeps_state(d)]
    designs = [d for _, d in files if not keeps_state(d)]
    title = "What brings the paper's Acrobot to upright"
    if not designs:
        body = "No design files were found (`designs/paper/*.json`): nothing to measure."
        return Section("upright", title, body, {}, {"designs": 0})
    best = _best(designs) or designs[0]
    lim = best.torque_limit
    ver, best_kernel = _verify(cfg, params, best, exact_torus=True)
    spot = spot_check(params, best.controller, ver.sets[1:], cfg.spot_checks, seed=0,
                      t_final=cfg.upright_t, dt=cfg.dt, torque_limit=lim)  # fmt: skip
    table = ver.rows()
    design_rows = _verify_all(cfg, params, designs, best, (ver, best_kernel))
    pareto = _pareto(cfg, params, designs, design_rows)
    plan_rows = planning_rows(cfg, params, planning)
    _add_planning_curves(cfg, pareto, plan_rows)
    ctrl = best.controller
    inner = getattr(ctrl, "inner", ctrl)
    roa = {}
    for L in cfg.upright_limits[:: max(1, len(cfg.upright_limits) // 3)]:
        e = estimate_lqr_roa(params, getattr(inner, "lqr", None), torque_limit=L,
                             n_samples=cfg.upright_roa_samples, rho_max=100.0, t_final=10.0,
                             dt=cfg.dt, seed=0)  # fmt: skip
        roa[L] = e.rho
    switches = None
    if hasattr(inner, "lqr") or hasattr(inner, "S"):
        S = inner.lqr.S if hasattr(inner, "lqr") else inner.S  # type: ignore[union-attr]  # by hasattr
        x0 = random_states(cfg.upright_switch_rows, 0.0, seed=1)
        r = simulate_many(params, ctrl, x0, cfg.upright_t, dt=cfg.dt, torque_limit=lim,
                          record_every=1, workers=cfg.workers)  # fmt: skip
        assert r.x is not None  # recorded
        sw = mode_switches(r.x, S, inner.threshold)  # type: ignore[union-attr]  # a catch has one
        switches = {"median": float(np.median(sw)), "p90": float(np.percentile(sw, 90)),
                    "max": int(sw.max()), "rows": int(sw.size)}  # fmt: skip
    mj = None
    if cfg.upright_mujoco:
        try:
            x0 = torus_states(cfg.upright_n)
            pick = np.random.default_rng(2).choice(len(x0), cfg.upright_mujoco, replace=False)
            mj = mujoco_agreement(params, ctrl, x0[pick], t_final=cfg.upright_t, dt=cfg.dt,
                                  torque_limit=lim)  # fmt: skip
        except ImportError:
            mj = None
    rest = ver.sets[0]
    n = cfg.upright_n
    axis = -180.0 + 360.0 * np.arange(n) / n
    figures = {
        "upright_pareto.png": plot_pareto(pareto["curves"], references=pareto["references"]),
        "upright_map.png": plot_outcome_map(
            axis, axis, rest.kind.reshape(n, n), title=f"{best.family}, |τa| ≤ {lim:g} N m"
        ),  # fmt: skip
    }
    data = {
        "designs": len(designs),
        "best": best.to_dict(),
        "best_kernel": best_kernel,
        "spot_check": {"same": spot[0], "n": spot[1]},
        "table": table,
        "failures": {r.name: r.failures() for r in ver.sets},
        "pareto": pareto,
        "design_rows": design_rows,
        "roa": roa,
        "switches": switches,
        "mujoco": None
        if mj is None
        else {
            "agree": mj.agree,
            "n": len(mj.ours),
            "disagree": len(mj.disagree),
        },  # fmt: skip
        "moonshot": _moonshot(cfg, params, designs, design_rows, plan_rows),
        "lowest": _lowest(pareto["curves"]),
        "planning": [_planning_data(r) for r in plan_rows],
    }
    return Section("upright", title, _markdown(cfg, designs, best, data), figures, data)


def _moonshot(cfg: ReproConfig, params: AcrobotParams, designs: list[Design],
              rows: list[dict[str, Any]],
              plan_rows: Sequence[dict[str, Any]] = ()) -> dict:  # fmt: skip
    """The best converged fraction at 150 N m on the verification torus, by any design at
    150 N m or below: a design made for 150 N m is read from its verification (``rows``,
    whose first set is that torus at the same limit); one made for less runs at 150 N m on
    the SIMD kernel; a planning design (``plan_rows``) is read from its committed sweep of
    that torus at its own limit (≤ 150 N m)."""
    x0 = torus_states(cfg.upright_n)
    best: tuple[str | None, float, str] = (None, -1.0, "")
    for r in plan_rows:
        t = _torus_of(cfg, r)
        if t is not None and r["torque_limit"] is not None and r["torque_limit"] <= 150.0:
            if t.fraction > best[1]:
                src = f"`{r['file']}` at {r['torque_limit']:g} N m, its committed sweep below"
                best = (r["family"], t.fraction, src)
    for d in designs:
        if d.torque_limit is None or d.torque_limit > 150.0:
            continue
        row = next((r for r in rows if r["family"] == d.family
                    and r["torque_limit"] == 150.0 == d.torque_limit), None)  # fmt: skip
        if row is not None:
            frac, src = float(row["fractions"][0]), "its verification above"
        else:
            frac = evaluate_set("moonshot", params, d.controller, x0, cfg.upright_t, cfg.dt,
                                torque_limit=150.0, precision="fast").fraction  # fmt: skip
            src = f"its {d.torque_limit:g} N m design on the SIMD kernel at 150 N m"
        if frac > best[1]:
            best = (d.family, frac, src)
    return {"family": best[0], "fraction": best[1], "met": best[1] >= 0.99, "source": best[2]}


def _table_rows(designs: list[Design], data: dict) -> dict[str, Any]:
    """The cells of the section's tables: designs, the best design's sets, its failures,
    the Pareto front and every design's verification."""
    rows = []
    for d in designs:
        f = d.found_for
        rows.append([
            d.family,
            md.g(d.torque_limit or math.inf),
            ", ".join(f"{k} = {v:.4g}" for k, v in d.values.items()),
            f.get("search", "—"),
            md.pct(d.scores["fraction"]) if "fraction" in d.scores else "—",
        ])  # fmt: skip
    t_rows = [
        [r["set"], r["n"], md.pct(r["fraction"]), md.g(r["settle_median"]),
         md.g(r["settle_p90"]), md.g(r["peak_torque"], 4),
         *(r[k] for k in ("diverged", "not settled", "equilibrium", "limit cycle"))]
        for r in data["table"]
    ]  # fmt: skip
    fails = data["failures"]
    f_rows = [
        [name, md.g(f["thp_deg"], 4), md.g(f["tha_deg"], 4), md.g(f["dthp"], 3),
         md.g(f["dtha"], 3), f["kind"]]
        for name, fs in fails.items()
        for f in fs
    ]  # fmt: skip
    n_fail = len(f_rows)
    curves = data["pareto"]["curves"]
    lims = sorted({x for ls, _ in curves.values() for x in ls}, reverse=True)
    p_rows = [[fam, *(md.pct(dict(zip(ls, fr, strict=True))[x]) if x in ls else "—"
                      for x in lims)] for fam, (ls, fr) in curves.items()]  # fmt: skip
    d_rows = [
        [r["family"], md.g(r["torque_limit"] or math.inf), *(md.pct(v) for v in r["fractions"]),
         md.g(r["settle_median"]), md.g(r["settle_p90"]), md.g(r["peak_torque"], 4),
         md.g(r["robustness"], 3), r["kernel"]]
        for r in data["design_rows"]
    ]  # fmt: skip
    return {
        "rows": rows,
        "t_rows": t_rows,
        "f_rows": f_rows,
        "n_fail": n_fail,
        "p_rows": p_rows,
        "lims": lims,
        "d_rows": d_rows,
    }


def _markdown(cfg: ReproConfig, designs: list[Design], best: Design, data: dict) -> str:
    cells = _table_rows(designs, data)
    rows, t_rows, f_rows, n_fail = cells["rows"], cells["t_rows"], cells["f_rows"], cells["n_fail"]
    p_rows, lims, d_rows = cells["p_rows"], cells["lims"], cells["d_rows"]
    sw = data["switches"]
    mj = data["mujoco"]
    ms = data["moonshot"]
    sc = data["spot_check"]
    body = [
        "No continuous feedback makes upright globally asymptotically stable on the torus "
        "(Bhat and Bernstein 2000), so the target is *almost*-global balance: every initial "
        "state except equilibria and separatrices, which are listed below. The designs are "
        "read from the committed design files (made by `acrobot tune --write-design`: the "
        "search is not redone here).",
        "",
        md.table(
            ["family", "|τa| ≤ [N m]", "parameters", "found by", "on its design set"], rows
        ),  # fmt: skip
        "",
        f"**The best design** ({best.family}, |τa| ≤ {md.g(best.torque_limit or math.inf)} "
        f"N m), {cfg.upright_t:g} s runs, the project's criterion. Kernel: the exact one on "
        "the torus at rest (the map below); the SIMD one on the other sets, rows stopped "
        "early inside the verified region of the catch LQR with the full run's outcome. "
        f"Exact spot check: {sc['n']} rows of those sets rerun on the exact kernel without "
        f"stopping: {sc['same']} of {sc['n']} with the identical outcome (converged, failure "
        "kind).",
        "",
        md.table(
            [
                "set",
                "states",
                "converged",
                "settle median [s]",
                "settle p90 [s]",
                "peak torque [N m]",
                "diverged",
                "not settled",
                "equilibrium",
                "limit cycle",
            ],
            t_rows,
        ),  # fmt: skip
        "",
        md.figure("upright_map.png", "Outcome of each state of the torus at rest."),
        "",
        f"Every failing initial state, by set and kind ({n_fail}):",
        "",
        md.table(
            ["set", "θp(0) [deg]", "θa(0) [deg]", "θ̇p(0) [rad/s]", "θ̇a(0) [rad/s]", "kind"], f_rows
        )
        if f_rows
        else "(none)",  # fmt: skip
        "",
        f"Converged fraction against the torque limit ({data['pareto']['n']}² torus at "
        "rest; each family's design file for that limit, or its best design clipped to it; "
        "a planning family at the limits of its design files, from their committed sweeps, "
        "below):",
        "",
        md.table(["family", *(f"{md.g(x)} N m" for x in lims)], p_rows),
        "",
        md.figure("upright_pareto.png", "Converged fraction against the torque limit."),
        "",
        "Every design on the full sets at its own torque limit (the best design as above, "
        "the others on the SIMD kernel, with early stopping inside the verified region of "
        "their catch LQR; a design whose runs are those of a design above, the same family "
        "and values under the same binding limit, shares its row); settle times on the "
        "torus at rest; robustness: the mean score of `acrobot robustness` (fraction of "
        "perturbed runs held) at the same limit:",
        "",
        md.table(
            [
                "family",
                "|τa| ≤ [N m]",
                *_set_heads(data["design_rows"]),
                "settle median [s]",
                "settle p90 [s]",
                "peak [N m]",
                "robustness",
                "kernel",
            ],
            d_rows,
        ),  # fmt: skip
        "",
        "The best design's LQR: its catch region verified under the torque limit (sampled "
        "falsification, "
        + ", ".join(f"ρ = {md.g(v)} at {md.g(k)} N m" for k, v in data["roa"].items())
        + ").",
    ]
    if sw is not None:
        body.append(
            f"Mode switches of the best design along {sw['rows']} runs from random angles at "
            f"rest: median {md.g(sw['median'])}, p90 {md.g(sw['p90'])}, max {sw['max']} "
            "(the stateless switch chatters on the region's edge when these are large)."
        )
    if mj is not None:
        body.append(
            f"MuJoCo replay of {mj['n']} random states of the map: outcomes agree for "
            f"{md.pct(mj['agree'])} ({mj['disagree']} disagree; the swing-up is chaotic, "
            "so exact trajectories differ)."
        )
    body += [
        "",
        f"**Moonshot (≥ 99 % of the {cfg.upright_n}² torus at |τa| ≤ 150 N m, any family): "
        + ("met" if ms["met"] else "not met")
        + (
            f"** — best {md.pct(ms['fraction'])} ({ms['family']}; {ms['source']})."
            if ms["family"]
            else "** — no design file for 150 N m or below."
        ),  # fmt: skip
    ]
    low = data.get("lowest")
    if low is not None:
        body += [
            "",
            f"**The lowest torque limit at which a design converges from ≥ 99 % of the "
            f"{cfg.upright_n}² torus at rest: {md.g(low['limit'])} N m** ({low['family']}, "
            f"{md.pct(low['fraction'])})"
            + (
                "." if low["measured_below"] else "; no design is measured on this torus below it."
            ),  # fmt: skip
        ]
    if data.get("planning"):
        body += ["", *_planning_markdown(data["planning"])]
    return "\n".join(body)


def _set_heads(rows: list[dict[str, Any]]) -> list[str]:
    """Short column heads of the verification sets (torus, slices, random)."""
    if not rows:
        return []
    return [
        name.split(",")[0]
        if name.startswith("torus")
        else name.replace("slice ", "").replace("(θ̇p, θ̇a) = ", "")
        for name in rows[0]["sets"]
    ]


SPEC = SectionSpec("upright", lambda ctx: section_upright(ctx.cfg, ctx.params))
