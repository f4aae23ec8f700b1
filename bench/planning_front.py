"""The planning controller's front on the paper's plant: the ``mpc`` designs at 150, 100 and
60 N m on a torus at rest, as a Markdown table.

Usage::

    python bench/planning_front.py [--n 12] [--t-final 30] [--designs designs/paper/mpc_*.json]
                                   [--random N] [--mujoco M] [--chunk ROWS --save DIR]

Each design file (:func:`acrobot.design.load`) runs from the ``n × n`` torus at rest
(:func:`acrobot.analysis.almost_global.torus_states`) for ``t_final`` s at ``dt`` = 1 ms
through :func:`acrobot.batch.simulate_many` (the compiled engine, one state vector per row),
judged by the joint criterion (2°, 0.05 rad/s, held 2 s). The table gives the converged
fraction, the fraction converged without a helicopter phase (elbow range ``max θa − min θa``
< 2π), the elbow range of the converged runs (median, p90), the settle time (median, p90),
the peak torque, the failures by kind and the wall time. Prints to stdout.

With ``--rates DTHP,DTHA`` the torus starts at those rates [rad/s] (a velocity slice).
With ``--random N`` the set is instead ``N`` random 4-D states (``random_states(N)``: angles
uniform on the circle, rates uniform in ±3 rad/s, seed 0; the upright section's random set).
With ``--mujoco M`` each design also replays ``M`` states of the set drawn with seed 2 under
MuJoCo's integrator (:func:`acrobot.analysis.almost_global.mujoco_agreement`, the MPC reset
per row) and the table gives the share of equal outcomes.

With ``--bundle DIR`` every row's outcome of each design is also written as one NPZ file,
``DIR/<design>_<set>_t<T>.npz`` (with the design's name, the set's label, the limit, the
run length and the engine digest it was computed at): ``docs/reproduction/planning/data/``
holds the committed ones, from which ``tests/test_planning_data.py`` recomputes the
report's table rows (:func:`summary_cells`).

With ``--save DIR`` the rows run in chunks of ``--chunk`` rows and each finished chunk's
outcomes are written to ``DIR/<design>_n<N>_<k>.npz``; a rerun of the same command skips
the chunks already there, so an interrupted sweep (a 73² torus of ``mpc`` is about an hour
of both cores) loses at most one chunk. The wall time is then the sum over the chunks,
whenever each ran. Progress goes to stderr.
"""

from __future__ import annotations

import argparse
import glob
import os
import sys
import time
from pathlib import Path

import numpy as np

from acrobot.analysis.almost_global import (
    failure_kind,
    mujoco_agreement,
    random_states,
    torus_states,
)
from acrobot.analysis.basin import engine_digest
from acrobot.batch import simulate_many
from acrobot.criteria import ConvergenceCriterion
from acrobot.design import load


def _pct(a: np.ndarray) -> str:
    return f"{100.0 * float(np.mean(a)):.1f} %"


_KEYS = ("converged", "helicopter", "theta_a_range", "settle_time", "max_abs_torque", "kinds")


def _outcomes(d, path: str, x0: np.ndarray, t_final: float, crit: ConvergenceCriterion,
              chunk: int, save: Path | None, tag: str) -> dict[str, np.ndarray]:  # fmt: skip
    """Each row's outcome (the ``_KEYS`` arrays, and ``wall``: seconds per chunk), run in
    chunks of ``chunk`` rows (all at once when 0), each chunk read from ``save`` when a
    previous run wrote it there."""
    size = chunk if chunk > 0 else len(x0)
    rec = int(round(0.05 / 1e-3))
    n_tail = int(round(crit.hold / (rec * 1e-3)))
    parts = []
    starts = range(0, len(x0), size)
    for k, lo in enumerate(starts):
        file = None if save is None else save / f"{Path(path).stem}_{tag}_t{t_final:g}_{k:04d}.npz"
        if file is not None and file.exists():
            with np.load(file, allow_pickle=False) as z:
                parts.append({key: z[key] for key in (*_KEYS, "wall")})
            continue
        rows = x0[lo : lo + size]
        t0 = time.time()
        r = simulate_many(d.params, d.controller, rows, t_final, dt=1e-3, criterion=crit,
                          torque_limit=d.torque_limit, record_every=rec)  # fmt: skip
        kinds = failure_kind(r.converged, r.diverged, r.x_final, r.x[:, -n_tail:], crit)
        part = {"converged": r.converged, "helicopter": r.helicopter,
                "theta_a_range": r.theta_a_range, "settle_time": r.settle_time,
                "max_abs_torque": r.max_abs_torque, "kinds": kinds.astype(str),
                "wall": np.array([time.time() - t0])}  # fmt: skip
        if file is not None:
            file.parent.mkdir(parents=True, exist_ok=True)
            tmp = file.with_suffix(".tmp.npz")
            np.savez(tmp, **part)
            tmp.replace(file)
        parts.append(part)
        print(f"{Path(path).name}: chunk {k + 1}/{len(starts)} ({len(rows)} rows) "
              f"{part['wall'][0]:.0f} s, {100 * np.mean(r.converged):.1f} % converged",
              file=sys.stderr, flush=True)  # fmt: skip
    return {key: np.concatenate([p[key] for p in parts]) for key in (*_KEYS, "wall")}


