"""Every kernel path's outputs on small inputs, saved to an .npz, to compare two trees bit for bit.

Usage::

    python bench/engine_outputs.py save OUT.npz [--only exact|fast]
    python bench/engine_outputs.py compare A.npz B.npz

``save`` runs, for every controller kind (each built-in kind, ComSip in both variants, a
:class:`~acrobot.controllers.Saturated`, a user's :class:`~acrobot.controllers.Compiled`, a
stateful one at a control period of 2 steps, ComSip :class:`~acrobot.controllers.Sampled` at
3 steps, a small :class:`~acrobot.controllers.MPC` and the passive plant): ``simulate``
(Python and compiled engines), ``simulate_many`` (exact and fast, with recording, pushes, a
torque limit, the early stop), ``run_perturbed`` (exact and fast, the ideal loop and each
perturbation category alone and all together), ``run_metrics`` (exact and fast), long runs
that the engine splits in time, and the RealAIGym episode kernel
(with resets). ``compare`` checks every array of ``A`` against ``B`` with ``np.array_equal``
(NaN-aware) and prints the ones that differ (exit 1 if any). Not a test: a tool for a refactor
of the engine, run on the old tree and on the new one (``PYTHONPATH`` decides which package is
measured).
"""

from __future__ import annotations

import argparse
import math
import sys

import numba
import numpy as np


@numba.njit(cache=True)
def user_lqr(data, t, thp, tha, dthp, dtha):  # a user's controller (Compiled)
    wp = np.pi - (np.pi - thp) % (2.0 * np.pi)
    wa = np.pi - (np.pi - tha) % (2.0 * np.pi)
    return -(data[0] * wp + data[1] * wa + data[2] * dthp + data[3] * dtha) + 0.01 * t


@numba.njit(cache=True)
def user_counter(data, state, t, thp, tha, dthp, dtha):  # a stateful user controller
    state[0] += 1.0  # its own count of updates
    return -(data[0] * thp + data[1] * tha + data[2] * dthp + data[3] * dtha) + 0.1 * state[0]


def controllers(params) -> dict:
    """Every controller kind, by name."""
    from acrobot.controllers import (
        LQR,
        MPC,
        Compiled,
        ComSip,
        ComSipThenLQR,
        EnergyLQR,
        NonCollocatedPFL,
        Sampled,
        Saturated,
        SpongSwingUp,
    )

    lqr = LQR(params)
    return {
        "passive": None,
        "comsip": ComSip(params),
        "comsip_consistent": ComSip(params, variant="consistent"),
        "lqr": lqr,
        "spong": SpongSwingUp(params),
        "ncpfl": NonCollocatedPFL(params),
        "switch": ComSipThenLQR.from_params(params),
        "energy": EnergyLQR(params),
        "saturated": Saturated(ComSip(params), 40.0),
        "compiled": Compiled(user_lqr, lqr.K, name="user_lqr"),
        "sampled": Sampled(ComSip(params), 3),  # a control period of 3 steps
        "counter": Compiled(user_counter, lqr.K, name="counter", state0=np.zeros(1), period=2),
        "mpc": MPC(
            params, torque_limit=60.0, horizon=20, dt_plan=0.02, cold_iterations=5, guesses=1
        ),
    }


def _put(out: dict, key: str, value) -> None:
    if isinstance(value, dict):
        for k, v in value.items():
            _put(out, f"{key}.{k}", v)
        return
    if value is None:
        return
    out[key] = np.asarray(value)


def _batch(out: dict, key: str, res) -> None:
    for name in ("x_final", "converged", "settle_time", "max_abs_torque", "diverged",
                 "t_diverged", "helicopter", "theta_a_range", "x", "u"):  # fmt: skip
        _put(out, f"{key}.{name}", getattr(res, name))
    # the recorded times: ``t`` (``t_rec`` before the rename), so that the trees compare
    _put(out, f"{key}.t", res.t if hasattr(res, "t") else res.t_rec)
    if "t_stopped" in res.info:
        _put(out, f"{key}.t_stopped", res.info["t_stopped"])


