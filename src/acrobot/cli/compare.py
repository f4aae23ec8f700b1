"""``acrobot compare``: balance controllers side by side on one set of initial states.

A thin layer over :func:`acrobot.analysis.compare.compare_controllers`. Every controller is
built by :func:`acrobot.controllers.registry.make_controller` on the plant's own model (``--preset``
or ``--params``) and run from the same initial states: a grid of initial angles
(``--set grid``, ``--thp LO,HI,N`` and ``--tha LO,HI,N`` in degrees, both ends
included, at the rates ``--rates`` in deg/s) or ``--n`` random angles within the same ranges
(``--set random``, ``--seed``). Prints the summary table (converged fraction, median and
worst settle time, max ``|τa|``, effort ∫τ² dt, energy ∫|τ θ̇a| dt, std(Δτ), diverged and
helicopter counts; aggregation stated under the table) and writes it as Markdown
(``--markdown``) and CSV (``--csv``); ``--plot`` draws one basin map per controller (grid
sets only). ``--fast`` runs the compiled controllers on the SIMD kernel (named in the header).
"""

from __future__ import annotations

import argparse
import math
from typing import Any

import numpy as np

from ._common import number_list, positive_int
from ._html import add_html_arguments, write_html
from .options import (
    CONTROLLER_NAMES,
    add_controller,
    add_criterion,
    add_grid_axis,
    add_output,
    add_plant,
    add_precision,
    add_run,
    controller_label,
    controllers_from_args,
    criterion_from_args,
    grid_epilog,
    plant_from_args,
    plant_label,
    precision_from_args,
    torque_limit_from_args,
)
from .validate import Outputs, check_request

__all__ = ["register", "run"]

#: Refuse comparisons of more trajectory-steps than this (tens of minutes on 2 cores).
MAX_TOTAL_STEPS = 5e9
#: Working memory per initial state and controller [bytes]: the state, the metrics and the
#: table's temporaries (measured: tests/test_validation.py).
BYTES_PER_RUN = 400


def register(subparsers: Any) -> argparse.ArgumentParser:
    """Add the ``compare`` parser to ``subparsers`` and return it."""
    p = subparsers.add_parser(
        "compare",
        help="controllers side by side on one set of initial states",
        description="Run several balance controllers, each built on the plant's own model, "
        "from the same initial states; print converged fraction, settle times, peak "
        "torque, effort, energy and smoothness per controller. Defaults: every registered "
        "controller, the paper's plant, a 7 x 7 grid over θp, θa in [-30, 30]° at rest, "
        "20 s, dt = 1e-3 s.",
        epilog=grid_epilog(
            "acrobot compare --preset spong --thp -30,30,7 --tha -30,30,7 "
            "--markdown cmp.md --csv cmp.csv --plot cmp.png"
        ),
    )
    add_plant(p)
    add_controller(p, CONTROLLER_NAMES, many=True, title="controllers")
    s = p.add_argument_group("initial states")
    s.add_argument(
        "--set",
        choices=("grid", "random"),
        default="grid",
        help="grid: every (θp, θa) of --thp x --tha; random: --n uniform draws in those "
        "ranges (default: grid)",
    )
    add_grid_axis(s, "--thp", (-30.0, 30.0, 7), "initial θp")
    add_grid_axis(s, "--tha", (-30.0, 30.0, 7), "initial θa")
    s.add_argument(
        "--rates",
        type=number_list(2, "DTHP,DTHA"),
        default=(0.0, 0.0),
        metavar="DTHP,DTHA",
        help="initial rates of every state [deg/s] (default: 0,0)",
    )
    s.add_argument("--n", type=positive_int, default=100, help="--set random: states (100)")
    add_precision(add_run(p, t_final=20.0, workers="numba threads (default: all)",
                          seed="--set random: seed (default: 0)"))  # fmt: skip
    add_criterion(p)
    o = p.add_argument_group("outputs")
    add_output(o, "--markdown", "markdown", "the table")
    add_output(o, "--csv", "csv", "the table")
    add_output(o, "--plot", "plot", "one basin map per controller (--set grid only)")
    add_html_arguments(p, maps=True)
    return p


