"""Throughput of the batch engine against the usual ways of simulating the same closed loop.

Usage::

    python bench/bench_batch.py [--quick | --full]

Closed loop: the paper's Acrobot (:meth:`AcrobotParams.paper`) under the paper's CoM-SIP
controller (``ComSip``, literal variant, printed gains), RK4 at ``dt = 1 ms`` with the torque
held over each step. The unit is the *trajectory-step*: one ``dt`` of one trajectory.

- ``simulate_many``: the compiled batch engine, ``N = 1, 1 000, 10 000`` rows from random
  initial states, with 1 and 2 workers (numba threads).
- ``simulate(engine="python")``: the project's per-step pure-Python RK4 (reference path).
- ``solve_ivp``: SciPy's RK45 with its default tolerances (rtol 1e-3, atol 1e-6) on the
  continuous closed loop (controller evaluated at every right-hand-side call); its work is
  counted as ``t_final / dt`` trajectory-steps, whatever steps it actually took.
- MuJoCo: ``mj_step`` on an equivalent MJCF model (point masses as tiny spheres, hinge axes
  about ``+y`` so MuJoCo's angles are ``-θ``, integrator RK4, timestep 1 ms), the controller
  evaluated in Python every step on the converted state.

- ``precision="fast"``: the SIMD kernels against the exact ones in the same run, runs
  interleaved, best of 3, all workers, for ComSip (the random states above) and LQR (states
  within ±2° of upright, the LQR's own region): ``simulate_many`` (:mod:`acrobot.batch.simd`),
  the robustness kernel ``run_perturbed`` under velocity noise and the comparison kernel
  ``run_metrics`` (:mod:`acrobot.batch.simd.perturbed`). Ratio fast / exact of the
  trajectory-steps/s.

``--full`` adds the timing of a 37 x 37 basin map (1369 rows x 30 s = 41 M steps). Every
mode ends with the first-call cost: a fresh interpreter importing the package and getting a
first batch result from the warm numba cache, timed from process start.

Figures depend on the machine's load: other processes share the cores (``uptime`` is printed
before and after), which mostly disturbs the 2-worker figures. To compare a change with
another commit on a loaded machine, run ``python bench/compare_ref.py REV``: both trees
measured alternately in the same run, medians and their ratio.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import textwrap
import time

import numba
import numpy as np
from scipy.integrate import solve_ivp

from acrobot import AcrobotParams, ComSip, simulate
from acrobot.batch import simulate_many
from acrobot.batch.metrics import run_metrics
from acrobot.batch.perturbed import run_perturbed
from acrobot.controllers import LQR
from acrobot.dynamics import forward_dynamics
from acrobot.kernels import controller_spec
from acrobot.simulate import RUNAWAY_RATE

DT = 1e-3  # [s]
PARAMS = AcrobotParams.paper()
CTRL = ComSip(PARAMS)
PY_NAME = "simulate(engine='python'), per-step Python RK4"
X0 = np.array([np.radians(10.0), np.radians(-35.0), 0.0, 0.0])  # the paper's Fig. 3 start


def load() -> str:
    """The 1, 5 and 15 min load averages."""
    a, b, c = os.getloadavg()
    return f"load average {a:.2f} {b:.2f} {c:.2f}"


def timed(fn, budget: float = 1.5, max_reps: int = 50, min_reps: int = 1):
    """Best wall time [s] of ``fn()`` over at least ``min_reps`` runs filling about ``budget``
    seconds (the best of several is the least disturbed by other processes), and the last
    result of ``fn``."""
    t0 = time.perf_counter()
    out = fn()
    best = time.perf_counter() - t0
    reps = max(min_reps - 1, min(max_reps, int(budget / max(best, 1e-9))))
    for _ in range(reps):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def random_x0s(n: int, seed: int = 0) -> np.ndarray:
    """Initial states at rest, θp in ±15°, θa in ±40° [rad]."""
    rng = np.random.default_rng(seed)
    x = np.zeros((n, 4))
    x[:, 0] = np.radians(rng.uniform(-15.0, 15.0, n))
    x[:, 1] = np.radians(rng.uniform(-40.0, 40.0, n))
    return x


def steps_done(res, n: int) -> int:
    """Trajectory-steps actually integrated (diverged rows stop early)."""
    k = np.where(res.diverged, np.round(res.t_diverged / res.dt), n)
    return int(k.sum())


# ----------------------------------------------------------------------------- baselines
def bench_python(t_final: float) -> float:
    dt, _ = timed(lambda: simulate(PARAMS, CTRL, X0, t_final, DT, engine="python"), budget=1.0)
    return t_final / DT / dt


def bench_compiled_single(t_final: float) -> float:
    dt, _ = timed(lambda: simulate(PARAMS, CTRL, X0, t_final, DT, engine="compiled"))
    return t_final / DT / dt


def bench_solve_ivp(t_final: float) -> tuple[float, int]:
    def rhs(t, x):
        return forward_dynamics(PARAMS, x, CTRL(t, x))

    dt, sol = timed(lambda: solve_ivp(rhs, (0.0, t_final), X0, method="RK45"), budget=1.0)
    return t_final / DT / dt, sol.nfev


def mjcf(p: AcrobotParams, timestep: float) -> str:
    """The paper's point masses as tiny spheres (inertia 2/5 m r^2 ~ 3e-9 kg m^2), massless
    links, hinges about +y (MuJoCo angle = -θ), RK4, no contacts, no damping."""
    r = 3e-5  # sphere radius [m]: the smallest with inertia above MuJoCo's mjMINVAL
    return f"""<mujoco model="acrobot-bench">
  <option timestep="{timestep!r}" integrator="RK4" gravity="0 0 {-p.g!r}">
    <flag contact="disable"/>
  </option>
  <worldbody>
    <body name="proximal">
      <joint name="passive" type="hinge" axis="0 1 0" damping="0" armature="0"/>
      <geom type="sphere" size="{r!r}" pos="0 0 {p.lp!r}" mass="{p.mp!r}"
            contype="0" conaffinity="0"/>
      <body name="distal" pos="0 0 {p.lp!r}">
        <joint name="active" type="hinge" axis="0 1 0" damping="0" armature="0"/>
        <geom type="sphere" size="{r!r}" pos="0 0 {p.la!r}" mass="{p.ma!r}"
              contype="0" conaffinity="0"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor joint="active" gear="-1"/>
  </actuator>
