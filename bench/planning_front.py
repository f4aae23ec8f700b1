"""The planning controller's front on the paper's plant: the ``mpc`` designs at 150, 100 and
60 N m on a torus at rest, as a Markdown table.

Usage::

    python bench/planning_front.py [--n 12] [--t-final 30] [--designs designs/paper/mpc_*.json]

Each design file (:func:`acrobot.design.load`) runs from the ``n × n`` torus at rest
(:func:`acrobot.analysis.almost_global.torus_states`) for ``t_final`` s at ``dt`` = 1 ms
through :func:`acrobot.batch.simulate_many` (the compiled engine, one state vector per row),
judged by the joint criterion (2°, 0.05 rad/s, held 2 s). The table gives the converged
fraction, the fraction converged without a helicopter phase (elbow range ``max θa − min θa``
< 2π), the elbow range of the converged runs (median, p90), the settle time (median, p90),
the peak torque, the failures by kind and the wall time. Prints to stdout.
"""

from __future__ import annotations

import argparse
import glob
import os
import time

import numpy as np

from acrobot.analysis.almost_global import failure_kind, torus_states
from acrobot.batch import simulate_many
from acrobot.criteria import ConvergenceCriterion
from acrobot.design import load


def _pct(a: np.ndarray) -> str:
    return f"{100.0 * float(np.mean(a)):.1f} %"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=12)
    ap.add_argument("--t-final", type=float, default=30.0)
    ap.add_argument("--designs", nargs="*", default=None)
    a = ap.parse_args()
    paths = a.designs or sorted(
        glob.glob("designs/paper/mpc_*.json"), key=lambda p: -float(p.split("_")[-1][:-5])
    )
    crit = ConvergenceCriterion()
    x0 = torus_states(a.n)
    rows = []
    for path in paths:
        d = load(path)
        t0 = time.time()
        rec = int(round(0.05 / 1e-3))
        r = simulate_many(d.params, d.controller, x0, a.t_final, dt=1e-3, criterion=crit,
                          torque_limit=d.torque_limit, record_every=rec)  # fmt: skip
        wall = time.time() - t0
        n_tail = int(round(crit.hold / (rec * 1e-3)))
        kinds = failure_kind(r.converged, r.diverged, r.x_final, r.x[:, -n_tail:], crit)
        c = r.converged
        span = np.degrees(r.theta_a_range[c])
        settle = r.settle_time[c]
        fails = {k: int(np.sum(kinds == k)) for k in np.unique(kinds) if k}
        rows.append((
            f"{d.torque_limit:g}", os.path.basename(path), f"{_pct(c)} ({c.sum()}/{len(c)})",
            _pct(c & ~r.helicopter),
            f"{np.median(span):.0f} / {np.percentile(span, 90):.0f}" if c.any() else "–",
            f"{np.median(settle):.1f} / {np.percentile(settle, 90):.1f}" if c.any() else "–",
            f"{np.nanmax(r.max_abs_torque):.1f}",
            ", ".join(f"{k} {v}" for k, v in fails.items()) or "none", f"{wall:.0f}",
        ))  # fmt: skip
    print(f"torus {a.n}² at rest, {a.t_final:g} s, dt 1 ms, joint criterion 2° / 0.05 rad/s "
          f"held 2 s; load {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores\n")  # fmt: skip
    head = ("limit [N m]", "design", "converged", "converged, no helicopter",
            "elbow range median / p90 [°]", "settle median / p90 [s]", "peak |τa| [N m]",
            "failures", "wall [s]")  # fmt: skip
    print("| " + " | ".join(head) + " |")
    print("|" + "---|" * len(head))
    for row in rows:
        print("| " + " | ".join(row) + " |")


if __name__ == "__main__":
    main()
