"""``acrobot robustness``: RealAIGym's robustness categories, adapted to balancing.

A thin layer over :func:`acrobot.analysis.robustness.robustness_benchmark` (its module
docstring defines the categories, the "held" rule, the score and where this differs from
RealAIGym). Every controller is built by :func:`acrobot.controllers.make_controller` on the
nominal plant (``--preset`` or ``--params``) and keeps that model under model mismatch.
Prints one score per category (fraction of runs held, averaged over severities) and their
mean per controller; ``--out DIR`` writes ``scores.csv``, ``scores.md``, ``levels.csv``
(every severity) and a figure per category (success against severity). ``--quick`` is a
small smoke-test configuration (4 starts, 3 s, two severities per category). Severity lists
(``--velocity-noise 0,0.25,0.5`` ...) replace the defaults; impossible ones (a negative σ,
κ <= 0, a negative delay) are refused. ``--fast`` runs every category on the SIMD form of
the perturbed-loop kernel (:mod:`acrobot.batch.simd.perturbed`; named in the header).
"""

from __future__ import annotations

import argparse
import math
import os
from pathlib import Path
from typing import Any

from ._common import float_list, output_dir, positive_float, positive_int
from .options import (
    CONTROLLER_NAMES,
    add_controller,
    add_plant,
    add_precision,
    add_run,
    controller_label,
    controllers_from_args,
    plant_from_args,
    plant_label,
    precision_from_args,
    torque_limit_from_args,
)
from .validate import Outputs, check_request, fmt_bytes

__all__ = ["register", "run", "category_list", "write_result"]

#: Refuse benchmarks of more trajectory-steps than this (tens of minutes on 2 cores).
MAX_TOTAL_STEPS = 5e9
#: Working memory per run [bytes]: start, perturbation rows, results and tables.
BYTES_PER_RUN = 600
#: Bytes per step of measurement delay in each running kernel thread (a ring buffer of states;
#: with ``--fast`` one per lane of the thread's block: :data:`acrobot.batch.simd.LANES` times).
BYTES_PER_DELAY_STEP = 32


def category_list(text: str) -> tuple[str, ...]:
    """Argument type: comma-separated category names, each at most once."""
    from ..analysis.robustness import CATEGORIES

    names = tuple(s.strip() for s in text.split(","))
    unknown = [s for s in names if s not in CATEGORIES]
    if unknown:
        raise argparse.ArgumentTypeError(
            f"unknown category {', '.join(map(repr, unknown))} (choose from {','.join(CATEGORIES)})"
        )
    if len(set(names)) != len(names):
        raise argparse.ArgumentTypeError(f"a category is named twice in {text!r}")
    return names


#: Severity options: (option, config field, metavar, help).
_SEVERITIES = (
    ("--model-factors", "model_factors", "F,...", "model: parameter scale factors (> 0)"),
    ("--damping", "damping", "X,...", "model: added joint damping, fractions of G (>= 0)"),
    ("--coulomb", "coulomb", "X,...", "model: added Coulomb friction, fractions of G (>= 0)"),
    ("--velocity-noise", "velocity_noise", "SIGMA,...", "rate noise std [deg/s] (>= 0)"),
    ("--torque-noise", "torque_noise", "SIGMA,...", "torque noise std [N m] (>= 0)"),
    ("--lag", "lag", "K,...", "torque response κ per step (> 0; 1 ideal, > 1 overshoots)"),
    ("--delay-ms", "delay", "MS,...", "measurement delays [ms] (>= 0)"),
    ("--pulse", "pulse", "X,...", "peak pulse amplitudes, fractions of G (>= 0)"),
)


def register(subparsers: Any) -> argparse.ArgumentParser:
    """Add the ``robustness`` parser to ``subparsers`` and return it."""
    p = subparsers.add_parser(
        "robustness",
        help="robustness benchmark (RealAIGym categories, balancing from upright)",
        description="Balance from perturbed upright starts under model mismatch, velocity "
        "noise, torque noise, torque response lag, measurement delay and random pulses on "
        "both joints; one score per category (fraction of runs held: not diverged, |θp|, "
        "|θa| < 30° throughout) and their mean. Seeded: the same --seed gives the same "
        f"scores. Defaults: all {len(CONTROLLER_NAMES)} controllers "
        f"({', '.join(CONTROLLER_NAMES)}), the paper's plant, 20 starts within ±2°, 10 s. "
        "G is the plant's gravity torque scale g (mp lcp + ma (lp + lca)).",
        epilog="Example: acrobot robustness --preset spong --seed 3 --out rob/",
    )
    add_plant(p)
    add_controller(p, CONTROLLER_NAMES, many=True, title="controllers")
    r = add_run(p, t_final=None, dt=None, workers="numba threads (default: all)",
                seed="seed of every random draw (default: 0)", title="benchmark")  # fmt: skip
    r.add_argument("--quick", action="store_true", help="small smoke-test configuration")
    add_precision(r, "every category")
    r.add_argument("--n-starts", type=positive_int, metavar="N", help="starts (20; quick 4)")
    r.add_argument(
        "--start-deg", type=float, metavar="DEG", help="starts within ±DEG of upright (2)"
    )
    r.add_argument("--hold-deg", type=positive_float, metavar="DEG", help="held bound (30)")
    r.add_argument("--categories", type=category_list, metavar="NAME,...", help="categories (all)")
    s = p.add_argument_group("severities (replace the defaults)")
    for opt, _field, metavar, text in _SEVERITIES:
        s.add_argument(opt, type=float_list, metavar=metavar, help=text)
    s.add_argument("--pulses-per-joint", type=positive_int, metavar="K", help="pulses (2; 1)")
    s.add_argument(
        "--pulse-mode",
        choices=("joints", "tip"),
        help="joints: generalised torques on both joints; tip: horizontal tip forces",
    )
    o = p.add_argument_group("outputs")
    o.add_argument("--out", type=output_dir, metavar="DIR",
                   help="write scores, levels and figures into DIR")  # fmt: skip
    o.add_argument("--no-plots", action="store_true", help="with --out: tables only")
    return p


