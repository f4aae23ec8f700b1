"""The command line of ``acrobot tune`` (:mod:`acrobot.cli.tune`): its parser and the parsers
of its option values."""

from __future__ import annotations

import argparse
from typing import Any

from ..analysis.tune import HEARTBEAT_S, OBJECTIVES, SAMPLERS
from ..controllers.registry import FAMILIES
from ._common import number_list, positive_int
from .options import (
    add_criterion,
    add_grid_axis,
    add_output,
    add_plant,
    add_precision,
    add_run,
    add_variant,
    grid_epilog,
)

__all__ = ["register"]

#: Environment variable holding the storage URL when neither ``--storage`` nor ``--study`` is
#: given (so that a password need not appear on a command line).
ENV_STORAGE = "ACROBOT_STORAGE"
#: Trials a worker runs when neither ``--budget`` nor ``--study-budget`` is given.
DEFAULT_BUDGET = 50
#: Options giving the range of one gain, in the order of the gains.
_GAIN_OPTIONS = ("kpt_range", "kdt_range", "kpr_range", "kdr_range")
_GAIN_LABELS = ("Kpθ", "Kdθ", "Kpr", "Kdr")


def _pair(what: str):
    parse = number_list(2, what)
    parse.__name__ = "LO,HI"
    return parse


def register(subparsers: Any) -> argparse.ArgumentParser:
    """Add the ``tune`` parser to ``subparsers`` and return it."""
    p = subparsers.add_parser(
        "tune",
        help="search a controller's parameters over a design set of initial states",
        description="Search a controller's parameters (any family with --controller; by "
        "default the CoM-SIP gains Kpθ,Kdθ,Kpr,Kdr, Optuna TPE) that converge from "
        "the largest fraction of a design set of initial states (ties: shorter mean settle "
        "time, then lower peak torque). The paper's gains 900,900,350,-900 are trial 0. "
        "Defaults: paper parameters, literal variant, a 7x7 grid of θp, θa in [-30, 30]° at "
        "rest, 20 s runs, RK4 at dt = 1e-3 s, 50 trials, seed 0.",
        epilog=grid_epilog(
            "acrobot tune --budget 80 --study design.db --plot history.png (run it again to "
            "continue: --budget 20 runs 20 more trials, --study-budget 80 finishes an "
            "interrupted study at 80). An axis LO,HI takes N from --n; "
            "LO = HI fixes it. One process with a seed is reproducible bit for bit, also "
            "across a resume; --processes > 1 is not."
        ),
    )
    add_plant(p)
    cg = p.add_argument_group("controller")
    add_variant(cg, default="literal")
    cg.add_argument("--controller", dest="family", default="comsip", choices=tuple(FAMILIES),
                    help="controller family to design (default: comsip)")  # fmt: skip
    ds = p.add_argument_group("design set")
    ds.add_argument(
        "--set",
        dest="kind",
        choices=("grid", "torus", "random"),
        default="grid",
        help="grid: N points per varying axis; torus: the whole torus of θp, θa, --n points "
        "per angle from -180° (180° excluded), rates at --dthp/--dtha LO; random: --n "
        "uniform states (default: grid)",
    )
    for opt, default, unit in (
        ("--thp", (-30.0, 30.0, None), "deg"),
        ("--tha", (-30.0, 30.0, None), "deg"),
        ("--dthp", (0.0, 0.0, None), "deg/s"),
        ("--dtha", (0.0, 0.0, None), "deg/s"),
    ):
        add_grid_axis(ds, opt, default, f"initial {opt[2:]}", unit, count_optional=True)
    ds.add_argument(
        "--n", type=positive_int, default=7, help="points per axis or states (default: 7)"
    )
    ds.add_argument(
        "--set-seed", type=int, default=0, metavar="SEED", help="seed of --set random (default: 0)"
    )
    se = add_run(p, t_final=20.0, torque_limit=True, seed="seed of the search (default: 0)",
                 workers=None, title="search and runs")  # fmt: skip
    # processes, not numba threads (--workers of the other commands): its own name
    se.add_argument("--processes", dest="workers", type=positive_int, default=1, metavar="N",
                    help="processes running trials at once, sharing --study or --storage "
                    "(default: 1, reproducible)")  # fmt: skip
    se.add_argument(
        "--budget",
        type=positive_int,
        default=None,
        metavar="N",
        help="complete trials this worker runs itself, in all its --processes: trials of other "
        "workers, or already in a continued study, do not count (two workers with --budget 3 "
        f"add 6); default {DEFAULT_BUDGET} unless --study-budget is given",
    )
    se.add_argument(
        "--study-budget",
        type=positive_int,
        default=None,
        metavar="N",
        help="stop when the study holds N complete trials in all, every worker's and those "
        "it held before (failed trials do not count; a search prunes none): the way to "
        "finish an interrupted study at N; with --budget, whichever comes first",
    )
    se.add_argument(
        "--gain-range",
        type=_pair("LO,HI"),
        metavar="LO,HI",
        default=(-2000.0, 2000.0),
        help="search range of every gain, signs free (default: -2000,2000)",
    )
    for opt, label in zip(_GAIN_OPTIONS, _GAIN_LABELS, strict=True):
        se.add_argument(
            "--" + opt.replace("_", "-"),
            type=_pair("LO,HI"),
            metavar="LO,HI",
            help=f"search range of {label} (default: --gain-range)",
        )
    se.add_argument(
        "--startup",
        type=positive_int,
        default=10,
        metavar="N",
        help="random trials before TPE models the history, trial 0 included (default: 10)",
    )
    se.add_argument(
        "--no-reference",
        action="store_true",
        help="do not make the paper's gains trial 0 (needed if the ranges exclude them)",
    )
    _add_family_search(se)
    se.add_argument(
        "--study-name",
        metavar="NAME",
        default="acrobot-tune",
        help="name of the study in its storage; workers started with the same --storage and "
        "name share one study (default: acrobot-tune)",
    )
    se.add_argument(
        "--storage",
        metavar="URL",
        default=None,
        help="Optuna RDB URL of the study, e.g. sqlite:///study.db or "
        "postgresql://user:password@host/db (several workers on one URL and --study-name "
        f"share the study, and its --study-budget); default ${ENV_STORAGE} if set, else --study or "
        "in memory. The password is shown masked",
    )
    se.add_argument(
        "--heartbeat",
        type=positive_int,
        default=HEARTBEAT_S,
        metavar="S",
        help="seconds between a running trial's heartbeats in a stored study: a trial "
        f"silent for 2 S (its worker killed) is failed and tried again (default: {HEARTBEAT_S})",
    )
    add_criterion(p)
    out = p.add_argument_group("output")
    add_output(out, "--study", "study", "SQLite file of the study: created, or continued if "
               "it exists; short for --storage sqlite:///PATH.db (default: in memory)",
               metavar="PATH.db")  # fmt: skip
    add_output(
        out,
        "--plot",
        "plot",
        "search history: fraction per trial, best so far, the paper's gains marked",
    )
    add_output(out, "--write-design", "design", "the best design as a design file "
               "(a family search)", metavar="FILE.json")  # fmt: skip
    return p


