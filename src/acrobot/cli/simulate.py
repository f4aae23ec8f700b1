"""``acrobot simulate``: one closed-loop run, a short summary, optional plot, GIF and data.

The defaults are the paper's Fig. 3 case (sec. IV): paper parameters, ``θp = 10°,
θa = −35°`` at rest, gains ``(Kpθ, Kdθ, Kpr, Kdr) = (900, 900, 350, −900)``, the ``literal``
variant, 10 s, RK4 at ``dt = 1e-3 s``.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import numpy as np

from ..controllers import PAPER_GAINS  # noqa: F401  (acrobot.cli.simulate.PAPER_GAINS)
from ..conventions import wrap_angle
from ..criteria import ConvergenceCriterion
from ..simulate import METHODS, Push, Trajectory, simulate
from ..viz.animate import MAX_FPS
from ._common import number_list, positive_int
from ._html import add_html_arguments, write_html
from .options import (
    add_controller,
    add_output,
    add_plant,
    add_run,
    controller_from_args,
    controller_label,
    plant_from_args,
    plant_label,
    torque_limit_from_args,
)
from .validate import Outputs, check_request

__all__ = ["register", "run", "summary"]

#: The paper's Fig. 3 initial state (θp, θa, θ̇p, θ̇a) [deg, deg/s].
FIG3_X0_DEG = (10.0, -35.0, 0.0, 0.0)
#: Refuse runs with more steps than this (minutes of the Python integrator; the memory
#: bound, about 4e6 steps by default, comes first).
MAX_STEPS = 20_000_000
#: Working memory per recorded step [bytes]: t, x, u and what the summary, the saved file
#: and the plot derive from them (measured: tests/test_validation.py).
BYTES_PER_STEP = 400
#: Window at the end of the run over which the θs and rs ranges are reported [s].
TAIL = 2.0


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
    add_plant(p)
    run_ = add_run(p, t_final=10.0, workers=None)
    run_.add_argument(
        "--x0",
        type=number_list(4, "THP,THA,DTHP,DTHA"),
        metavar="THP,THA,DTHP,DTHA",
        default=FIG3_X0_DEG,
        help="initial state [deg, deg/s] (default: 10,-35,0,0)",
    )
    run_.add_argument(
        "--method",
        choices=METHODS,
        default="rk4",
        help="integrator (default: rk4, torque held over each step; adaptive: --dt is the "
        "output sampling)",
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
    add_controller(p)
    out = p.add_argument_group("output")
    add_output(out, "--plot", "plot", "time-history figure")
    add_output(out, "--animate", "animation", "animation of the links, CoM and equivalent "
               "pendulum")  # fmt: skip
    out.add_argument(
        "--fps",
        type=positive_int,
        default=20,
        help="frames per second of the animation, at most 50 (default: 20)",
    )
    add_output(out, "--save", "trajectory", "trajectory data (read back with Trajectory.load)")
    add_html_arguments(p)
    return p


def _fmt_angle(a: float) -> str:
    """An angle [rad] wrapped to (-180, 180] [deg], with the whole turns it wound if any."""
    w = wrap_angle(a)
    turns = round((a - w) / (2.0 * np.pi))  # type: ignore[arg-type, unused-ignore]
    return f"{np.degrees(w):.4f}°" + (f" ({turns:+d} turns)" if turns else "")


def _fmt_state(x: np.ndarray) -> str:
    d = np.degrees(x)
    return (f"θp = {_fmt_angle(x[0])}, θa = {_fmt_angle(x[1])}, θ̇p = {d[2]:.4f}°/s, "
            f"θ̇a = {d[3]:.4f}°/s")  # fmt: skip


def summary(traj: Trajectory, criterion: ConvergenceCriterion | None = None) -> list[str]:
    """Lines of the run summary: final state, max ``|τa|``, θs/rs ranges at the end, settling.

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
    x0 = np.radians(np.asarray(args.x0, dtype=float))
    push = None if args.push is None else Push(*args.push)
    if args.animate is not None and args.fps > MAX_FPS:
        raise ValueError(f"--fps must be at most {MAX_FPS} (GIF delays are whole 1/100 s)")
    if args.physics == "mujoco" and args.method != "rk4":
        raise ValueError("--physics mujoco integrates with MuJoCo's RK4: drop --method")
    n_steps = args.t_final / args.dt
    check_request(args, states=1, bytes_per_state=BYTES_PER_STEP * n_steps,
                  steps_per_state=n_steps, max_steps=MAX_STEPS, what="run")  # fmt: skip
    params = plant_from_args(args)
    source = plant_label(args)
    ctrl = controller_from_args(args, params)
    limit = torque_limit_from_args(args)
    label = controller_label(ctrl)
    if args.physics == "mujoco":
        from .. import mujoco as mj  # raises a one-line ImportError naming the extra

        traj = mj.simulate(params, ctrl, x0, args.t_final, dt=args.dt, push=push,
                           torque_limit=limit)  # fmt: skip
    else:
        traj = simulate(params, ctrl, x0, args.t_final, dt=args.dt, method=args.method,
                        push=push, torque_limit=limit)  # fmt: skip
    extras = []
    if push is not None:
        cut = push.t_end > args.t_final  # check_args refused a push after the run
        extras.append(
            f"push ({push.fx:g}, {push.fy:g}) N at the tip for "
            f"{push.t_start:g} <= t < {min(push.t_end, args.t_final):g} s"
            + (f" (cut at the run's end; --push asked for {push.t_end:g} s)" if cut else "")
        )
    if limit is not None:
        extras.append(f"|τa| <= {limit:g} N m")
    engine_label = "mujoco mj_step" if args.physics == "mujoco" else args.method
    print(f"acrobot simulate: params {source}, {label}")
    print(
        f"run:         {engine_label}, dt = {args.dt:g} s, t_final = {args.t_final:g} s"
        + "".join(f", {e}" for e in extras)
    )
    print(f"x0:          {_fmt_state(x0)}")
    for line in summary(traj):
        print(line)
    # figure titles: the design file's name, not its whole path
    short = (
        source
        if args.design is None or args.params is not None or args.preset is not None
        else f"{Path(args.design).name} (design)"
    )
    with Outputs() as out:
        if args.save is not None:
            traj.save(out.path(args.save))
        if args.plot is not None:
            from ..viz import plot_trajectory  # matplotlib only when asked for

            fig = plot_trajectory(traj, title=f"{short}, {label}")
            fig.savefig(out.path(args.plot), dpi=120)
        if args.animate is not None:
            from ..viz import animate_trajectory

            animate_trajectory(traj, out.path(args.animate), fps=args.fps)
        if args.html is not None:
            from ..viz.html import run_page

            write_html(out, args.html, run_page(traj, title=f"{short}, {label}"))
        for path in out.commit():
            print(f"wrote {path}")
    return 0