def _config(args: argparse.Namespace):
    from ..analysis.robustness import RobustnessConfig

    changes: dict[str, Any] = {}
    for opt, field, _m, _t in _SEVERITIES:
        v = getattr(args, opt[2:].replace("-", "_"))
        if v is not None:
            if field == "delay":
                v = tuple(x / 1e3 for x in v)  # ms -> s
            elif field == "velocity_noise":
                v = tuple(math.radians(x) for x in v)  # deg/s -> rad/s
            changes[field] = v
    for name in ("n_starts", "start_deg", "t_final", "dt", "hold_deg", "categories",
                 "pulses_per_joint", "pulse_mode"):  # fmt: skip
        v = getattr(args, name)
        if v is not None:
            changes[name] = v
    limit = torque_limit_from_args(args)
    if limit is not None:
        changes["torque_limit"] = limit
    return RobustnessConfig.quick(**changes) if args.quick else RobustnessConfig(**changes)


def run(args: argparse.Namespace) -> int:
    """Build the controllers, run the benchmark, print the scores, write the outputs."""
    from ..analysis.robustness import CATEGORY_TITLES, robustness_benchmark

    if args.no_plots and args.out is None:
        raise ValueError("--no-plots applies with --out only")
    cfg = _config(args)
    params = plant_from_args(args)
    n_ctrl = len(args.controllers) + (args.design is not None)
    _check_size(args, cfg, params, n_ctrl)
    ctrls = controllers_from_args(args, params)
    labels = {k: controller_label(c) for k, c in ctrls.items()}
    res = robustness_benchmark(params, ctrls, cfg, args.seed, workers=args.workers,
                               labels=labels, precision=precision_from_args(args))  # fmt: skip
    total = res.info["steps"]
    clip = "no torque limit" if cfg.torque_limit is None else f"|τa| <= {cfg.torque_limit:g} N m"
    print(f"acrobot robustness: params {plant_label(args)}"
          f"{' (quick)' if args.quick else ''}; {res.describe()}; {clip}")  # fmt: skip
    for name in res.names:
        print(f"  {name}: {labels[name]}")
    print()
    print(res.table())
    print()
    print(
        "score: fraction of runs held, averaged over the category's severities; mean: of "
        "the category scores; nominal: no perturbation (reference, not in the mean)."
    )
    print("categories: " + "; ".join(f"{CATEGORY_TITLES[c]} ({c})" for c in cfg.categories))
    if res.info["skipped"]:
        print(f"model cases skipped (zero nominal value): {', '.join(res.info['skipped'])}")
    print(f"wall time: {res.info['elapsed']:.2f} s ({total:.3g} steps)")
    if args.out is not None:
        for path in write_result(res, args.out, figures=not args.no_plots):
            print(f"wrote {path}")
    return 0


def _check_size(args: argparse.Namespace, cfg: Any, params: Any, n_ctrl: int) -> None:
    """The size bound of the benchmark, before any work (:func:`.validate.check_request`)."""
    from ..analysis.robustness import _cases
    from ..integrate import steps

    delay_steps = max((round(d / cfg.dt) for d in cfg.delay), default=0)
    if "delay" in cfg.categories and delay_steps * cfg.dt >= cfg.t_final:
        raise ValueError(
            f"--delay-ms: a delay of {max(cfg.delay):g} s is not shorter than the run "
            f"({cfg.t_final:g} s): the controller would see only the initial state"
        )
    threads = args.workers or os.cpu_count() or 1
    if args.fast:
        from ..batch.simd import LANES

        threads *= LANES  # a ring buffer per lane of each thread's block
    buffers = (delay_steps + 1) * BYTES_PER_DELAY_STEP * threads
    if args.max_memory is not None and buffers > args.max_memory:
        raise ValueError(
            f"--delay-ms: a delay of {delay_steps} steps needs {fmt_bytes(buffers)} of "
            f"buffers, more than --max-memory {fmt_bytes(args.max_memory)}"
        )
    runs = len(_cases(cfg, params, cfg.dt)) * cfg.n_starts * n_ctrl
    check_request(
        args,
        states=runs,
        bytes_per_state=BYTES_PER_RUN,
        fixed_bytes=buffers,
        steps_per_state=steps(cfg.t_final, cfg.dt),
        max_steps=MAX_TOTAL_STEPS,
    )


def write_result(res: Any, out_dir: str | Path, figures: bool = True) -> list[Path]:
    """Write ``scores.csv``, ``scores.md``, ``levels.csv`` and, with ``figures``, one
    ``robustness_<category>.png`` per category of the
    :class:`~acrobot.analysis.robustness.RobustnessResult` ``res`` into ``out_dir``
    (created if needed), all or none (:class:`.validate.Outputs`). Returns the paths."""
    with Outputs() as out:
        d = out.directory(out_dir)
        out.write_text(d / "scores.csv", res.scores_csv())
        out.write_text(d / "scores.md", res.to_markdown())
        out.write_text(d / "levels.csv", res.levels_csv())
        if figures:
            from ..viz.robustness import plot_category  # matplotlib only when asked for

            for cat in res.config.categories:
                plot_category(res, category=cat).savefig(
                    out.path(d / f"robustness_{cat}.png"), dpi=120
                )
        return out.commit()
