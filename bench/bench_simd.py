"""The SIMD batch kernel (``precision="fast"``) against the exact scalar kernel, in one run.

Usage::

    python bench/bench_simd.py [--rows 4000] [--t-final 2] [--torus N]

For ComSip (paper plant, printed gains, literal variant) and LQR (paper plant, default
weights), ``simulate_many`` from ``--rows`` random states (θp in ±15°, θa in ±40° at rest for
ComSip; within ±0.3°, ±0.5°/s for LQR, inside its small basin) with 1 and 2 workers, exact
and fast, best of a few repetitions each, interleaved so that both see the same load. The
unit is the trajectory-step (one ``dt = 1 ms`` of one row, only the steps actually
integrated).

Also printed:

- the vector width the compiler achieved: a census of the packed (``zmm`` 512-bit, ``ymm``
  256-bit) and scalar floating-point instructions in the assembly of
  :func:`acrobot.batch.simd.block_kernel`;
- the fraction of a step spent in trigonometry, before (libm, one call at a time, as the
  exact kernel does: 43 calls per ComSip step, 32 per LQR step) and after (the vectorised
  polynomial: 8 ``sincos`` per step, plus one ``atan2`` for ComSip and the wraps), estimated
  as calls per step times the measured cost of one call (over arguments of the size the
  state reaches, in a loop the compiler vectorises for the polynomial and not for libm)
  divided by the measured cost of one step;
- with ``--torus N``, outcome agreement on the ``N x N`` torus of initial angles at rest
  (30 s, the basin map's default): rows whose (converged, helicopter, diverged) differ, and
  the basin fractions of both;
- with ``--torus N --stop [--design FILE]``, early stopping on that torus for
  ComSip-then-LQR (printed gains, switching at cost 50, or the design file's controller,
  plant and torque limit) with its LQR's cost-to-go certificate (:func:`certificate`):
  rows stopped, trajectory-steps saved, wall time with and without, whether the outcomes
  and settle times are identical to the full run, and agreement with the exact kernel.

Figures depend on the machine's load (printed before and after).
"""

from __future__ import annotations

import argparse
import math
import os
import time

import numba
import numpy as np
from numba import njit

from acrobot import LQR, AcrobotParams, ComSip
from acrobot.batch import simd, simulate_many
from acrobot.batch._fastmath import FASTMATH, atan2, sincos, wrap

PARAMS = AcrobotParams.paper()
DT = 1e-3  # [s]
CALLS_EXACT = {"comsip": 43, "lqr": 32}  # libm sin/cos/atan2 per step (see module docstring)


def load() -> str:
    a, b, c = os.getloadavg()
    return f"load average {a:.2f} {b:.2f} {c:.2f}"


