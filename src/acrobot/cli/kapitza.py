"""``acrobot kapitza``: the generalized Kapitza analysis (paper sec. III) of one run.

Either a saved trajectory (``--from run.npz|csv``, :meth:`Trajectory.load`) or a simulation.
The simulation defaults are the paper's Fig. 2 case: paper parameters, gains
``(Kpθ, Kdθ, Kpr, Kdr) = (200, 100, 0, 100)``, ``θp = 28°, θa = 0`` at rest, the literal
variant, 30 s, RK4 at ``dt = 1e-4 s`` (this fast "fan" run blows up at 1e-3 s) kept every
10 steps. Prints the fast frequency ``ω``, the two dominant θs frequencies and amplitudes, the
predicted (minimum of ``U_eff``, eq. 47) against the simulated slow equilibria, tangential and
radial, and the decay rate of the slow envelope; ``--plot`` draws the potentials and Fig. 2.
"""

from __future__ import annotations

import argparse
import math
from typing import Any

import numpy as np

from ..analysis.kapitza import (
    FIG2_GAINS,
    FIG2_X0_DEG,
    FORCE_KINDS,
    Fig2Data,
    simulate_recorded,
    spectrum_data,
)
from ..controllers import ComSip
from ..criteria import ConvergenceCriterion
from ..simulate import Trajectory
from ._common import nonnegative_float, number_list, positive_float, positive_int
from .options import (
    add_controller,
    add_output,
    add_plant,
    add_run,
    controller_from_args,
    plant_from_args,
    plant_label,
)
from .validate import Outputs, check_request

__all__ = ["register", "run", "report"]

#: Simulation defaults (the paper's Fig. 2 case).
DEFAULT_T_FINAL = 30.0
DEFAULT_DT = 1e-4
DEFAULT_RECORD_EVERY = 10
#: Refuse runs with more RK4 steps than this.
MAX_STEPS = 50_000_000
#: Working memory per recorded sample [bytes]: the trajectory and the analysis' arrays.
BYTES_PER_SAMPLE = 400


def register(subparsers: Any) -> argparse.ArgumentParser:
    """Add the ``kapitza`` parser to ``subparsers`` and return it."""
    p = subparsers.add_parser(
        "kapitza",
        help="Kapitza effective-potential analysis of a run (default: the paper's Fig. 2 case)",
        description="Generalized Kapitza analysis (paper sec. III, eq. 29-47) of one run: fast "
        "frequency, slow/fast split, Fourier coefficients of the fast CoM forces, tangential "
        "and radial effective potentials and their minima against the simulated slow "
        "equilibrium. Defaults: the paper's Fig. 2 case (gains 200,100,0,100, θp = 28°, θa = 0 "
        "at rest, literal variant, 30 s, RK4 dt = 1e-4 s kept every 10 steps).",
        epilog="Angles in degrees. Example: acrobot kapitza --x0 10,-35,0,0 --gains "
        "900,900,350,-900 --plot k.png ; acrobot kapitza --from run.npz",
    )
    src = p.add_argument_group("source")
    src.add_argument(
        "--from",
        dest="source",
        metavar="TRAJ.npz",
        help="analyse a saved trajectory (.npz or .csv of acrobot simulate --save) instead of "
        "simulating",
    )
    add_plant(p, title="plant (simulation)")
    sim = add_run(p, t_final=None, dt=None, torque_limit=False, workers=None,
                  title="simulation (default: 30 s, dt = 1e-4 s)")  # fmt: skip
    sim.add_argument(
        "--x0",
        type=number_list(4, "THP,THA,DTHP,DTHA"),
        metavar="THP,THA,DTHP,DTHA",
        help="initial state [deg, deg/s] (default: 28,0,0,0)",
    )
    sim.add_argument(
        "--record-every", type=positive_int, metavar="K", help="keep every K-th step (10)"
    )
    add_controller(p, choices=("comsip",), default_gains=FIG2_GAINS, design=False)
    ana = p.add_argument_group("analysis")
    ana.add_argument(
        "--kind",
        choices=FORCE_KINDS,
        default="realised",
        help="CoM forces: realised (from the motion, default) or commanded (controller terms)",
    )
    ana.add_argument("--harmonics", type=positive_int, default=5, help="harmonics K (5)")
    ana.add_argument("--omega", type=positive_float, metavar="RAD_S", help="fast ω [rad/s]")
    ana.add_argument(
        "--transient",
        type=nonnegative_float,
        default=0.0,
        metavar="S",
        help="seconds skipped at the start (0)",
    )
    ana.add_argument("--bins", type=positive_int, default=16, help="bins of the slow coordinate")
    out = p.add_argument_group("output")
    add_output(
        out,
        "--plot",
        "plot",
        "figure: θs and its spectrum (Fig. 2), tangential and radial potentials",
    )
    return p


