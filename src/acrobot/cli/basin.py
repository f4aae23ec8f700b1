"""``acrobot basin``: the basin of attraction of a controller on a grid of initial angles.

A thin layer over :func:`acrobot.analysis.basin.basin_map`: defaults are the paper's plant and
ComSip controller (printed gains, ``literal`` variant), a 37 x 37 grid over
``[-180, 180)°`` of θp and θa at rest, 30 s runs at ``dt = 1e-3 s`` and the default
:class:`~acrobot.criteria.ConvergenceCriterion`. With ``--store PATH.zarr`` finished chunks are
kept: the same command run again after a kill or Ctrl-C resumes and gives the same result as
an uninterrupted run. ``--scheduler tcp://HOST:8786`` runs the chunks on a Dask cluster
(:mod:`acrobot.analysis.sweep` explains how to start one).
"""

from __future__ import annotations

import argparse
import sys
import time
from typing import Any

from ..controllers import Saturated
from ._common import (
    add_controller_arguments,
    add_criterion_arguments,
    add_plant_arguments,
    controller_from_args,
    criterion_from_args,
    number_list,
    output_path,
    plant_from_args,
    plant_label,
    positive_float,
    positive_int,
)
from ._html import add_html_arguments, write_html

__all__ = ["register", "run", "parse_range", "parse_velocities"]

PLOT_SUFFIXES = (".png", ".pdf", ".svg")
#: Refuse sweeps of more trajectory-steps than this (about an hour at 3e6 steps/s per core).
MAX_TOTAL_STEPS = 2e10


def parse_range(text: str) -> tuple[float, float, int]:
    """Argument type ``START,STOP,N`` [deg]: two numbers and an integer count."""
    start, stop, n = number_list(3, "START,STOP,N")(text)
    if not float(n).is_integer():
        raise argparse.ArgumentTypeError(f"N must be an integer, got {n:g} in {text!r}")
    return start, stop, int(n)


def parse_velocities(text: str) -> list[tuple[float, float]]:
    """Argument type ``DTHP:DTHA,DTHP:DTHA,...`` [rad/s]: one or more velocity slices."""
    out = []
    for item in text.split(","):
        parts = item.split(":")
        if len(parts) != 2:
            raise argparse.ArgumentTypeError(
                f"expected DTHP:DTHA pairs separated by commas, got {item.strip()!r} in {text!r}"
            )
        out.append(number_list(2, "DTHP:DTHA")(",".join(parts)))
    return out


def register(subparsers: Any) -> argparse.ArgumentParser:
    """Add the ``basin`` parser to ``subparsers`` and return it."""
    p = subparsers.add_parser(
        "basin",
        help="basin of attraction on a grid of initial angles (resumable, Dask-ready)",
        description="Map which initial states (θp, θa) [deg], at given initial rates "
        "(θ̇p, θ̇a) [rad/s], the controller brings to upright. Defaults: paper parameters, "
        "comsip with gains 900,900,350,-900 (literal), 37 x 37 points over [-180, 180)°, at "
        "rest, 30 s, dt = 1e-3 s.",
        epilog="Example: acrobot basin --thp -90,90,19 --tha -90,90,19 --velocities 0:0,1:3 "
        "--store run.zarr --plot basin.png  (run it again after Ctrl-C to resume)",
    )
    add_plant_arguments(p)
    ctl = add_controller_arguments(p)
    ctl.add_argument(
        "--torque-limit", type=positive_float, metavar="NM", help="clip |τa| to NM [N m]"
    )
    grid = p.add_argument_group("grid")
    grid.add_argument(
        "--thp",
        type=parse_range,
        default=(-180.0, 180.0, 37),
        metavar="START,STOP,N",
        help="initial θp: N points over [START, STOP) [deg] (default: -180,180,37)",
    )
    grid.add_argument(
        "--tha",
        type=parse_range,
        default=(-180.0, 180.0, 37),
        metavar="START,STOP,N",
        help="initial θa: N points over [START, STOP) [deg] (default: -180,180,37)",
    )
    vel = grid.add_mutually_exclusive_group()
    vel.add_argument(
        "--velocities",
        type=parse_velocities,
        metavar="DTHP:DTHA,...",
        help="initial-rate slices (θ̇p, θ̇a) [rad/s] (default: 0:0)",
    )
    vel.add_argument(
        "--velocity",
        type=number_list(2, "DTHP,DTHA"),
        action="append",
        metavar="DTHP,DTHA",
        help="one initial-rate slice [rad/s]; repeat for more",
    )
    run_ = p.add_argument_group("run")
    run_.add_argument(
        "--t-final", type=positive_float, default=30.0, metavar="S", help="duration [s] (30)"
    )
    run_.add_argument(
        "--dt", type=positive_float, default=1e-3, metavar="S", help="RK4 step [s] (1e-3)"
    )
    add_criterion_arguments(p)
    ex = p.add_argument_group("execution")
    ex.add_argument(
        "--store",
        metavar="PATH.zarr",
        help="keep finished chunks in this Zarr directory; rerun to resume (default: memory)",
    )
    ex.add_argument(
        "--wait",
        type=float,
        default=0.0,
        metavar="S",
        help="if another process writes --store, wait up to S seconds for it (default: 0, "
        "refuse at once naming it; inf: wait until it ends), then resume what it left",
    )
    ex.add_argument(
        "--chunk-rows",
        type=positive_int,
        metavar="N",
        help="grid points per chunk (default: 64, or the store's)",
    )
    ex.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="run the chunks on a Dask cluster, e.g. tcp://127.0.0.1:8786",
    )
    ex.add_argument(
        "--workers", type=positive_int, metavar="N", help="numba threads of a local run (all)"
    )
    out = p.add_argument_group("output")
    out.add_argument(
        "--plot",
        type=output_path(PLOT_SUFFIXES),
        metavar="OUT.png",
        help="map per velocity slice (.png, .pdf or .svg)",
    )
    add_html_arguments(p, maps=True)
    return p