def x0s(name: str, rows: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    x = np.zeros((rows, 4))
    if name == "lqr":
        x[:, :2] = np.radians(rng.uniform(-0.3, 0.3, (rows, 2)))
        x[:, 2:] = np.radians(rng.uniform(-0.5, 0.5, (rows, 2)))
    else:
        x[:, 0] = np.radians(rng.uniform(-15.0, 15.0, rows))
        x[:, 1] = np.radians(rng.uniform(-40.0, 40.0, rows))
    return x


def steps_done(res, n: int) -> int:
    k = np.where(res.diverged, np.round(res.t_diverged / res.dt), n)
    return int(k.sum())


def speed(name, ctrl, rows, t_final, workers, reps=3) -> dict[str, float]:
    """Best trajectory-steps/s of both precisions, runs interleaved."""
    x = x0s(name, rows)
    n = int(round(t_final / DT))
    best = {"exact": math.inf, "fast": math.inf}
    steps = {}
    for _ in range(reps):
        for prec in ("exact", "fast"):
            t0 = time.perf_counter()
            res = simulate_many(PARAMS, ctrl, x, t_final, DT, workers=workers, precision=prec)
            best[prec] = min(best[prec], time.perf_counter() - t0)
            steps[prec] = steps_done(res, n)
    return {p: steps[p] / best[p] for p in best}


# --------------------------------------------------------------- trigonometry share
@njit(cache=False, fastmath=set(FASTMATH), error_model="numpy")
def _libm_loop(x, out):
    acc = 0.0
    for i in range(x.size):
        acc += math.sin(x[i]) + math.cos(x[i])
    out[0] = acc


@njit(cache=False, fastmath=set(FASTMATH), error_model="numpy")
def _libm_atan2_loop(x, out):
    acc = 0.0
    for i in range(x.size):
        acc += math.atan2(x[i], 1.0 + 0.5 * x[i])
    out[0] = acc


@njit(cache=False, fastmath=set(FASTMATH), error_model="numpy")
def _poly_loop(x, out):
    for i in range(x.size):
        s, c = sincos(x[i])
        out[i] = s + c


@njit(cache=False, fastmath=set(FASTMATH), error_model="numpy")
def _poly_atan2_wrap_loop(x, out):
    for i in range(x.size):
        out[i] = atan2(x[i], 1.0 + 0.5 * x[i]) + wrap(x[i])


def per_call(fn, x, per_elem_calls) -> float:
    """Seconds per call of ``fn``'s trigonometry over ``x`` (best of 5, one thread)."""
    out = np.empty(x.size)
    fn(x, out)
    best = math.inf
    for _ in range(5):
        t0 = time.perf_counter()
        fn(x, out)
        best = min(best, time.perf_counter() - t0)
    return best / (x.size * per_elem_calls)


def trig_share(rates1: dict[str, dict[str, float]], rows: int) -> None:
    """Calls per step x cost per call / cost per step, with the arguments the runs see (the
    angles of the benchmark's own trajectories: glibc's cost depends on the argument)."""
    for name, ctrl in (("comsip", ComSip(PARAMS)), ("lqr", LQR(PARAMS))):
        rec = simulate_many(PARAMS, ctrl, x0s(name, min(rows, 500)), 1.0, DT, record_every=10)
        q = rec.x.reshape(-1, 4)
        q = q[np.all(np.isfinite(q), axis=1)]
        x = np.concatenate([q[:, 0], q[:, 1], q[:, 0] + q[:, 1]])
        libm = per_call(_libm_loop, x, 2)
        libm_atan2 = per_call(_libm_atan2_loop, x, 1)
        poly = per_call(_poly_loop, x, 1)  # one sincos = one "call"
        poly_aw = per_call(_poly_atan2_wrap_loop, x, 1)  # one atan2 + one wrap
        exact_step = 1.0 / rates1[name]["exact"]
        fast_step = 1.0 / rates1[name]["fast"]
        if name == "comsip":
            before = (CALLS_EXACT[name] - 1) * libm + libm_atan2
            after = 8 * poly + poly_aw  # 8 sincos, 1 atan2, (2 wraps of the box ~ 1 more)
        else:
            before = CALLS_EXACT[name] * libm
            after = 8 * poly + 2 * poly_aw  # 8 sincos, 4 wraps (box and K x̃), no atan2
        print(
            f"  {name}: per call (1 thread, its own trajectories' angles) libm sin or cos "
            f"{libm * 1e9:.1f} ns, atan2 {libm_atan2 * 1e9:.1f} ns; vectorised sincos "
            f"{poly * 1e9:.2f} ns, atan2 + wrap {poly_aw * 1e9:.2f} ns per lane"
        )
        print(
            f"  {name}: trigonometry ~{100 * before / exact_step:.0f} % of an exact step "
            f"({exact_step * 1e9:.0f} ns), ~{100 * after / fast_step:.0f} % of a fast step "
            f"({fast_step * 1e9:.0f} ns per row)"
        )


# ------------------------------------------------------------------------ outcomes
def torus(n: int) -> None:
    ang = np.radians(np.linspace(-180.0, 180.0, n, endpoint=False))
    tp, ta = np.meshgrid(ang, ang, indexing="ij")
    x = np.column_stack([tp.ravel(), ta.ravel(), np.zeros(n * n), np.zeros(n * n)])
    for name, ctrl in (("comsip", ComSip(PARAMS)), ("lqr", LQR(PARAMS))):
        r = {}
        el = {}
        for prec in ("exact", "fast"):
            t0 = time.perf_counter()
            r[prec] = simulate_many(PARAMS, ctrl, x, 30.0, DT, precision=prec)
            el[prec] = time.perf_counter() - t0
        e, f = r["exact"], r["fast"]
        flags = ("converged", "helicopter", "diverged")
        same = np.all([getattr(e, k) == getattr(f, k) for k in flags], axis=0)
        print(
            f"  {name} {n}x{n} (30 s): outcomes agree on {same.mean():.2%} of rows "
            f"({(~same).sum()} differ); basin exact {e.converged.mean():.2%}, fast "
            f"{f.converged.mean():.2%}; helicopter {e.helicopter.mean():.2%} / "
            f"{f.helicopter.mean():.2%}; diverged {e.diverged.mean():.2%} / "
            f"{f.diverged.mean():.2%}; time exact {el['exact']:.1f} s, fast {el['fast']:.1f} s"
        )
        both = e.converged & f.converged
        if both.any():
            d = np.abs(e.settle_time[both] - f.settle_time[both])
            print(f"    settle times of rows converged in both: max |difference| {d.max():.3g} s")
        for i in np.flatnonzero(~same)[:10]:
            print(
                f"    differs: θ0 = ({math.degrees(x[i, 0]):.1f}°, {math.degrees(x[i, 1]):.1f}°)"
                f" exact {[bool(getattr(e, k)[i]) for k in flags]}"
                f" fast {[bool(getattr(f, k)[i]) for k in flags]}"
            )


def certificate(params, lqr, torque_limit):
    """A stop certificate for ``lqr``: the level of
    :func:`acrobot.analysis.roa.estimate_lqr_roa` where that exists, else the convergence
    box's level ``ρ_box`` (the stop level is ``min(ρ, ρ_box)`` anyway, so any certified
    ``ρ ≥ ρ_box`` stops the same rows), checked on 2000 states of its boundary (``V`` does
    not increase along 3 s of the closed loop) in place of a verified estimate."""
    from acrobot import ConvergenceCriterion
    from acrobot.batch import StopCertificate

    crit = ConvergenceCriterion()
    b = np.array([crit.angle_tol, crit.angle_tol, crit.rate_tol, crit.rate_tol])
    rho_box = float(np.min(b**2 / np.diag(np.linalg.inv(lqr.S))))
    try:
        from acrobot.analysis.roa import estimate_lqr_roa
    except ImportError:
        estimate_lqr_roa = None
    if estimate_lqr_roa is not None:
        est = estimate_lqr_roa(params, lqr, torque_limit)
        rho = float(getattr(est, "rho", est))
        how = "estimate_lqr_roa"
    else:
        u = np.random.default_rng(0).standard_normal((2000, 4))
        u /= np.linalg.norm(u, axis=1)[:, None]
        x = np.linalg.solve(np.linalg.cholesky(lqr.S).T, u.T).T * math.sqrt(rho_box)
        r = simulate_many(params, lqr, x, 3.0, DT, record_every=1, torque_limit=torque_limit,
                          precision="fast")  # fmt: skip
        v = np.einsum("nki,ij,nkj->nk", r.x, lqr.S, r.x)
        assert np.all(np.diff(v, axis=1) <= 1e-12 * rho_box) and r.converged.all()
        rho, how = rho_box, "ρ_box, sampled check"
    return StopCertificate(params, lqr, lqr.S, rho, torque_limit), f"{how}: ρ = {rho:.3g}"


def early_stop(n: int, design: str | None = None) -> None:
    """Early stopping on the n x n torus (30 s) for ComSip-then-LQR: the printed gains
    switching at cost 50, or the design file ``design`` (its plant and torque limit)."""
    from acrobot.controllers import ComSipThenLQR

    ang = np.radians(np.linspace(-180.0, 180.0, n, endpoint=False))
    tp, ta = np.meshgrid(ang, ang, indexing="ij")
    x = np.column_stack([tp.ravel(), ta.ravel(), np.zeros(n * n), np.zeros(n * n)])
    if design is None:
        params, ctrl, lim, name = PARAMS, ComSipThenLQR.from_params(PARAMS), None, "default"
    else:
        from acrobot.design import load as load_design

        d = load_design(design)
        params, ctrl, lim, name = d.params, d.controller, d.torque_limit, os.path.basename(design)
    inner = getattr(ctrl, "inner", ctrl)  # a design's controller may come Saturated
    lim_c = min(lim or math.inf, getattr(ctrl, "torque_limit", math.inf))
    cert, how = certificate(params, inner.lqr, None if math.isinf(lim_c) else lim_c)
    t0 = time.perf_counter()
    full = simulate_many(params, ctrl, x, 30.0, DT, torque_limit=lim, precision="fast")
    t1 = time.perf_counter()
    st = simulate_many(params, ctrl, x, 30.0, DT, torque_limit=lim, precision="fast", stop=cert)
    t2 = time.perf_counter()
    exact = simulate_many(params, ctrl, x, 30.0, DT, torque_limit=lim)
    t3 = time.perf_counter()
    ts = st.info["t_stopped"]
    n_steps = int(round(30.0 / DT))
    k_full = steps_done(full, n_steps)
    k_st = int(np.where(np.isfinite(ts), np.round(np.nan_to_num(ts) / DT), 0).sum())
    k_st += steps_done(st, n_steps) - int(np.isfinite(ts).sum()) * n_steps
    keys = ("converged", "helicopter", "diverged", "settle_time")
    same = all(np.array_equal(getattr(full, k), getattr(st, k), equal_nan=True) for k in keys)
    same_exact = sum(
        np.array_equal(getattr(exact, k)[i], getattr(st, k)[i], equal_nan=True)
        for i in range(len(ts))
        for k in keys[:3]
    ) / (3 * len(ts))
    print(
        f"  early stop, ComSip then LQR ({name}, limit {lim}) {n}x{n} (30 s), certificate "
        f"{how}: {np.isfinite(ts).mean():.1%} of rows stopped, {1 - k_st / k_full:.1%} of "
        f"trajectory-steps saved ({k_full - k_st} of {k_full}); wall {t1 - t0:.1f} s full, "
        f"{t2 - t1:.1f} s with stopping, {t3 - t2:.1f} s exact; outcomes and settle times "
        f"identical to the full fast run: {same}; flags equal to the exact kernel's: "
        f"{same_exact:.2%}; basin {full.converged.mean():.2%} (exact "
        f"{exact.converged.mean():.2%})"
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--rows", type=int, default=4000)
    ap.add_argument("--t-final", type=float, default=2.0)
    ap.add_argument("--torus", type=int, default=0, help="also compare outcomes on N x N")
    ap.add_argument("--stop", action="store_true", help="with --torus: early stopping")
    ap.add_argument("--skip-speed", action="store_true", help="only the --torus parts")
    ap.add_argument("--design", help="with --stop: a comsip_then_lqr design file to stop on")
    a = ap.parse_args()
    print(f"numba {numba.__version__}, {numba.config.NUMBA_NUM_THREADS} threads; {load()}")
    census = simd.asm_census(simd.block_asm())
    width = 512 if census["packed_zmm"] else 256 if census["packed_ymm"] else 64
    print(
        f"block_kernel assembly: {census['packed_zmm']} packed zmm, {census['packed_ymm']} "
        f"packed ymm, {census['scalar']} scalar (v*sd) instructions; packed FMAs "
        f"{census['fma_zmm']} zmm + {census['fma_ymm']} ymm; vector width {width} bit = "
        f"{width // 64} doubles, {simd.LANES} lanes per block"
    )
    ctrls = {"comsip": ComSip(PARAMS), "lqr": LQR(PARAMS)}
    simulate_many(PARAMS, ctrls["lqr"], x0s("lqr", 8), 0.01, precision="fast")  # compile
    rates = {}
    for w in () if a.skip_speed else (1, 2):
        if w > numba.config.NUMBA_NUM_THREADS:
            continue
        for name, ctrl in ctrls.items():
            r = speed(name, ctrl, a.rows, a.t_final, w)
            rates[(name, w)] = r
            print(
                f"{name:7s} {w} worker(s), {a.rows} rows x {a.t_final:g} s: exact "
                f"{r['exact'] / 1e6:6.2f} M steps/s, fast {r['fast'] / 1e6:6.2f} M steps/s, "
                f"ratio {r['fast'] / r['exact']:.1f}x"
            )
    if rates:
        trig_share({name: rates[(name, 1)] for name in ctrls}, a.rows)
    if a.torus and not a.stop:
        torus(a.torus)
    if a.torus and a.stop:
        early_stop(a.torus, a.design)
    print(load())


if __name__ == "__main__":
    main()
