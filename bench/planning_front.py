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
report's table rows (:func:`acrobot.paper.upright_planning.planning_cells`).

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
    SetResult,
    evaluate_set,
    mujoco_agreement,
    random_states,
    torus_states,
)
from acrobot.analysis.basin import engine_digest
from acrobot.criteria import ConvergenceCriterion
from acrobot.design import load
from acrobot.paper.upright_planning import planning_cells


def _outcomes(d, path: str, name: str, x0: np.ndarray, t_final: float,
              crit: ConvergenceCriterion, chunk: int, save: Path | None,
              tag: str) -> tuple[SetResult, float]:  # fmt: skip
    """Each row's outcome (:func:`acrobot.analysis.almost_global.evaluate_set`) and the wall
    time [s] (the sum over chunks), run in chunks of ``chunk`` rows (all at once when 0),
    each chunk read from ``save`` when a previous run wrote it there."""
    size = chunk if chunk > 0 else len(x0)
    parts, wall = [], 0.0
    starts = range(0, len(x0), size)
    for k, lo in enumerate(starts):
        rows = x0[lo : lo + size]
        file = None if save is None else save / f"{Path(path).stem}_{tag}_t{t_final:g}_{k:04d}.npz"
        if file is not None and file.exists():
            with np.load(file, allow_pickle=False) as z:
                parts.append(SetResult.from_arrays(name, rows, z))
                wall += float(z["wall"][0])
            continue
        t0 = time.time()
        part = evaluate_set(name, d.params, d.controller, rows, t_final, dt=1e-3,
                            criterion=crit, torque_limit=d.torque_limit,
                            block=len(rows))  # fmt: skip
        took = time.time() - t0
        wall += took
        if file is not None:
            file.parent.mkdir(parents=True, exist_ok=True)
            tmp = file.with_suffix(".tmp.npz")
            np.savez(tmp, **part.arrays(), wall=np.array([took]))
            tmp.replace(file)
        parts.append(part)
        print(f"{Path(path).name}: chunk {k + 1}/{len(starts)} ({len(rows)} rows) "
              f"{took:.0f} s, {100 * part.fraction:.1f} % converged",
              file=sys.stderr, flush=True)  # fmt: skip
    arrays = {key: np.concatenate([p.arrays()[key] for p in parts]) for key in SetResult.ARRAYS}
    return SetResult.from_arrays(name, x0, arrays), wall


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
        res, wall = _outcomes(d, path, label, x0, a.t_final, crit, a.chunk, a.save, tag)
        rows.append((f"{d.torque_limit:g}", os.path.basename(path), *planning_cells(res),
                     f"{wall:.0f}"))  # fmt: skip
        if a.bundle is not None:
            a.bundle.mkdir(parents=True, exist_ok=True)
            np.savez_compressed(a.bundle / f"{Path(path).stem}_{tag}_t{a.t_final:g}.npz",
                                **res.arrays(), limit=float(d.torque_limit),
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
