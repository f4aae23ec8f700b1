"""``acrobot basin``: the basin of attraction of a controller on a grid of initial angles.

A thin layer over :func:`acrobot.analysis.basin.basin_map`: defaults are the paper's plant and
ComSip controller (printed gains, ``literal`` variant), a 37 x 37 grid over
``[-180, 180)°`` of θp and θa at rest, 30 s runs at ``dt = 1e-3 s`` and the default
:class:`~acrobot.criteria.ConvergenceCriterion`. With ``--store PATH.zarr`` finished chunks are
kept: the same command run again after a kill or Ctrl-C resumes and gives the same result as
an uninterrupted run. ``--scheduler tcp://HOST:8786`` runs the chunks on a Dask cluster
(:mod:`acrobot.analysis.sweep` explains how to start one). ``--fast`` runs the SIMD kernel
(``precision="fast"``); the kernel is part of the sweep's configuration, so a store of one
kernel is never resumed by the other.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from typing import Any

from ..controllers import Saturated
from ..integrate import steps
from ._common import number_list, parse_numbers, positive_int
from ._html import add_html_arguments, write_html
from .options import (
    add_controller,
    add_criterion,
    add_grid_axis,
    add_output,
    add_plant,
    add_precision,
    add_run,
    controller_from_args,
    criterion_from_args,
    grid_epilog,
    plant_from_args,
    plant_label,
    precision_from_args,
    precision_label,
    torque_limit_from_args,
)
from .validate import Outputs, check_request

__all__ = ["register", "run", "parse_velocities"]

#: Refuse sweeps of more trajectory-steps than this (about an hour at 3e6 steps/s per core).
MAX_TOTAL_STEPS = 2e10
#: Working memory per grid point [bytes]: the initial state, the outputs of the sweep and
#: their Dataset (measured: tests/test_validation.py).
BYTES_PER_RUN = 200


def parse_velocities(text: str) -> list[tuple[float, float]]:
    """Argument type ``DTHP:DTHA,DTHP:DTHA,...`` [deg/s]: one or more velocity slices."""
    out = []
    for item in text.split(","):
        parts = item.split(":")
        if len(parts) != 2:
            raise argparse.ArgumentTypeError(
                f"expected DTHP:DTHA pairs separated by commas, got {item.strip()!r} in {text!r}"
            )
        out.append(parse_numbers(",".join(parts), 2, "DTHP:DTHA"))
    return out  # type: ignore[return-value]  # pairs: parse_numbers(..., 2, ...)


def register(subparsers: Any) -> argparse.ArgumentParser:
    """Add the ``basin`` parser to ``subparsers`` and return it."""
    p = subparsers.add_parser(
        "basin",
        help="basin of attraction on a grid of initial angles (resumable, Dask-ready)",
        description="Map which initial states (θp, θa) [deg], at given initial rates "
        "(θ̇p, θ̇a) [deg/s], the controller brings to upright. Defaults: paper parameters, "
        "comsip with gains 900,900,350,-900 (literal), 36 x 36 points over -180..170° "
        "(a full turn in 10° steps), at rest, 30 s, dt = 1e-3 s.",
        epilog=grid_epilog(
            "acrobot basin --thp -90,90,19 --tha -90,90,19 --velocities 0:0,57.3:171.9 "
            "--store run.zarr --plot basin.png  (run it again after Ctrl-C to resume)"
        ),
    )
    add_plant(p)
    add_controller(p)
    grid = p.add_argument_group("grid")
    add_grid_axis(grid, "--thp", (-180.0, 170.0, 36), "initial θp")
    add_grid_axis(grid, "--tha", (-180.0, 170.0, 36), "initial θa")
    vel = grid.add_mutually_exclusive_group()
    vel.add_argument(
        "--velocities",
        type=parse_velocities,
        metavar="DTHP:DTHA,...",
        help="initial-rate slices (θ̇p, θ̇a) [deg/s] (default: 0:0)",
    )
    vel.add_argument(
        "--velocity",
        type=number_list(2, "DTHP,DTHA"),
        action="append",
        metavar="DTHP,DTHA",
        help="one initial-rate slice [deg/s]; repeat for more",
    )
    run = add_run(p, t_final=30.0)
    add_precision(run, "a --store keeps the kernel's own results")
    run.add_argument("--stop", action="store_true",
                     help="with --fast: rows that enter the verified region of the "
                     "controller's catch LQR stop there (same outcomes and settle times, "
                     "fewer steps; a t_stopped variable in --save/--store)")  # fmt: skip
    add_criterion(p)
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
    out = p.add_argument_group("output")
    add_output(out, "--plot", "plot", "map per velocity slice")
    add_html_arguments(p, maps=True)
    return p


def _pct(x: float) -> str:
    return f"{100.0 * x:.1f}%"


def run(args: argparse.Namespace) -> int:
    """Run (or resume) the basin sweep, print the summary, write the plot. Returns 0."""
    from ..analysis.basin import basin_dataset, basin_sweep, run_basin
    from ..analysis.sweep import SweepInterrupted, describe_holder

    if not args.wait >= 0:  # NaN too
        raise ValueError(f"--wait must be >= 0 seconds, got {args.wait:g}")
    if args.workers is not None and args.scheduler is not None:
        raise ValueError("--workers applies to local runs; Dask workers use their own threads")
    if args.store is not None and not args.store.strip():
        raise ValueError("--store must not be empty")
    if args.stop and not args.fast:
        raise ValueError("--stop runs on the SIMD kernel: it needs --fast")
    if args.velocity is not None:
        velocities_deg = [tuple(v) for v in args.velocity]
    elif args.velocities is not None:
        velocities_deg = args.velocities
    else:
        velocities_deg = [(0.0, 0.0)]
    n_rows = len(velocities_deg) * args.thp[2] * args.tha[2]
    check_request(args, states=n_rows, bytes_per_state=BYTES_PER_RUN,
                  steps_per_state=steps(args.t_final, args.dt), max_steps=MAX_TOTAL_STEPS,
                  what="grid points")  # fmt: skip
    params = plant_from_args(args)
    source = plant_label(args)
    ctrl = controller_from_args(args, params)
    limit = torque_limit_from_args(args)
    if limit is not None:  # --torque-limit, else the --design file's
        ctrl = Saturated(ctrl, limit)
    velocities = [tuple(math.radians(v) for v in vel) for vel in velocities_deg]
    crit = criterion_from_args(args)
    precision = precision_from_args(args)
    sweep = basin_sweep(params, ctrl, thp_deg=args.thp, tha_deg=args.tha, rates=velocities,
                        t_final=args.t_final, dt=args.dt, criterion=crit, precision=precision,
                        stop=args.stop)  # fmt: skip
    n_steps = sweep.config["n_steps"]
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
    (p0, p1, pn), (a0, a1, an) = args.thp, args.tha
    print(f"acrobot basin: params {source}, {cfg['controller']['description']}")
    print(
        f"grid:        θp {pn} points in [{p0:g}, {p1:g}]°, θa {an} points in [{a0:g}, {a1:g}]°,"
        f" {n_v} velocity slice{'s' if n_v > 1 else ''}: {sweep.n_rows} runs"
    )
    print(f"run:         rk4, dt = {args.dt:g} s, t_final = {args.t_final:g} s, "
          f"{precision_label(precision)}")  # fmt: skip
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
            dthp, dtha = velocities_deg[k]
            print(
                f"  (θ̇p, θ̇a) = ({dthp:g}, {dtha:g}) °/s: {_pct(c.mean())} "
                f"({int(c.sum())} of {c.size})"
            )
    heli = ds.helicopter.values
    print(f"helicopter:  {_pct(heli.mean())} ({int(heli.sum())} of {heli.size})")
    print(f"diverged:    {int(ds.diverged.values.sum())}")
    done = rep.rows_computed * n_steps
    rate = f", {done / rep.elapsed:.3g} steps/s" if done and rep.elapsed > 0 else ""
    print(f"wall time:   {wall:.2f} s ({done:.3g} steps computed{rate})")
    if "t_stopped" in ds:
        import numpy as np

        t = ds.t_stopped.values
        run = np.where(np.isfinite(t), t, args.t_final).mean() / args.t_final
        print(
            f"early stop:  {_pct(np.isfinite(t).mean())} of the rows stopped in the "
            f"certified region; {_pct(1.0 - run)} of the trajectory-steps saved"
        )
    with Outputs() as out:  # --plot and --html: all or none, also when interrupted
        if args.plot is not None:
            from ..viz.basin import plot_basin  # matplotlib only when asked for

            plot_basin(ds).savefig(out.path(args.plot), dpi=120)
        if args.html is not None:
            from ..analysis.replay import basin_replays
            from ..viz.html import basin_page

            replays = basin_replays(ds, ctrl, frame_dt=args.html_frame_dt,
                                    max_cells=args.html_cells, workers=args.workers)  # fmt: skip
            page = basin_page(ds, replays, title=f"Basin of attraction, {source}")
            write_html(out, args.html, page)
        for path in out.commit():
            print(f"wrote {path}")
    return 0