</mujoco>"""


def run_mujoco(mujoco, t_final: float) -> np.ndarray:
    """Closed loop on mj_step; returns the final state in this package's convention."""
    assert PARAMS.Ip == 0.0 and PARAMS.Ia == 0.0 and PARAMS.lcp == PARAMS.lp
    model = mujoco.MjModel.from_xml_string(mjcf(PARAMS, DT))
    data = mujoco.MjData(model)
    data.qpos[:] = -X0[:2]
    data.qvel[:] = -X0[2:]
    qpos, qvel, ctrl = data.qpos, data.qvel, data.ctrl
    n = int(round(t_final / DT))
    for k in range(n):
        x = np.array([-qpos[0], -qpos[1], -qvel[0], -qvel[1]])  # MuJoCo angle = -θ
        ctrl[0] = CTRL(k * DT, x)  # gear -1: ctrl is τa in our sign
        mujoco.mj_step(model, data)
    return np.array([-qpos[0], -qpos[1], -qvel[0], -qvel[1]])


def bench_mujoco(t_final: float):
    try:
        import mujoco
    except ImportError:
        return None
    dt, xf = timed(lambda: run_mujoco(mujoco, t_final), budget=1.0)
    ref = simulate(PARAMS, CTRL, X0, t_final, DT, engine="compiled").x[-1]
    return t_final / DT / dt, float(np.max(np.abs(xf - ref)))