def _add_family_search(se: Any) -> None:
    """The options of a family search (:func:`~acrobot.analysis.tune.tune_design`)."""
    se.add_argument("--sampler", choices=SAMPLERS, default=None,
                    help="tpe or cmaes (default: tpe); a family search")  # fmt: skip
    se.add_argument("--objective", choices=OBJECTIVES, default=None,
                    help="graded (default of a family search) or lexicographic")  # fmt: skip
    se.add_argument("--search", type=_names, default=None, metavar="NAME,...",
                    help="parameters to search (default: the family's searched ones)")  # fmt: skip
    se.add_argument("--range", dest="param_range", action="append", type=_named_range,
                    default=None, metavar="NAME=LO,HI",
                    help="search range of one parameter (repeatable)")  # fmt: skip
    add_precision(se, "tune: the best design is re-scored with the exact kernel")
    se.add_argument("--warm-start", metavar="FILE.json", default=None,
                    help="a design file of the same family: its values are trial 0 (the "
                    "CMA-ES mean) and the values of the parameters not searched; a family "
                    "search")  # fmt: skip
    se.add_argument("--stop", action="store_true",
                    help="with --fast: rows that enter the verified region of the trial's "
                    "catch LQR stop there (same outcomes and settle times, fewer "
                    "steps)")  # fmt: skip
    se.add_argument("--sigma0", type=float, default=None, metavar="S",
                    help="CMA-ES's initial step in search units (default 0.5, a factor of "
                    "about 3; 0.15 refines a --warm-start locally)")  # fmt: skip
    se.add_argument("--validate", type=_validation_kinds, default=None, metavar="SET,...",
                    help="choose the design among the best trials by their exact scores on "
                    "the design set plus held-out sets: slices (the four velocity slices), "
                    "random (4-D states, |rates| <= 3 rad/s); a family search")  # fmt: skip
    se.add_argument("--validate-n", type=positive_int, default=24, metavar="N",
                    help="points per angle of the validation sets (random: N² states; "
                    "default: 24)")  # fmt: skip


def _names(text: str) -> tuple[str, ...]:
    names = tuple(t.strip() for t in text.split(",") if t.strip())
    if not names:
        raise argparse.ArgumentTypeError("give parameter names, e.g. Kpt,threshold")
    return names


def _validation_kinds(text: str) -> tuple[str, ...]:
    from ..analysis.selection import VALIDATION_KINDS

    kinds = tuple(t.strip() for t in text.split(",") if t.strip())
    bad = [k for k in kinds if k not in VALIDATION_KINDS]
    if not kinds or bad:
        raise argparse.ArgumentTypeError(
            f"expected some of {','.join(VALIDATION_KINDS)}, got {text!r}"
        )
    return kinds


def _named_range(text: str) -> tuple[str, tuple[float, float]]:
    name, sep, rest = text.partition("=")
    if not sep or not name.strip():
        raise argparse.ArgumentTypeError(f"expected NAME=LO,HI, got {text!r}")
    return name.strip(), _pair("LO,HI")(rest)