def summary_cells(out: dict[str, np.ndarray]) -> tuple[str, ...]:
    """The table's cells of one design on one set from its rows' outcomes (the ``_KEYS``
    arrays): converged, converged without a helicopter, elbow range and settle time of the
    converged runs (median / p90), peak torque, failures by kind."""
    c = out["converged"]
    kinds = out["kinds"]
    span = np.degrees(out["theta_a_range"][c])
    settle = out["settle_time"][c]
    fails = {str(k): int(np.sum(kinds == k)) for k in np.unique(kinds) if k}
    return (
        f"{_pct(c)} ({c.sum()}/{len(c)})",
        _pct(c & ~out["helicopter"]),
        f"{np.median(span):.0f} / {np.percentile(span, 90):.0f}" if c.any() else "–",
        f"{np.median(settle):.1f} / {np.percentile(settle, 90):.1f}" if c.any() else "–",
        f"{np.nanmax(out['max_abs_torque']):.1f}",
        ", ".join(f"{k} {v}" for k, v in fails.items()) or "none",
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=12)
    ap.add_argument("--t-final", type=float, default=30.0)
    ap.add_argument("--designs", nargs="*", default=None)
    ap.add_argument("--random", type=int, default=0, help="N random 4-D states, not the torus")
    ap.add_argument(
        "--rates",
        default=None,
        metavar="DTHP,DTHA",
        help="initial rates of the torus [rad/s]: a velocity slice",
    )
    ap.add_argument("--mujoco", type=int, default=0, help="M states replayed under MuJoCo")
    ap.add_argument("--chunk", type=int, default=0, help="rows per saved chunk (with --save)")
    ap.add_argument("--save", type=Path, default=None, help="directory of per-chunk outcomes")
    ap.add_argument("--bundle", type=Path, default=None,
                    help="directory for one NPZ of every row's outcome per design")  # fmt: skip
    a = ap.parse_args()
    paths = a.designs or sorted(
        glob.glob("designs/paper/mpc_*.json"), key=lambda p: -float(p.split("_")[-1][:-5])
    )
    crit = ConvergenceCriterion()
    rates = (0.0, 0.0) if a.rates is None else tuple(float(v) for v in a.rates.split(","))
    if a.random:
        x0, tag = random_states(a.random), f"random{a.random}"
        label = f"{a.random} random 4-D states, |θ̇| ≤ 3 rad/s (seed 0)"
    elif rates != (0.0, 0.0):
        x0, tag = torus_states(a.n, rates), f"n{a.n}_r{rates[0]:g}_{rates[1]:g}"
        label = f"slice {a.n}², (θ̇p, θ̇a) = ({rates[0]:g}, {rates[1]:g}) rad/s"
    else:
        x0, tag, label = torus_states(a.n), f"n{a.n}", f"torus {a.n}² at rest"
    rows = []
    for path in paths:
        d = load(path)
        out = _outcomes(d, path, x0, a.t_final, crit, a.chunk, a.save, tag)
        wall = float(out["wall"].sum())
        rows.append((f"{d.torque_limit:g}", os.path.basename(path), *summary_cells(out),
                     f"{wall:.0f}"))  # fmt: skip
        if a.bundle is not None:
            a.bundle.mkdir(parents=True, exist_ok=True)
            np.savez_compressed(a.bundle / f"{Path(path).stem}_{tag}_t{a.t_final:g}.npz",
                                **{k: out[k] for k in _KEYS}, limit=float(d.torque_limit),
                                design=os.path.basename(path), set=label,
                                engine=engine_digest()[:16],
                                t_final=float(a.t_final))  # fmt: skip
        if a.mujoco:
            pick = np.random.default_rng(2).choice(len(x0), a.mujoco, replace=False)
            t0 = time.time()
            mj = mujoco_agreement(d.params, d.controller, x0[pick], t_final=a.t_final,
                                  torque_limit=d.torque_limit, criterion=crit)  # fmt: skip
            rows[-1] += (f"{100 * mj.agree:.1f} % ({len(pick) - len(mj.disagree)}/{len(pick)}), "
                         f"{time.time() - t0:.0f} s",)  # fmt: skip
    print(f"{label}, {a.t_final:g} s, dt 1 ms, joint criterion 2° / 0.05 rad/s "
          f"held 2 s; load {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores\n")  # fmt: skip
    head = ("limit [N m]", "design", "converged", "converged, no helicopter",
            "elbow range median / p90 [°]", "settle median / p90 [s]", "peak |τa| [N m]",
            "failures", "wall [s]") + (("MuJoCo agreement",) if a.mujoco else ())  # fmt: skip
    print("| " + " | ".join(head) + " |")
    print("|" + "---|" * len(head))
    for row in rows:
        print("| " + " | ".join(row) + " |")


if __name__ == "__main__":
    main()
