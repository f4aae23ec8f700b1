"""``acrobot simulate``: one closed-loop run, a short summary, optional plot, GIF and data.

The defaults are the paper's Fig. 3 case (sec. IV): paper parameters, ``θp = 10°,
θa = −35°`` at rest, gains ``(Kpθ, Kdθ, Kpr, Kdr) = (900, 900, 350, −900)``, the ``literal``
variant, 10 s, RK4 at ``dt = 1e-3 s``.
"""

from __future__ import annotations

import argparse
from typing import Any

import numpy as np

from ..controllers import PAPER_GAINS  # noqa: F401  (acrobot.cli.simulate.PAPER_GAINS)
from ..criteria import ConvergenceCriterion
from ..simulate import METHODS, Push, Trajectory, simulate
from ..viz.animate import MAX_FPS
from ._common import (
    add_controller_arguments,
    add_plant_arguments,
    controller_from_args,
    controller_label,
    number_list,
    output_path,
    plant_from_args,
    plant_label,
    positive_float,
    positive_int,
)
from ._html import add_html_arguments, write_html

__all__ = ["register", "run", "summary"]

#: The paper's Fig. 3 initial state (θp, θa, θ̇p, θ̇a) [deg, deg/s].
FIG3_X0_DEG = (10.0, -35.0, 0.0, 0.0)
#: Refuse runs with more steps than this (the state array alone would be ~640 MB).
MAX_STEPS = 20_000_000
#: Window at the end of the run over which the θs and rs ranges are reported [s].
TAIL = 2.0

PLOT_SUFFIXES = (".png", ".pdf", ".svg")
ANIMATION_SUFFIXES = (".gif",)
DATA_SUFFIXES = (".npz", ".csv")


def register(subparsers: Any) -> argparse.ArgumentParser:
    """Add the ``simulate`` parser to ``subparsers`` and return it."""
    p = subparsers.add_parser(
        "simulate",
        help="simulate one closed-loop run (default: the paper's Fig. 3 case)",
        description="Simulate the Acrobot under a balance controller and print a summary. "
        "Defaults: the paper's Fig. 3 case (paper parameters, θp = 10°, θa = -35° at rest, "
        "gains 900,900,350,-900, literal variant, 10 s, RK4, dt = 1e-3 s).",
        epilog="Angles in degrees, rates in deg/s. Example: "
        "acrobot simulate --x0 -10,20,0,0 --t-final 5 --plot run.png",
    )
    add_plant_arguments(p)
    run_ = p.add_argument_group("run")
    run_.add_argument(
        "--x0",
        type=number_list(4, "THP,THA,DTHP,DTHA"),
        metavar="THP,THA,DTHP,DTHA",
        default=FIG3_X0_DEG,
        help="initial state [deg, deg/s] (default: 10,-35,0,0)",
    )
    run_.add_argument(
        "--t-final",
        type=positive_float,
        default=10.0,
        metavar="S",
        help="duration [s] (default: 10)",
    )
    run_.add_argument(
        "--dt",
        type=positive_float,
        default=1e-3,
        metavar="S",
        help="RK4 step, output sampling of adaptive [s] (default: 1e-3)",
    )
    run_.add_argument(
        "--method",
        choices=METHODS,
        default="rk4",
        help="integrator (default: rk4, torque held over each step)",
    )
    run_.add_argument(
        "--physics",
        choices=("acrobot", "mujoco"),
        default="acrobot",
        help="whose integrator: this package's (default) or MuJoCo's mj_step (RK4, the "
        "torque held over each --dt step; needs the 'mujoco' extra)",
    )
    run_.add_argument(
        "--push",
        type=number_list(4, "FX,FY,T0,T1"),
        metavar="FX,FY,T0,T1",
        help="force at the tip [N] over T0 <= t < T1 [s]",
    )
    ctl = add_controller_arguments(p)
    ctl.add_argument(
        "--torque-limit",
        type=positive_float,
        metavar="NM",
        help="clip the elbow torque to ±NM [N m]",
    )
    out = p.add_argument_group("output")
    out.add_argument(
        "--plot",
        type=output_path(PLOT_SUFFIXES),
        metavar="OUT.png",
        help="time-history figure (.png, .pdf or .svg)",
    )
    out.add_argument(
        "--animate",
        type=output_path(ANIMATION_SUFFIXES),
        metavar="OUT.gif",
        help="animation of the links, CoM and equivalent pendulum",
    )
    out.add_argument(
        "--fps",
        type=positive_int,
        default=20,
        help="frames per second of the animation, at most 50 (default: 20)",
    )
    out.add_argument(
        "--save",
        type=output_path(DATA_SUFFIXES),
        metavar="OUT.npz",
        help="trajectory data, .npz or .csv (read back with Trajectory.load)",
    )
    add_html_arguments(p)
    return p