def save(path: str, only: str | None) -> None:
    from acrobot import AcrobotParams, simulate
    from acrobot.batch import StopCertificate, controller_spec, simulate_many
    from acrobot.batch.metrics import run_metrics
    from acrobot.batch.perturbed import run_perturbed
    from acrobot.batch.realaigym import gp_episodes
    from acrobot.simulate import SimulationError

    params = AcrobotParams.paper()
    ctrls = controllers(params)
    rng = np.random.default_rng(1)
    rows = 19  # not a multiple of the lanes
    x0s = np.zeros((rows, 4))
    x0s[:, 0] = rng.uniform(-0.5, 0.5, rows)
    x0s[:, 1] = rng.uniform(-1.0, 1.0, rows)
    x0s[:, 2] = rng.uniform(-0.5, 0.5, rows)
    x0s[-1] = [-math.pi, 0.1, 0.0, 0.0]  # near hanging (the swing-ups' case)
    dt = 1e-3
    t_final = 0.4
    n = int(round(t_final / dt))
    precs = ("exact", "fast") if only is None else (only,)
    out: dict[str, np.ndarray] = {}
    p_rows = params.plant_array()[None, :]
    lqr = ctrls["lqr"]
    cert = StopCertificate(params, lqr, lqr.S, 2.0, None)
    pushes = [None if i % 3 else (5.0, -2.0, 0.05, 0.12) for i in range(rows)]
    m = n + 1
    noise_v = rng.normal(0.0, 0.05, (2, m, 2))
    noise_t = rng.normal(0.0, 0.5, (2, m))
    pulses = np.array([[[0.1, 0.02, 3.0, 0.0], [0.2, 0.03, -2.0, 1.0]],
                       [[0.15, 0.02, 4.0, 2.0], [0.25, 0.01, -3.0, 3.0]]])  # fmt: skip
    idx2 = np.arange(rows) % 2
    cats = {
        "ideal": {},
        "delay": {"delays": (np.arange(rows) % 4).astype(np.int64)},
        "lag": {"lags": np.where(idx2 == 0, 0.3, 1.0)},
        "vnoise": {"vnoise": noise_v, "v_idx": idx2},
        "tnoise": {"tnoise": noise_t, "t_idx": idx2},
        "pulses": {"pulses": pulses, "q_idx": idx2},
        "plant": {
            "p_rows": np.stack(
                [params.plant_array(), params.replace(ma=1.1 * params.ma).plant_array()]
            ),
            "p_idx": idx2,
        },  # fmt: skip
    }
    cats["all"] = {k: v for c in cats.values() for k, v in c.items()}
    x0 = np.array([0.2, -0.6, 0.1, 0.0])
    for name, ctrl in ctrls.items():
        for eng in ("python", "compiled"):
            try:
                tr = simulate(params, ctrl, x0, t_final, dt, push=(3.0, 1.0, 0.1, 0.2),
                              engine=eng, torque_limit=30.0)  # fmt: skip
                _put(out, f"simulate.{eng}.{name}", {"x": tr.x, "u": tr.u})
            except SimulationError as e:
                _put(out, f"simulate.{eng}.{name}", {"t_fail": e.t, "x_fail": e.x})
        spec = controller_spec(ctrl)
        for prec in precs:
            k = f"many.{prec}.{name}"
            _batch(out, k + ".plain", simulate_many(params, ctrl, x0s, t_final, dt,
                                                    precision=prec))  # fmt: skip
            _batch(out, k + ".rec_push_lim", simulate_many(
                params, ctrl, x0s, t_final, dt, record_every=7, push=pushes, torque_limit=25.0,
                precision=prec))  # fmt: skip
            _batch(out, k + ".long", simulate_many(params, ctrl, x0s[:2], 2.0, 0.002,
                                                   record_every=5, precision=prec))  # fmt: skip
            if prec == "fast":
                _batch(out, k + ".stop", simulate_many(params, ctrl, x0s, t_final, dt,
                                                       precision=prec, stop=cert))  # fmt: skip
            _put(out, f"metrics.{prec}.{name}", run_metrics(
                p_rows, np.zeros(rows, dtype=np.int64), [spec], np.zeros(rows, dtype=np.int64),
                x0s, n, dt, 1e5, 0.1, 0.5, torque_limit=30.0, precision=prec))  # fmt: skip
            for cat, kw in cats.items():
                kw = dict(kw)
                pr = kw.pop("p_rows", p_rows)
                rec = 9 if prec == "exact" else 0
                res = run_perturbed(pr, [spec], x0s, n, dt, ang_tol=0.1, rate_tol=0.5,
                                    torque_limit=30.0, record_every=rec, precision=prec,
                                    **kw)  # fmt: skip
                _put(out, f"perturbed.{prec}.{name}.{cat}", res)
        if True:  # the episodes run on the exact kernel only
            try:
                from acrobot.analysis.realaigym import GlobalPolicyConfig, draw_resets
            except ImportError:  # before the subpackage
                from acrobot.analysis.realaigym_protocols import GlobalPolicyConfig, draw_resets

            cfg = GlobalPolicyConfig(n_disturbances=3, t_final=3.0)
            goals, times = draw_resets(cfg, 0, 3)
            thr = cfg.height * (params.lp + params.la)
            lim = getattr(cfg, "torque_limit", getattr(cfg, "tau_limit", None))  # renamed
            r = gp_episodes(params.plant_array(), spec, lim, goals, times,
                            cfg.t_final, cfg.dt, (cfg.kp, cfg.ki, cfg.kd, cfg.dt_pid),
                            cfg.reset_length, thr, 1e5, 200)  # fmt: skip
            for j, a in enumerate(r):
                _put(out, f"episodes.{name}.{j}", a)
    np.savez_compressed(path, **out)
    print(f"{len(out)} arrays -> {path} (numba {numba.__version__})")


def compare(a_path: str, b_path: str) -> int:
    a = np.load(a_path)
    b = np.load(b_path)
    bad = []
    for k in sorted(set(a.files) | set(b.files)):
        if k not in a.files or k not in b.files:
            bad.append(f"{k}: only in {'A' if k in a.files else 'B'}")
            continue
        x, y = a[k], b[k]
        eq = x.shape == y.shape and (np.array_equal(x, y, equal_nan=x.dtype.kind in "fc"))
        if not eq:
            diff = ""
            if x.shape == y.shape and x.dtype.kind == "f":
                diff = f", max |diff| {np.nanmax(np.abs(x - y)):.3g}"
            bad.append(f"{k}: differs (shape {x.shape} vs {y.shape}{diff})")
    n = len(set(a.files) | set(b.files))
    print(f"{n} arrays, {n - len(bad)} identical, {len(bad)} differ")
    for line in bad:
        print("  " + line)
    return 1 if bad else 0


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    s = sub.add_parser("save")
    s.add_argument("out")
    s.add_argument("--only", choices=("exact", "fast"))
    c = sub.add_parser("compare")
    c.add_argument("a")
    c.add_argument("b")
    args = ap.parse_args(argv)
    if args.cmd == "save":
        save(args.out, args.only)
        return 0
    return compare(args.a, args.b)


if __name__ == "__main__":
    sys.exit(main())