def _random_states(args: argparse.Namespace, rates: tuple[float, float]) -> np.ndarray:
    rng = np.random.default_rng(args.seed)
    thp = rng.uniform(math.radians(args.thp[0]), math.radians(args.thp[1]), args.n)
    tha = rng.uniform(math.radians(args.tha[0]), math.radians(args.tha[1]), args.n)
    return np.column_stack([thp, tha, np.full(args.n, rates[0]),
                            np.full(args.n, rates[1])])  # fmt: skip


def run(args: argparse.Namespace) -> int:
    """Build the controllers, run the comparison, print the table, write the outputs."""
    from ..analysis.compare import compare_controllers, grid_states
    from ..integrate import steps

    if args.plot is not None and args.set != "grid":
        raise ValueError("--plot draws basin maps: it needs --set grid")
    if args.html is not None and args.set != "grid":
        raise ValueError("--html shows basin maps: it needs --set grid")
    n_states = args.n if args.set == "random" else args.thp[2] * args.tha[2]
    n_ctrl = len(args.controllers) + (args.design is not None)
    total = n_states * n_ctrl * steps(args.t_final, args.dt)
    check_request(args, states=n_states * n_ctrl, bytes_per_state=BYTES_PER_RUN,
                  steps_per_state=steps(args.t_final, args.dt), max_steps=MAX_TOTAL_STEPS,
                  what="runs")  # fmt: skip
    params = plant_from_args(args)
    ctrls = controllers_from_args(args, params)
    crit = criterion_from_args(args)
    rates = (math.radians(args.rates[0]), math.radians(args.rates[1]))
    if args.set == "grid":
        x0s, grid = grid_states(args.thp, args.tha, rates)
    else:
        x0s, grid = _random_states(args, rates), None
    labels = {k: controller_label(c) for k, c in ctrls.items()}
    res = compare_controllers(params, ctrls, x0s, args.t_final, args.dt, crit,
                              torque_limit=torque_limit_from_args(args), workers=args.workers,
                              labels=labels, grid=grid,
                              precision=precision_from_args(args))  # fmt: skip
    limit = torque_limit_from_args(args)  # --torque-limit, else the --design file's
    clip = "no torque limit" if limit is None else f"|τa| <= {limit:g} N m"
    print(f"acrobot compare: params {plant_label(args)}; {res.describe()}; {clip}")
    for name in res.names:
        print(f"  {name}: {labels[name]}")
    print()
    print(res.table())
    print()
    print("converged: fraction of all runs; settle times, max |τa| over converged runs; "
          "effort, energy, std(Δτ): medians over converged runs.")  # fmt: skip
    print(f"wall time: {res.info['elapsed']:.2f} s ({total:.3g} steps)")
    with Outputs() as out:
        if args.markdown is not None:
            out.write_text(args.markdown, res.to_markdown())
        if args.csv is not None:
            out.write_text(args.csv, res.to_csv())
        if args.plot is not None:
            from ..viz.compare import plot_compare_basins  # matplotlib only when asked for

            plot_compare_basins(res).savefig(out.path(args.plot), dpi=120)
        if args.html is not None:
            from ..analysis.replay import compare_replays
            from ..viz.html import compare_page

            replays = compare_replays(res, ctrls, frame_dt=args.html_frame_dt,
                                      max_cells=args.html_cells,
                                      torque_limit=torque_limit_from_args(args),
                                      workers=args.workers)  # fmt: skip
            page = compare_page(res, replays, title=f"Compare, {plant_label(args)}")
            write_html(out, args.html, page)
        for path in out.commit():
            print(f"wrote {path}")
    return 0