def _fmt_state(x: np.ndarray) -> str:
    d = np.degrees(x)
    return f"θp = {d[0]:.4f}°, θa = {d[1]:.4f}°, θ̇p = {d[2]:.4f}°/s, θ̇a = {d[3]:.4f}°/s"


def summary(traj: Trajectory, criterion: ConvergenceCriterion | None = None) -> list[str]:
    """Lines of the run summary: final state, max |τa|, θs/rs ranges at the end, settling.

    Parameters
    ----------
    traj : Trajectory
    criterion : ConvergenceCriterion, optional
        Default ``ConvergenceCriterion()``.

    Returns
    -------
    list of str
    """
    crit = ConvergenceCriterion() if criterion is None else criterion
    t = traj.t
    tail = t >= t[-1] - TAIL - 1e-9 * TAIL  # samples of the last TAIL seconds
    sip = traj.sip[tail]
    ths = np.degrees(sip[:, 0])
    rs = sip[:, 1]
    span = t[-1] - t[tail][0]
    converged, settle = crit.evaluate(t, traj.x)
    if converged:
        verdict = f"yes, at t = {settle:.3f} s"
    elif t[-1] - t[0] < crit.hold:
        verdict = f"no (the run is shorter than the {crit.hold:g} s hold)"
    else:
        verdict = "no"
    return [
        f"final state: {_fmt_state(traj.x[-1])}  (t = {t[-1]:g} s)",
        f"max |τa|:    {np.max(np.abs(traj.u)):.4g} N m",
        f"last {span:g} s:    θs in [{ths.min():.3f}, {ths.max():.3f}]°, "
        f"rs in [{rs.min():.4f}, {rs.max():.4f}] m (rs upright = {traj.params.r_upright:.4f} m)",
        f"settled:     {verdict}",
        f"criterion:   {crit.describe()}",
    ]


def run(args: argparse.Namespace) -> int:
    """Simulate, print the summary, write the requested outputs. Returns 0."""
    params = plant_from_args(args)
    source = plant_label(args)
    ctrl = controller_from_args(args, params)
    label = controller_label(ctrl)
    x0 = np.radians(np.asarray(args.x0, dtype=float))
    push = None if args.push is None else Push(*args.push)
    if args.animate is not None and args.fps > MAX_FPS:
        raise ValueError(f"--fps must be at most {MAX_FPS} (GIF delays are whole 1/100 s)")
    if args.t_final / args.dt > MAX_STEPS:
        raise ValueError(
            f"t_final / dt = {args.t_final / args.dt:.3g} steps is more than {MAX_STEPS:.0e}"
        )
    if args.physics == "mujoco":
        if args.method != "rk4":
            raise ValueError("--physics mujoco integrates with MuJoCo's RK4: drop --method")
        from .. import mujoco as mj  # raises a one-line ImportError naming the extra

        traj = mj.simulate(
            params, ctrl, x0, args.t_final, dt=args.dt, push=push, torque_limit=args.torque_limit
        )
    else:
        traj = simulate(
            params,
            ctrl,
            x0,
            args.t_final,
            dt=args.dt,
            method=args.method,
            push=push,
            torque_limit=args.torque_limit,
        )
    extras = []
    if push is not None:
        extras.append(
            f"push ({push.fx:g}, {push.fy:g}) N at the tip for "
            f"{push.t_start:g} <= t < {push.t_end:g} s"
        )
    if args.torque_limit is not None:
        extras.append(f"|τa| <= {args.torque_limit:g} N m")
    engine_label = "mujoco mj_step" if args.physics == "mujoco" else args.method
    print(f"acrobot simulate: params {source}, {label}")
    print(
        f"run:         {engine_label}, dt = {args.dt:g} s, t_final = {args.t_final:g} s"
        + "".join(f", {e}" for e in extras)
    )
    print(f"x0:          {_fmt_state(x0)}")
    for line in summary(traj):
        print(line)
    if args.save is not None:
        traj.save(args.save)
        print(f"wrote {args.save}")
    if args.plot is not None:
        from ..viz import plot_trajectory  # matplotlib only when asked for

        fig = plot_trajectory(traj, title=f"{source}, {label}")
        fig.savefig(args.plot, dpi=120)
        print(f"wrote {args.plot}")
    if args.animate is not None:
        from ..viz import animate_trajectory

        animate_trajectory(traj, args.animate, fps=args.fps)
        print(f"wrote {args.animate}")
    if args.html is not None:
        from ..viz.html import run_page

        write_html(args.html, run_page(traj, title=f"{source}, {label}"))
    return 0