def _trajectory(args: argparse.Namespace) -> tuple[Trajectory, ComSip | None, str]:
    """The run to analyse, the ComSip controller if known, and a one-line description."""
    sim_opts = ("preset", "params", "x0", "t_final", "dt", "record_every")
    if args.source is not None:
        given = [o for o in sim_opts if getattr(args, o) is not None]
        if given:
            opts = ", ".join("--" + o.replace("_", "-") for o in given)
            raise ValueError(f"{opts}: simulation options do not apply with --from")
        traj = Trajectory.load(args.source)
        ctrl = None
        if args.gains is not None or args.variant is not None or args.param is not None:
            ctrl = controller_from_args(args, traj.params)
        if args.kind == "commanded" and ctrl is None:
            raise ValueError("--kind commanded with --from needs the run's --gains (and --variant)")
        return traj, ctrl, f"trajectory {args.source} ({traj.t.size} samples)"
    params = plant_from_args(args)
    source = plant_label(args)
    x0_deg = FIG2_X0_DEG if args.x0 is None else args.x0
    t_final = DEFAULT_T_FINAL if args.t_final is None else args.t_final
    dt = DEFAULT_DT if args.dt is None else args.dt
    every = DEFAULT_RECORD_EVERY if args.record_every is None else args.record_every
    if dt > t_final:
        raise ValueError(f"--dt ({dt:g} s) is longer than --t-final ({t_final:g} s)")
    check_request(args, states=1, bytes_per_state=BYTES_PER_SAMPLE * t_final / dt / every,
                  steps_per_state=t_final / dt, max_steps=MAX_STEPS, what="run")  # fmt: skip
    ctrl = controller_from_args(args, params)
    traj = simulate_recorded(params, ctrl, np.radians(np.asarray(x0_deg, float)), t_final, dt,
                             every)  # fmt: skip
    g = ",".join(f"{v:g}" for v in ctrl.gains)
    x0s = ",".join(f"{v:g}" for v in x0_deg)
    desc = (
        f"params {source}, comsip {ctrl.variant} gains {g}, x0 {x0s} deg, {t_final:g} s, "
        f"dt {dt:g} s kept every {every}"
    )
    return traj, ctrl, desc


def _deg(x: float) -> str:
    return "n/a" if not math.isfinite(x) else f"{math.degrees(x):.4g}°"


def _num(x: float, fmt: str = ".4g", unit: str = "") -> str:
    return "n/a" if not math.isfinite(x) else f"{x:{fmt}}{unit}"