# ------------------------------------------------------------------------------ batch
def bench_batch(n_rows: int, t_final: float, workers: int) -> tuple[float, int]:
    x0s = random_x0s(n_rows)
    n = int(round(t_final / DT))
    big = n_rows * n >= 1e6  # big runs take seconds: best of 2
    dt, res = timed(
        lambda: simulate_many(PARAMS, CTRL, x0s, t_final, DT, workers=workers),
        budget=0.0 if big else 1.0,
        min_reps=2 if big else 1,
    )
    return steps_done(res, n) / dt, int(res.diverged.sum())


def upright_x0s(n: int, seed: int = 0) -> np.ndarray:
    """Initial states at rest within ±2° of upright on both angles [rad] (LQR's region)."""
    rng = np.random.default_rng(seed)
    x = np.zeros((n, 4))
    x[:, :2] = np.radians(rng.uniform(-2.0, 2.0, (n, 2)))
    return x


def _kernel_runs(ctrl, x0s: np.ndarray, t_final: float) -> dict:
    """``{kernel: fn(precision) -> trajectory-steps integrated}`` on the rows ``x0s``."""
    n = int(round(t_final / DT))
    p_rows = PARAMS.plant_array()[None, :]
    specs = [controller_spec(ctrl)]
    rows = x0s.shape[0]
    z = np.zeros(rows, dtype=np.int64)
    noise = np.random.default_rng(1).normal(0.0, 0.1, (rows, n + 1, 2))  # rad/s

    def batch(precision: str) -> int:
        return steps_done(simulate_many(PARAMS, ctrl, x0s, t_final, DT, precision=precision), n)

    def done(k_fail: np.ndarray) -> int:
        return int(np.where(k_fail >= 0, k_fail, n).sum())

    def perturbed(precision: str) -> int:
        out = run_perturbed(p_rows, specs, x0s, n, DT, vnoise=noise, v_idx=np.arange(rows),
                            runaway=RUNAWAY_RATE, precision=precision)  # fmt: skip
        return done(out["k_fail"])

    def metrics(precision: str) -> int:
        out = run_metrics(p_rows, z, specs, z, x0s, n, DT, RUNAWAY_RATE, 0.01, 0.05,
                          precision=precision)  # fmt: skip
        return done(out["k_fail"])

    return {"simulate_many": batch, "run_perturbed (robustness)": perturbed,
            "run_metrics (compare)": metrics}  # fmt: skip


def bench_precision(n_rows: int, t_final: float, reps: int = 3) -> dict:
    """Best trajectory-steps/s of the exact and the fast kernel, runs interleaved (the same
    load on both): ``{(controller, kernel): {"exact": .., "fast": ..}}``."""
    cases = {"ComSip": (CTRL, random_x0s(n_rows)), "LQR": (LQR(PARAMS), upright_x0s(n_rows))}
    out = {}
    for name, (ctrl, x0s) in cases.items():
        small = x0s[:8]
        for kernel, fn in _kernel_runs(ctrl, x0s, t_final).items():
            for prec in ("exact", "fast"):  # compile or load from the cache, untimed
                _kernel_runs(ctrl, small, 0.01)[kernel](prec)
            best = {"exact": 0.0, "fast": 0.0}
            for _ in range(reps):
                for prec in ("exact", "fast"):
                    t0 = time.perf_counter()
                    steps = fn(prec)
                    best[prec] = max(best[prec], steps / (time.perf_counter() - t0))
            out[(name, kernel)] = best
    return out