def _check_range(option: str, value: tuple[float, float, int]) -> None:
    start, stop, n = value
    if n < 1:
        raise ValueError(f"{option}: the grid needs N >= 1 points, got {n}")
    if not start < stop:
        raise ValueError(f"{option}: START must be below STOP, got {start:g},{stop:g}")


def _pct(x: float) -> str:
    return f"{100.0 * x:.1f}%"


def run(args: argparse.Namespace) -> int:
    """Run (or resume) the basin sweep, print the summary, write the plot. Returns 0."""
    from ..analysis.basin import basin_dataset, basin_sweep, run_basin
    from ..analysis.sweep import SweepInterrupted, describe_holder

    if not args.wait >= 0:  # NaN too
        raise ValueError(f"--wait must be >= 0 seconds, got {args.wait:g}")
    _check_range("--thp", args.thp)
    _check_range("--tha", args.tha)
    if args.workers is not None and args.scheduler is not None:
        raise ValueError("--workers applies to local runs; Dask workers use their own threads")
    params = plant_from_args(args)
    source = plant_label(args)
    ctrl = controller_from_args(args, params)
    if args.torque_limit is not None:
        ctrl = Saturated(ctrl, args.torque_limit)
    if args.velocity is not None:
        velocities = [tuple(v) for v in args.velocity]
    elif args.velocities is not None:
        velocities = args.velocities
    else:
        velocities = [(0.0, 0.0)]
    crit = criterion_from_args(args)
    sweep = basin_sweep(params, ctrl, args.thp, args.tha, velocities, args.t_final, args.dt, crit)
    n_steps = sweep.config["n_steps"]
    if sweep.n_rows * n_steps > MAX_TOTAL_STEPS:
        raise ValueError(
            f"{sweep.n_rows} runs x {n_steps} steps = {sweep.n_rows * n_steps:.3g} steps is "
            f"more than {MAX_TOTAL_STEPS:.0e}"
        )
    t0 = time.perf_counter()
    try:
        result = run_basin(
            sweep,
            store=args.store,
            chunk_rows=args.chunk_rows,
            scheduler=args.scheduler,
            workers=args.workers,
            lock_timeout=None if args.wait == float("inf") else args.wait,
        )
    except SweepInterrupted as e:
        rep = e.report
        kept = (
            f"{rep.chunks_done} of {rep.n_chunks} chunks are kept in {args.store}; "
            "rerun the same command to resume"
            if args.store is not None
            else "nothing is kept without --store"
        )
        print(f"acrobot basin: interrupted: {kept}", file=sys.stderr)
        raise KeyboardInterrupt from None  # acrobot.cli.main: exit code 130
    wall = time.perf_counter() - t0
    ds = basin_dataset(sweep, result.data)
    rep = result.report

    cfg = sweep.config
    n_v = len(velocities)
    axes = [cfg["grid"][k] for k in ("theta_p_deg", "theta_a_deg")]
    print(f"acrobot basin: params {source}, {cfg['controller']['description']}")
    print(
        f"grid:        θp {axes[0]['n']} points in [{axes[0]['start']:g}, {axes[0]['stop']:g})°,"
        f" θa {axes[1]['n']} points in [{axes[1]['start']:g}, {axes[1]['stop']:g})°, "
        f"{n_v} velocity slice{'s' if n_v > 1 else ''}: {sweep.n_rows} runs"
    )
    print(f"run:         rk4, dt = {args.dt:g} s, t_final = {args.t_final:g} s")
    print(f"criterion:   {crit.describe()}")
    where = "local" if rep.scheduler is None else f"dask {rep.scheduler}"
    kept = "" if args.store is None else f", {rep.chunks_skipped} found done in {args.store}"
    if rep.lock_taken_over:
        kept += f" (stale lock of {describe_holder(rep.lock_taken_over)} taken over)"
    print(
        f"chunks:      {rep.n_chunks} of up to {rep.chunk_rows} runs: {rep.chunks_computed} "
        f"computed ({where}){kept}"
    )
    conv = ds.converged.values
    print(f"converged:   {_pct(conv.mean())} ({int(conv.sum())} of {conv.size})")
    if n_v > 1:
        for k in range(n_v):
            c = conv[k]
            dthp, dtha = velocities[k]
            print(
                f"  (θ̇p, θ̇a) = ({dthp:g}, {dtha:g}) rad/s: {_pct(c.mean())} "
                f"({int(c.sum())} of {c.size})"
            )
    heli = ds.helicopter.values
    print(f"helicopter:  {_pct(heli.mean())} ({int(heli.sum())} of {heli.size})")
    print(f"diverged:    {int(ds.diverged.values.sum())}")
    steps = rep.rows_computed * n_steps
    rate = f", {steps / rep.elapsed:.3g} steps/s" if steps and rep.elapsed > 0 else ""
    print(f"wall time:   {wall:.2f} s ({steps:.3g} steps computed{rate})")
    if args.plot is not None:
        from ..viz.basin import plot_basin  # matplotlib only when asked for

        fig = plot_basin(ds)
        fig.savefig(args.plot, dpi=120)
        print(f"wrote {args.plot}")
    if args.html is not None:
        from ..analysis.replay import basin_replays
        from ..viz.html import basin_page

        replays = basin_replays(ds, ctrl, frame_dt=args.html_frame_dt,
                                max_cells=args.html_cells, workers=args.workers)  # fmt: skip
        write_html(args.html, basin_page(ds, replays, title=f"Basin of attraction, {source}"))
    return 0
