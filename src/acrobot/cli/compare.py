"""``acrobot compare``: balance controllers side by side on one set of initial states.

A thin layer over :func:`acrobot.analysis.compare.compare_controllers`. Every controller is
built by :func:`acrobot.controllers.make_controller` on the plant's own model (``--preset``
or ``--params``) and run from the same initial states: a grid of initial angles
(``--set grid``, ``--thp LO,HI,N`` and ``--tha LO,HI,N`` in degrees, both ends
**included**, at the rates ``--rates``) or ``--n`` random angles within the same ranges
(``--set random``, ``--seed``). Prints the summary table (converged fraction, median and
worst settle time, max |τa|, effort ∫τ² dt, energy ∫|τ θ̇a| dt, std(Δτ), diverged and
helicopter counts; aggregation stated under the table) and writes it as Markdown
(``--markdown``) and CSV (``--csv``); ``--plot`` draws one basin map per controller (grid
sets only).
"""

from __future__ import annotations

import argparse
import math
from typing import Any

import numpy as np

from ..controllers import COMSIP_NAMES, CONTROLLER_NAMES, make_controller
from ._common import (
    add_criterion_arguments,
    add_plant_arguments,
    controller_label,
    criterion_from_args,
    number_list,
    output_path,
    plant_from_args,
    plant_label,
    positive_float,
    positive_int,
)
from ._html import add_html_arguments, write_html

__all__ = ["register", "run", "controller_list", "parse_axis", "build_controllers"]

PLOT_SUFFIXES = (".png", ".pdf", ".svg")
#: Refuse comparisons of more trajectory-steps than this (tens of minutes on 2 cores).
MAX_TOTAL_STEPS = 5e9


def controller_list(text: str) -> tuple[str, ...]:
    """Argument type: comma-separated names of :data:`acrobot.controllers.CONTROLLER_NAMES`,
    each at most once."""
    names = tuple(s.strip() for s in text.split(","))
    unknown = [s for s in names if s not in CONTROLLER_NAMES]
    if unknown or not names:
        raise argparse.ArgumentTypeError(
            f"unknown controller name(s) {', '.join(repr(s) for s in unknown)} "
            f"(choose from {','.join(CONTROLLER_NAMES)})"
        )
    if len(set(names)) != len(names):
        raise argparse.ArgumentTypeError(f"a controller is named twice in {text!r}")
    return names


def parse_axis(text: str) -> tuple[float, float, int]:
    """Argument type ``LO,HI,N`` [deg]: two numbers and a positive integer count."""
    lo, hi, n = number_list(3, "LO,HI,N")(text)
    if not float(n).is_integer() or n < 1:
        raise argparse.ArgumentTypeError(f"N must be a positive integer, got {n:g} in {text!r}")
    return lo, hi, int(n)


def build_controllers(
    names: tuple[str, ...], params: Any, gains=None, variant: str | None = None
) -> dict[str, Any]:
    """Each named controller on the model ``params`` (``gains``/``variant`` go to the
    CoM-SIP ones only)."""
    out = {}
    for name in names:
        if name in COMSIP_NAMES:
            out[name] = make_controller(name, params, gains, variant or "literal")
        else:
            out[name] = make_controller(name, params)
    return out


def add_comsip_arguments(parser: argparse.ArgumentParser) -> None:
    """``--gains`` and ``--variant`` for the CoM-SIP controllers of a list."""
    group = parser.add_argument_group("CoM-SIP controllers (comsip, comsip_then_lqr)")
    group.add_argument(
        "--gains",
        type=number_list(4, "KPT,KDT,KPR,KDR"),
        metavar="KPT,KDT,KPR,KDR",
        help="gains Kpθ,Kdθ,Kpr,Kdr (default: the paper's 900,900,350,-900)",
    )
    group.add_argument(
        "--variant",
        choices=("literal", "consistent"),
        default=None,
        help="reading of the paper's E and G (default: literal)",
    )