def bench_basin() -> float:
    """Time a 37 x 37 map of initial angles at rest, 30 s each; returns the wall time [s]."""
    th_p = np.radians(np.linspace(-60.0, 60.0, 37))
    th_a = np.radians(np.linspace(-120.0, 120.0, 37))
    gp, ga = np.meshgrid(th_p, th_a, indexing="ij")
    x0s = np.column_stack([gp.ravel(), ga.ravel(), np.zeros(gp.size), np.zeros(gp.size)])
    t_final = 30.0
    n = int(round(t_final / DT))
    t0 = time.perf_counter()
    res = simulate_many(PARAMS, CTRL, x0s, t_final, DT)
    el = time.perf_counter() - t0
    done = steps_done(res, n)
    print(
        f"  37x37 basin (θp ±60°, θa ±120°, at rest), 30 s at 1 ms, {res.info['workers']} workers:"
    )
    print(
        f"    {x0s.shape[0]} rows x {n} steps = {x0s.shape[0] * n / 1e6:.1f} M steps requested,"
        f" {done / 1e6:.1f} M integrated ({int(res.diverged.sum())} rows diverged early)"
    )
    print(
        f"    wall {el:.1f} s  ->  {done / el / 1e6:.2f} M steps/s;  converged "
        f"{int(res.converged.sum())}, helicopter {int(res.helicopter.sum())}"
    )
    return el