def report(data: Fig2Data, criterion: ConvergenceCriterion | None = None) -> list[str]:
    """Lines of the ``acrobot kapitza`` report for one analysed run."""
    r = data.analysis
    tg, rd = r.tangential, r.radial
    env = data.envelope
    crit = ConvergenceCriterion() if criterion is None else criterion
    converged, settle = crit.evaluate(data.traj.t, data.traj.x)
    fast = "n/a" if data.fast is None else f"{data.fast[0]:.4g} Hz, amplitude {_deg(data.fast[1])}"
    slow = "n/a" if data.slow is None else f"{data.slow[0]:.4g} Hz, amplitude {_deg(data.slow[1])}"
    rate = _num(env.decay_rate, ".3g", " 1/s")
    trend = "decays" if env.decays else "does not decay" if math.isfinite(env.decay_rate) else ""
    lines = [
        f"ω:              {_num(r.omega, '.5g', ' rad/s')} = "
        f"{_num(r.omega / (2 * math.pi), '.5g', ' Hz')}"
        f" ({r.omega_source}); θa rotation {r.theta_a_rate:.4g} Hz"
        + (" (helicopter)" if r.helicopter else "")
        + f"; ω0 = sqrt(g/rs) = {r.omega0:.4g} rad/s",
        f"θs fast peak:   {fast}",
        f"θs slow peak:   {slow}",
        f"fast forcing:   {'yes' if r.fast_forcing else 'no fast forcing'} "
        f"(ω/ω0 = {_num(r.omega / r.omega0, '.3g')}, line prominence "
        f"{_num(r.fast_prominence, '.3g')}; rule: helicopter, or ω >= 3 ω0 with a θs line "
        "of amplitude >= 0.057° and prominence >= 5)",
        f"slow envelope:  decay rate {rate} {trend} ({len(env.t_peaks)} lobes), "
        f"lobe frequency {_num(env.lobe_frequency, '.3g', ' Hz')}",
        f"tangential:     U_eff min at θs = {_deg(tg.X_min)}"
        + ("" if tg.interior else " (edge of the visited range)")
        + f", simulated slow equilibrium {_deg(tg.X_sim)}; stiffness [N/m] gravity "
        f"{_num(tg.stiffness['static'], '.4g')}, ponderomotive "
        f"{_num(tg.stiffness['ponderomotive'], '.4g')}",
        f"radial:         U_eff min at rs = {_num(rd.X_min, '.4f', ' m')}"
        + ("" if rd.interior else " (edge of the visited range)")
        + f", simulated slow equilibrium {_num(rd.X_sim, '.4f', ' m')}",
        f"prediction:     {_prediction(r, tg)}",
        f"converged:      {'yes, at t = ' + format(settle, '.3f') + ' s' if converged else 'no'}"
        f" ({crit.describe()})",
    ]
    return lines


def _prediction(r: Any, tg: Any) -> str:
    """The prediction with the reason that decided it (the rule: fast forcing and an interior
    tangential U_eff minimum within the tolerance of upright)."""
    where = f"tangential U_eff minimum at θs = {_deg(tg.X_min)}"
    if r.predicted_stable:
        return f"stable ({where}, within {_deg(r.tolerance)} of upright, with fast forcing)"
    if not r.fast_forcing:
        return "not stable (no fast forcing)"
    if not (tg.interior and math.isfinite(tg.X_min)):
        return f"not stable ({where} is the edge of the visited range, no interior minimum)"
    return f"not stable ({where}, not within {_deg(r.tolerance)} of upright)"


def run(args: argparse.Namespace) -> int:
    """Load or simulate, analyse, print the report, draw the figure. Returns 0."""
    traj, ctrl, desc = _trajectory(args)
    data = spectrum_data(
        traj,
        args.harmonics,
        omega=args.omega,
        kind=args.kind,
        controller=ctrl,
        transient=args.transient,
        bins=args.bins,
    )
    print(f"acrobot kapitza: {desc}, {args.kind} forces, K = {args.harmonics}")
    for line in report(data):
        print(line)
    if args.plot is not None:
        from ..viz.kapitza import plot_effective_potential, plot_fig2
        from ..viz.plots import new_figure

        fig = new_figure(figsize=(11, 8), layout="constrained")
        axes = fig.subplots(2, 2)
        plot_fig2(data, ax=(axes[0, 0], axes[0, 1]))
        plot_effective_potential(data.analysis, ax=(axes[1, 0], axes[1, 1]))
        fig.suptitle(desc, fontsize=8)
        with Outputs() as out:
            fig.savefig(out.path(args.plot), dpi=110)
            print(f"wrote {out.commit()[0]}")
    return 0