def register(subparsers: Any) -> argparse.ArgumentParser:
    """Add the ``compare`` parser to ``subparsers`` and return it."""
    p = subparsers.add_parser(
        "compare",
        help="controllers side by side on one set of initial states",
        description="Run several balance controllers, each built on the plant's own model, "
        "from the same initial states; print converged fraction, settle times, peak "
        "torque, effort, energy and smoothness per controller. Defaults: all five "
        "controllers, the paper's plant, a 7 x 7 grid over θp, θa in [-30, 30]° at rest, "
        "20 s, dt = 1e-3 s.",
        epilog="Example: acrobot compare --preset spong --thp -30,30,7 --tha -30,30,7 "
        "--markdown cmp.md --csv cmp.csv --plot cmp.png",
    )
    p.add_argument(
        "--controllers",
        type=controller_list,
        default=CONTROLLER_NAMES,
        metavar="NAME,...",
        help=f"controllers to compare (default: {','.join(CONTROLLER_NAMES)})",
    )
    add_plant_arguments(p)
    add_comsip_arguments(p)
    s = p.add_argument_group("initial states")
    s.add_argument(
        "--set",
        choices=("grid", "random"),
        default="grid",
        help="grid: every (θp, θa) of --thp x --tha; random: --n uniform draws in those "
        "ranges (default: grid)",
    )
    s.add_argument(
        "--thp",
        type=parse_axis,
        default=(-30.0, 30.0, 7),
        metavar="LO,HI,N",
        help="initial θp: N points over [LO, HI], ends included [deg] (default: -30,30,7)",
    )
    s.add_argument(
        "--tha",
        type=parse_axis,
        default=(-30.0, 30.0, 7),
        metavar="LO,HI,N",
        help="initial θa: N points over [LO, HI], ends included [deg] (default: -30,30,7)",
    )
    s.add_argument(
        "--rates",
        type=number_list(2, "DTHP,DTHA"),
        default=(0.0, 0.0),
        metavar="DTHP,DTHA",
        help="initial rates of every state [rad/s] (default: 0,0)",
    )
    s.add_argument("--n", type=positive_int, default=100, help="--set random: states (100)")
    s.add_argument("--seed", type=int, default=0, help="--set random: seed (0)")
    r = p.add_argument_group("run")
    r.add_argument(
        "--t-final", type=positive_float, default=20.0, metavar="S", help="duration [s] (20)"
    )
    r.add_argument(
        "--dt", type=positive_float, default=1e-3, metavar="S", help="RK4 step [s] (1e-3)"
    )
    r.add_argument(
        "--torque-limit", type=positive_float, metavar="NM", help="clip |τa| to NM [N m]"
    )
    r.add_argument("--workers", type=positive_int, help="numba threads (default: all)")
    add_criterion_arguments(p)
    o = p.add_argument_group("outputs")
    o.add_argument("--markdown", type=output_path((".md",)), metavar="OUT.md", help="table")
    o.add_argument("--csv", type=output_path((".csv",)), metavar="OUT.csv", help="table")
    o.add_argument(
        "--plot",
        type=output_path(PLOT_SUFFIXES),
        metavar="OUT.png",
        help="one basin map per controller (--set grid only; .png, .pdf or .svg)",
    )
    add_html_arguments(p, maps=True)
    return p


def _random_states(args: argparse.Namespace) -> np.ndarray:
    for opt, (lo, hi, _n) in (("--thp", args.thp), ("--tha", args.tha)):
        if not lo <= hi:
            raise ValueError(f"{opt}: LO must not exceed HI, got {lo:g},{hi:g}")
    if args.seed < 0:
        raise ValueError(f"--seed must be >= 0, got {args.seed}")
    rng = np.random.default_rng(args.seed)
    thp = rng.uniform(math.radians(args.thp[0]), math.radians(args.thp[1]), args.n)
    tha = rng.uniform(math.radians(args.tha[0]), math.radians(args.tha[1]), args.n)
    return np.column_stack([thp, tha, np.full(args.n, args.rates[0]),
                            np.full(args.n, args.rates[1])])  # fmt: skip


def run(args: argparse.Namespace) -> int:
    """Build the controllers, run the comparison, print the table, write the outputs."""
    from ..analysis.compare import compare_controllers, grid_states

    if args.plot is not None and args.set != "grid":
        raise ValueError("--plot draws basin maps: it needs --set grid")
    if args.html is not None and args.set != "grid":
        raise ValueError("--html shows basin maps: it needs --set grid")
    if (args.gains is not None or args.variant is not None) and not any(
        n in COMSIP_NAMES for n in args.controllers
    ):
        raise ValueError("--gains and --variant apply to comsip and comsip_then_lqr only")
    params = plant_from_args(args)
    ctrls = build_controllers(args.controllers, params, args.gains, args.variant)
    crit = criterion_from_args(args)
    if args.set == "grid":
        x0s, grid = grid_states(args.thp, args.tha, args.rates)
    else:
        x0s, grid = _random_states(args), None
    steps = x0s.shape[0] * len(ctrls) * round(args.t_final / args.dt)
    if steps > MAX_TOTAL_STEPS:
        raise ValueError(f"{steps:.3g} trajectory-steps is more than {MAX_TOTAL_STEPS:.0e}")
    labels = {k: controller_label(c) for k, c in ctrls.items()}
    res = compare_controllers(ctrls, params, x0s, args.t_final, args.dt, crit,
                              torque_limit=args.torque_limit, workers=args.workers,
                              labels=labels, grid=grid)  # fmt: skip
    print(f"acrobot compare: params {plant_label(args)}; {res.describe()}")
    for name in res.names:
        print(f"  {name}: {labels[name]}")
    print()
    print(res.table())
    print()
    print("converged: fraction of all runs; settle times, max |τa| over converged runs; "
          "effort, energy, std(Δτ): medians over converged runs.")  # fmt: skip
    print(f"wall time: {res.info['elapsed']:.2f} s ({steps:.3g} steps)")
    if args.markdown is not None:
        print(f"wrote {res.write_markdown(args.markdown)}")
    if args.csv is not None:
        print(f"wrote {res.write_csv(args.csv)}")
    if args.plot is not None:
        from ..viz.compare import plot_compare_basins  # matplotlib only when asked for

        plot_compare_basins(res).savefig(args.plot, dpi=120)
        print(f"wrote {args.plot}")
    if args.html is not None:
        from ..analysis.replay import compare_replays
        from ..viz.html import compare_page

        replays = compare_replays(res, ctrls, frame_dt=args.html_frame_dt,
                                  max_cells=args.html_cells, torque_limit=args.torque_limit,
                                  workers=args.workers)  # fmt: skip
        write_html(args.html, compare_page(res, replays, title=f"Compare, {plant_label(args)}"))
    return 0
