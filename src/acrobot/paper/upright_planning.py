"""The planning designs in the upright section: their committed sweeps, read, spot-checked and
tabulated.

A planning controller (:func:`acrobot.paper.upright.keeps_state`, e.g. ``mpc``) costs about a
core-second of planning per 30 s run, so the section does not rerun its sets: each design's
sweeps are committed under :data:`PLANNING_DATA` (one outcome per state and set, written by
``python bench/planning_front.py --bundle``), read back here as the
:class:`~acrobot.analysis.almost_global.SetResult` of their set, and spot-checked on the
current engine (rows drawn from them rerun on the exact kernel). They add points to the
section's Pareto front, enter its moonshot line, and decide the lowest limit at which a design
converges from ≥ 99 % of the verification torus.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from ..analysis.almost_global import SetResult, random_states, spot_check, torus_states
from ..design import Design
from ..params import AcrobotParams
from . import markdown as md
from .config import ReproConfig

__all__ = ["PLANNING_DATA", "planning_cells", "planning_sets", "planning_rows"]


#: Where the planning designs' committed per-row outcomes live: one NPZ per design and set,
#: written by ``python bench/planning_front.py --bundle`` (:meth:`SetResult.arrays`, with the
#: design file's name, the set's label, the limit, the run length and the engine digest).
PLANNING_DATA = Path(__file__).resolve().parents[3] / "docs" / "reproduction" / "planning" / "data"


def _set_states(label: str) -> np.ndarray:
    """The initial states (N, 4) of a set named as :func:`verify_design` and
    ``bench/planning_front.py`` name them: ``torus 73² at rest``, ``slice 73², (θ̇p, θ̇a) =
    (1, 0) rad/s`` or ``2000 random 4-D states, |θ̇| ≤ 3 rad/s (seed 0)``."""
    if label.startswith("torus "):
        return torus_states(int(label.split()[1].rstrip("²")))
    if label.startswith("slice "):
        n = int(label.split()[1].rstrip("²,"))
        rates = label.split("= (")[1].split(")")[0].split(",")
        return torus_states(n, (float(rates[0]), float(rates[1])))
    if " random 4-D states" in label:
        rate = float(label.split("≤ ")[1].split()[0])
        seed = int(label.split("(seed ")[1].rstrip(")"))
        return random_states(int(label.split()[0]), rate, seed)
    raise ValueError(f"unknown set label {label!r}")


def planning_sets(
    design_file: str | Path, data: Path | None = None
) -> list[tuple[SetResult, dict]]:
    """A planning design's committed sweeps (default directory :data:`PLANNING_DATA`): each
    set's :class:`SetResult` (its states rebuilt from the set's label) and the file's
    metadata (``limit`` [N m], ``t_final`` [s], ``engine`` digest, ``file``), torus at rest
    first."""
    name = Path(design_file).name
    out = []
    for f in sorted((PLANNING_DATA if data is None else Path(data)).glob("*.npz")):
        with np.load(f, allow_pickle=False) as z:
            if str(z["design"]) != name:
                continue
            label = str(z["set"])
            res = SetResult.from_arrays(label, _set_states(label), z)
            meta = {"limit": float(z["limit"]), "t_final": float(z["t_final"]),
                    "engine": str(z["engine"]), "file": f.name}  # fmt: skip
        out.append((res, meta))
    order = ("torus", "slice")
    return sorted(out, key=lambda rm: next((k for k, o in enumerate(order)
                                            if rm[0].name.startswith(o)), len(order)))  # fmt: skip


def planning_cells(res: SetResult) -> tuple[str, ...]:
    """The table cells of one design on one set (the planning report's tables and this
    section's): converged (with the count), converged without a helicopter, the elbow's range
    of the converged runs (median / p90 [°]), settle time (median / p90 [s]), peak torque
    [N m], failures by kind."""
    c = res.converged
    tr = res.travel()
    settle = res.settle_time[c]
    fails = {str(k): int(np.sum(res.kind == k)) for k in np.unique(res.kind) if k}
    return (
        f"{md.pct(res.fraction)} ({int(c.sum())}/{c.size})",
        md.pct(tr["no_helicopter"]),
        f"{math.degrees(tr['range_median']):.0f} / {math.degrees(tr['range_p90']):.0f}"
        if c.any() else "–",
        f"{np.median(settle):.1f} / {np.percentile(settle, 90):.1f}" if c.any() else "–",
        f"{np.nanmax(res.max_abs_torque):.1f}",
        ", ".join(f"{k} {v}" for k, v in fails.items()) or "none",
    )  # fmt: skip


def planning_rows(cfg: ReproConfig, params: AcrobotParams,
              files: list[tuple[Path, Design]]) -> list[dict[str, Any]]:  # fmt: skip
    """The planning designs (:func:`keeps_state`) from their committed sweeps
    (:func:`planning_sets`), each spot-checked: ``cfg.planning_spot`` rows drawn (seed 0)
    from its sets rerun now on the exact kernel, each row's outcome compared."""
    out = []
    for path, d in files:
        sets = planning_sets(path)
        spot = (0, 0)
        if sets and cfg.planning_spot > 0:
            spot = spot_check(params, d.controller, [r for r, _ in sets], cfg.planning_spot,
                              seed=0, t_final=sets[0][1]["t_final"], dt=cfg.dt,
                              torque_limit=d.torque_limit)  # fmt: skip
        out.append({"family": d.family, "torque_limit": d.torque_limit, "file": path.name,
                    "sets": sets, "spot": spot,
                    "engines": sorted({m["engine"] for _, m in sets})})  # fmt: skip
    return out


def _torus_of(cfg: ReproConfig, row: dict[str, Any]) -> SetResult | None:
    """A planning design's committed sweep of the verification torus at rest, if any."""
    name = f"torus {cfg.upright_n}² at rest"
    return next((r for r, _ in row["sets"] if r.name == name), None)


def _add_planning_curves(cfg: ReproConfig, pareto: dict[str, Any],
                         plan_rows: list[dict[str, Any]]) -> None:  # fmt: skip
    """Add each planning family's points to the Pareto curves: at each limit with a committed
    sweep of the verification torus, the best converged fraction of its designs there."""
    for fam in sorted({r["family"] for r in plan_rows}):
        pts: dict[float, float] = {}
        for r in plan_rows:
            t = _torus_of(cfg, r)
            if r["family"] == fam and t is not None and r["torque_limit"] is not None:
                pts[r["torque_limit"]] = max(pts.get(r["torque_limit"], 0.0), t.fraction)
        if pts:
            lims = sorted(pts, reverse=True)
            pareto["curves"][f"{fam} (planning)"] = (lims, [pts[x] for x in lims])


def _lowest(curves: dict[str, tuple[list[float], list[float]]]) -> dict[str, Any] | None:
    """The lowest torque limit at which a family converges from ≥ 99 % of the verification
    torus (its curve's points), with the family and the fraction; None if none does."""
    pts = [(lim, fam, fr) for fam, (ls, frs) in curves.items()
           for lim, fr in zip(ls, frs, strict=True) if fr >= 0.99]  # fmt: skip
    if not pts:
        return None
    lim, fam, fr = min(pts, key=lambda t: (t[0], -t[2]))
    below = min(x for ls, _ in curves.values() for x in ls) < lim
    return {"limit": lim, "family": fam, "fraction": fr, "measured_below": below}


def _planning_data(row: dict[str, Any]) -> dict[str, Any]:
    """A planning design's row as data (no arrays): each set's cells and the spot check."""
    return {"family": row["family"], "torque_limit": row["torque_limit"], "file": row["file"],
            "sets": [{"set": r.name, "cells": planning_cells(r), "engine": m["engine"],
                      "data": m["file"]} for r, m in row["sets"]],
            "spot": {"same": row["spot"][0], "n": row["spot"][1]}}  # fmt: skip


def _planning_markdown(rows: list[dict[str, Any]]) -> list[str]:
    """The planning designs' paragraph and table (:func:`_planning_data` rows)."""
    t_rows = [[r["family"], md.g(r["torque_limit"] or math.inf), f"`{r['file']}`", s["set"],
               *s["cells"], f"`{s['engine']}`"]
              for r in rows for s in r["sets"]]  # fmt: skip
    missing = [f"`{r['file']}`" for r in rows if not r["sets"]]
    spot = [f"`{r['file']}` {r['spot']['same']} of {r['spot']['n']}" for r in rows
            if r["sets"] and r["spot"]["n"] > 0]  # fmt: skip
    out = [
        "**Planning designs** (a controller that keeps a plan between updates, e.g. `mpc`: "
        "about a core-second of planning per 30 s run, against microseconds for a static "
        "law). Their sets are not rerun here: each row is a committed sweep "
        "(`docs/reproduction/planning/data/`, one outcome per state, written by `python "
        "bench/planning_front.py --bundle`; the exact kernel, 30 s runs, the same criterion; "
        '"no helicopter": converged with the elbow\'s range max θa − min θa < 2π), computed '
        "at the engine digest in the last column. Each design's sweeps are spot-checked now: "
        "rows drawn from them (seed 0) rerun on the current engine's exact kernel, with the "
        "identical outcome (converged, failure kind) for "
        + (", ".join(spot) if spot else "none: no row is drawn in this run (`planning_spot` = 0)")
        + ".",
        "",
    ]
    if t_rows:
        out.append(md.table(["family", "|τa| ≤ [N m]", "design", "set", "converged",
                             "no helicopter", "elbow range median / p90 [°]",
                             "settle median / p90 [s]", "peak |τa| [N m]", "failures",
                             "engine"], t_rows))  # fmt: skip
    if missing:
        out += ["", "No committed sweep for " + ", ".join(missing) + "."]
    return out