def first_call(reps: int = 3) -> None:
    code = textwrap.dedent(
        """
        import time
        t0 = time.perf_counter()
        import numpy as np
        from acrobot import AcrobotParams, ComSip
        from acrobot.batch import simulate_many
        t1 = time.perf_counter()
        p = AcrobotParams.paper()
        r = simulate_many(p, ComSip(p), np.zeros((4, 4)), 0.1)
        t2 = time.perf_counter()
        print(t1 - t0, t2 - t1)
        """
    )
    walls, imports, firsts = [], [], []
    for _ in range(reps):
        t0 = time.perf_counter()
        out = subprocess.run(
            [sys.executable, "-c", code], capture_output=True, text=True, check=True
        )
        walls.append(time.perf_counter() - t0)
        a, b = (float(v) for v in out.stdout.split())
        imports.append(a)
        firsts.append(b)
    print(
        f"  fresh process, warm cache (median of {reps}): process start -> first batch result "
        f"{statistics.median(walls):.2f} s wall (target < 2 s)"
    )
    print(
        f"    of which: imports {statistics.median(imports):.2f} s, first simulate_many call "
        f"(cache load + run) {statistics.median(firsts):.2f} s; the rest is interpreter "
        f"start-up and exit"
    )


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    mode = ap.add_mutually_exclusive_group()
    mode.add_argument("--quick", action="store_true", help="short runs (about 30 s)")
    mode.add_argument("--full", action="store_true", help="also the 41 M-step basin map")
    args = ap.parse_args(argv)
    if args.quick:
        t_batch = {1: 5.0, 1000: 1.0, 10000: 0.2}
        t_base = 1.0
    else:
        t_batch = {1: 10.0, 1000: 5.0, 10000: 2.0}
        t_base = 3.0
    cores = numba.config.NUMBA_NUM_THREADS
    print(
        f"acrobot batch benchmark: ComSip on the paper's Acrobot, RK4 + ZOH, dt = {DT * 1e3:g} ms"
    )
    print(f"  numba {numba.__version__}, {cores} threads available; before: {load()}")

    simulate_many(PARAMS, CTRL, random_x0s(2), 0.01)  # compile or load from cache
    simulate(PARAMS, CTRL, X0, 0.01, DT, engine="compiled")

    print("\nsimulate_many  [M trajectory-steps/s]")
    table: dict[tuple[int, int], float] = {}
    cols = (("N", 6), ("t_final", 8), ("1 worker", 10), ("2 workers", 10), ("2 vs 1", 7))
    print("  " + " ".join(f"{c:>{w}}" for c, w in cols) + f" {'diverged':>9}")
    for n_rows, t_final in t_batch.items():
        row = []
        for w in (1, 2):
            if w > cores:
                row.append(float("nan"))
                continue
            sps, div = bench_batch(n_rows, t_final, w)
            table[(n_rows, w)] = sps
            row.append(sps)
        print(
            f"  {n_rows:>6} {t_final:>7g}s {row[0] / 1e6:>10.2f} {row[1] / 1e6:>10.2f} "
            f"{row[1] / row[0]:>6.2f}x {div:>9}"
        )
    single = bench_compiled_single(t_batch[1])
    print(
        f"  simulate(engine='compiled'), one {t_batch[1]:g} s trajectory with its Trajectory:"
        f" {single / 1e6:.2f} M steps/s"
    )

    print(f"\nbaselines on the same closed loop, one trajectory of {t_base:g} s  [steps/s]")
    base = {}
    base[PY_NAME] = bench_python(t_base)
    sps, nfev = bench_solve_ivp(t_base)
    base["solve_ivp RK45 default tol (t_final/dt equivalents)"] = sps
    mj = bench_mujoco(t_base)
    if mj is not None:
        base["MuJoCo mj_step RK4 + Python ComSip each step"] = mj[0]
    for name, v in base.items():
        print(f"  {name:<55} {v:>12,.0f}")
    print(f"  (solve_ivp made {nfev} right-hand-side calls for {t_base / DT:.0f} step-equivalents)")
    if mj is not None:
        print(
            f"  (MuJoCo vs simulate after {t_base:g} s: max |Δx| = {mj[1]:.1e}: same closed loop)"
        )

    big = max(t_batch)
    head = table[(big, min(2, cores))]
    mj_name = "MuJoCo mj_step RK4 + Python ComSip each step"
    print(
        f"\nratios: simulate_many / baseline  (N = {big}, {min(2, cores)} workers: "
        f"{head / 1e6:.2f} M steps/s;  N = 1: {table[(1, 1)] / 1e6:.2f} M steps/s)"
    )
    print(f"  {'':<55} {'N=' + str(big):>10} {'N=1':>8}")
    for name, v in base.items():
        print(f"  / {name:<53} {head / v:>9,.0f}x {table[(1, 1)] / v:>7,.0f}x")
    scaling = table[(big, 2)] / table[(big, 1)] if (big, 2) in table else float("nan")
    print(f"  scaling 1 -> 2 workers at N = {big}: {scaling:.2f}x")

    n_fast, t_fast = (2000, 1.0) if args.quick else (4000, 2.0)
    print(f"\nprecision='fast' against 'exact'  (N = {n_fast}, t_final = {t_fast:g} s, "
          f"{cores} workers, best of 3 interleaved)  [M trajectory-steps/s]")  # fmt: skip
    print(f"  {'controller':<8} {'kernel':<28} {'exact':>8} {'fast':>8} {'fast/exact':>11}")
    ratios = {}
    for (name, kernel), r in bench_precision(n_fast, t_fast).items():
        ratios[(name, kernel)] = r["fast"] / r["exact"]
        print(f"  {name:<8} {kernel:<28} {r['exact'] / 1e6:>8.2f} {r['fast'] / 1e6:>8.2f} "
              f"{ratios[(name, kernel)]:>10.2f}x")  # fmt: skip

    basin = None
    if args.full:
        print("\nbasin-size run")
        basin = bench_basin()

    print("\ntargets")
    print(f"  >= 1.5 M steps/s on 2 cores        {head / 1e6:6.2f} M steps/s")
    if mj_name in base:
        print(f"  > 10x MuJoCo + Python controller   {head / base[mj_name]:6.0f}x")
    print(f"  >= 1.8x scaling 1 -> 2 workers     {scaling:6.2f}x")
    for name in ("ComSip", "LQR"):
        print(f"  >= 3x fast/exact, {name:<6} (batch)   {ratios[(name, 'simulate_many')]:6.2f}x")
    if basin is not None:
        print(f"  41 M steps under a minute          {basin:6.1f} s")

    print("\nfirst-call cost")
    first_call()
    print(f"\nafter: {load()}")


if __name__ == "__main__":
    main()
