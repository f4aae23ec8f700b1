"""A user-written numba controller (:class:`acrobot.controllers.Compiled`) in every engine.

The laws are written here, in the tests, as a user would: the LQR law copied from
:mod:`acrobot.controllers.lqr` as an ``@numba.njit`` function of ``(data, t, θp, θa, θ̇p,
θ̇a)``, and the same law in plain Python. The compiled engines call the user's function
through its address with the same floating-point operations as the Python law, so every
comparison here is exact (``np.array_equal``), not within a tolerance.
"""

from __future__ import annotations

import json
import math
import re
import subprocess
import sys
import textwrap
from pathlib import Path

import numba
import numpy as np
import pytest

from acrobot import LQR, AcrobotParams, Saturated, kernels, simulate
from acrobot.analysis.basin import basin_map, basin_rows, basin_sweep
from acrobot.analysis.compare import compare_controllers
from acrobot.analysis.robustness import RobustnessConfig, robustness_benchmark
from acrobot.batch import simulate_many
from acrobot.controllers import (
    FAMILIES,
    Compiled,
    ControllerError,
    Parameter,
    compiled_family,
    make_controller,
    register,
)

PARAMS = AcrobotParams.spong()  # LQR balances it at dt = 1 ms from a few degrees off
K = LQR(PARAMS).K
X0 = np.array([0.1, -0.15, 0.2, -0.1])


@numba.njit(cache=True)
def lqr_law(data, t, thp, tha, dthp, dtha):
    """τa = -K x̃ (angles wrapped to (-π, π]) + data[4] t: K = data[0:4]."""
    wp = math.pi - (math.pi - thp) % (2.0 * math.pi)
    wa = math.pi - (math.pi - tha) % (2.0 * math.pi)
    return -(data[0] * wp + data[1] * wa + data[2] * dthp + data[3] * dtha) + data[4] * t


def python_law(t, x, data=(*K, 0.0)):
    """The same law in plain Python (the row-by-row path)."""
    wp = math.pi - (math.pi - x[0]) % (2.0 * math.pi)
    wa = math.pi - (math.pi - x[1]) % (2.0 * math.pi)
    return -(data[0] * wp + data[1] * wa + data[2] * x[2] + data[3] * x[3]) + data[4] * t


@numba.njit
def raises_late(data, t, thp, tha, dthp, dtha):
    if t > data[0]:
        raise ValueError("no torque after t0")
    return 0.0


@numba.njit
def nan_late(data, t, thp, tha, dthp, dtha):
    return math.nan if t > data[0] else 0.0


@numba.njit(boundscheck=True)
def reads_past_data(data, t, thp, tha, dthp, dtha):
    return data[1] if t > data[0] else 0.0


@numba.njit
def two_args(data, t):
    return 0.0


@numba.njit
def returns_pair(data, t, thp, tha, dthp, dtha):
    return (thp, tha)


def _user(extra: float = 0.0) -> Compiled:
    return Compiled(lqr_law, [*K, extra], name="my_lqr")


def _x0s(rows: int = 6) -> np.ndarray:
    rng = np.random.default_rng(3)
    return X0 + rng.uniform(-0.05, 0.05, (rows, 4))


# ------------------------------------------------------------------ equality
@pytest.mark.parametrize("extra", [0.0, 0.3])
def test_simulate_equals_python_law_bit_for_bit(extra):
    """RK4 + ZOH: the compiled engine, the Python path of the same Compiled and the plain
    Python law give the same bits; with ``extra`` the law reads ``t`` too."""
    ctrl = _user(extra)
    ref = simulate(PARAMS, lambda t, x: python_law(t, x, (*K, extra)), X0, 2.0, engine="python")
    fast = simulate(PARAMS, ctrl, X0, 2.0, engine="compiled")
    slow = simulate(PARAMS, ctrl, X0, 2.0, engine="python")
    for tr in (fast, slow):
        assert np.array_equal(tr.x, ref.x)
        assert np.array_equal(tr.u, ref.u)
    if extra == 0.0:  # the copy of LQR does balance it
        assert abs(ref.x[-1]).max() < 0.5 * abs(X0).max()


def test_simulate_many_rows_equal_builtin_lqr_and_simulate():
    """One batch mixing the user's copy, the built-in LQR kind, a saturated copy and a second
    user function: each row is what the built-in gives, or what ``simulate`` gives."""
    x0s = _x0s(6)
    user, builtin = _user(), LQR(PARAMS)
    sat = Saturated(user, 5.0)
    other = Compiled(nan_late, [1e9])  # returns 0: the passive plant
    ctrls = [user, builtin, sat, other, user, builtin]
    res = simulate_many(PARAMS, ctrls, x0s, 1.0, record_every=10)
    assert res.info["engine"] == "compiled"
    assert np.array_equal(
        res.x[0], simulate_many(PARAMS, builtin, x0s[:1], 1.0, record_every=10).x[0]
    )
    for i, c in enumerate(ctrls):
        tr = simulate(PARAMS, c, x0s[i], 1.0, engine="python")
        assert np.array_equal(res.x_final[i], tr.x[-1]), i
        assert np.array_equal(res.x[i], tr.x[::10]), i
    assert res.max_abs_torque[2] == 5.0  # the limit acted
    passive = simulate(PARAMS, None, x0s[3], 1.0, engine="python")
    assert np.array_equal(res.x_final[3], passive.x[-1])
    # precision="fast": kind 7 has no SIMD lane form and runs on the exact kernel
    fast = simulate_many(PARAMS, ctrls, x0s, 1.0, precision="fast")
    for i in (0, 2, 3, 4):
        assert np.array_equal(fast.x_final[i], res.x_final[i]), i


def test_compare_and_robustness_match_builtin_lqr():
    """The metrics kernel (compare) and the perturbed-loop kernel (robustness) run the user's
    copy exactly as the built-in LQR."""
    x0s = _x0s(4)
    cmp = compare_controllers(PARAMS, {"user": _user(), "lqr": LQR(PARAMS)}, x0s, 2.0)
    for m, v in cmp.rows["user"].items():
        assert np.array_equal(v, cmp.rows["lqr"][m], equal_nan=True), m
    cfg = RobustnessConfig.quick(t_final=1.5)
    rob = robustness_benchmark(PARAMS, {"user": _user(), "lqr": LQR(PARAMS)}, cfg, seed=1)
    sel = rob.runs["controller"] == "user"
    assert sel.sum() == (~sel).sum() > 0
    for k in ("held", "diverged", "max_dev_deg", "max_abs_torque", "effort"):
        assert np.array_equal(rob.runs[k][sel], rob.runs[k][~sel], equal_nan=True), k


def test_basin_map_stores_the_function_by_name_and_matches_lqr():
    grid = dict(thp_deg=(-3.0, 3.0, 3), tha_deg=(-3.0, 3.0, 3), t_final=8.0)
    user = basin_map(PARAMS, _user(), **grid)
    ref = basin_map(PARAMS, LQR(PARAMS), **grid)
    assert user["converged"].values.any()
    for v in ("converged", "settle_time", "x_final", "max_abs_torque"):
        assert np.array_equal(user[v].values, ref[v].values, equal_nan=True), v
    cfg = basin_sweep(PARAMS, _user(), **grid).config
    spec = cfg["controller"]["kernel_spec"]
    assert spec["function"] == f"{__name__}:lqr_law"
    assert spec["data"] == [*map(float, K), 0.0]  # no process-local address in the config
    json.dumps(cfg)
    bad = json.loads(json.dumps(cfg))
    bad["controller"]["kernel_spec"]["source_sha256"] = "0" * 64
    with pytest.raises(ControllerError, match="source of .*lqr_law differs"):
        basin_rows(bad, 0, 2)


def test_registered_family_builds_compiled_controllers():
    """The route of ``tune``: a registered family whose builder returns a Compiled."""
    fam = compiled_family(
        "user_lqr_test",
        lqr_law,
        [
            Parameter(f"k{i}", float(K[i]), -500.0, 0.0, "linear", "N m", f"K[{i}]")
            for i in range(4)
        ],
        to_data=lambda plant, k0, k1, k2, k3: [k0, k1, k2, k3, 0.0],
    )
    register(fam)
    try:
        ctrl = make_controller("user_lqr_test", PARAMS, values=[*K])
        assert isinstance(ctrl, Compiled)
        a = simulate_many(PARAMS, ctrl, _x0s(3), 1.0)
        b = simulate_many(PARAMS, LQR(PARAMS), _x0s(3), 1.0)
        assert np.array_equal(a.x_final, b.x_final)
    finally:
        del FAMILIES["user_lqr_test"]


# ------------------------------------------------------------------ errors
@pytest.mark.parametrize(
    "fn, data, match",
    [
        (python_law, [], "must be compiled with @numba.njit"),
        (two_args, [], "does not compile for .*6 argument types given, but function takes 2"),
        (returns_pair, [], "does not compile for .*No conversion from UniTuple"),
        (lqr_law, [1.0, math.nan], "finite 1-D vector"),
        (lqr_law, [[1.0, 2.0]], "finite 1-D vector"),
    ],
)
def test_bad_controllers_are_refused_at_construction(fn, data, match):
    with pytest.raises(ControllerError, match=match) as e:
        Compiled(fn, data, name="mine")
    assert str(e.value).startswith("controller 'mine'")
    assert "\n" not in str(e.value)


@pytest.mark.parametrize(
    "fn, what",
    [
        (raises_late, "raised ValueError: no torque after t0"),
        (nan_late, r"returned a non-finite torque \(nan\)"),
        (reads_past_data, "raised IndexError: index is out of bounds"),
    ],
)
def test_failure_inside_the_kernel_is_one_error_naming_the_controller(fn, what):
    ctrl = Compiled(fn, [0.25], name="late")
    msg = rf"^controller 'late' {what} at t = 0\.251 s, x = \("
    runs = [
        lambda: simulate(PARAMS, ctrl, X0, 1.0, engine="compiled"),
        lambda: simulate(PARAMS, ctrl, X0, 1.0, engine="python"),
        lambda: simulate_many(PARAMS, ctrl, _x0s(8), 1.0),
        lambda: simulate_many(PARAMS, [LQR(PARAMS), Saturated(ctrl, 1.0)], _x0s(2), 1.0),
        lambda: compare_controllers(PARAMS, {"late": ctrl}, _x0s(2), 1.0),
    ]
    for run in runs:
        with pytest.raises(ControllerError, match=msg) as e:
            run()
        assert "\n" not in str(e.value)
    # the same run before the failure is fine
    assert simulate(PARAMS, ctrl, X0, 0.25, engine="compiled").u[-1] == 0.0


def test_a_pickled_controller_runs_in_the_compiled_engine():
    """What a process pool or Dask does: the copy is rebuilt without __post_init__."""
    import pickle

    ctrl = pickle.loads(pickle.dumps(_user()))
    assert ctrl == _user()
    a = simulate_many(PARAMS, ctrl, _x0s(2), 0.5)
    b = simulate_many(PARAMS, _user(), _x0s(2), 0.5)
    assert np.array_equal(a.x_final, b.x_final)


def test_the_kernel_dispatches_kind_7_to_the_user_function():
    spec = kernels.controller_spec(_user(0.5))
    assert spec[0] == kernels.KIND_COMPILED
    for x in np.random.default_rng(0).uniform(-1, 1, (5, 4)):
        u = kernels.control_torque(spec[0], spec[1], np.zeros(0), 0.7, *x)
        assert u == python_law(0.7, x, (*K, 0.5))


# ------------------------------------------------------------------ the CLI
def _write_module(tmp_path, cache: bool = True, name: str = "usermod") -> None:
    (tmp_path / f"{name}.py").write_text(
        textwrap.dedent(
            f"""
            import math
            import numba

            @numba.njit(cache={cache})
            def lqr(data, t, thp, tha, dthp, dtha):
                wp = math.pi - (math.pi - thp) % (2.0 * math.pi)
                wa = math.pi - (math.pi - tha) % (2.0 * math.pi)
                return -(data[0] * wp + data[1] * wa + data[2] * dthp + data[3] * dtha)

            @numba.njit
            def boom(data, t, thp, tha, dthp, dtha):
                if t > 0.1:
                    raise RuntimeError("boom")
                return 0.0

            def plain(data, t, thp, tha, dthp, dtha):
                return 0.0
            """
        )
    )


def _cli(tmp_path, *args: str) -> subprocess.CompletedProcess:
    import os

    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(tmp_path), env.get("PYTHONPATH", "")])
    return subprocess.run(
        [sys.executable, "-m", "acrobot.cli", *args],
        capture_output=True, text=True, cwd=tmp_path, env=env, timeout=300,
    )  # fmt: skip


def test_cli_controller_module_function(tmp_path):
    """In a real process: the console path, the data vector, the label."""
    _write_module(tmp_path)
    data = ",".join(f"{v:.17g}" for v in K)
    ok = _cli(tmp_path, "simulate", "--preset", "spong", "--x0", "5,-5,0,0",
              "--t-final", "3", "--controller", "usermod:lqr",
              "--controller-data", data)  # fmt: skip
    assert ok.returncode == 0, ok.stderr
    assert "usermod:lqr" in ok.stdout
    bad = _cli(tmp_path, "simulate", "--t-final", "1", "--controller", "usermod:boom")
    assert bad.returncode == 2
    lines = bad.stderr.strip().splitlines()
    assert len(lines) == 1, bad.stderr
    assert re.fullmatch(
        r"acrobot( simulate)?: error: controller 'usermod:boom' raised RuntimeError: boom "
        r"at t = 0\.101 s, x = \([^)]+\)",
        lines[0],
    )


@pytest.mark.parametrize(
    "extra, msg",
    [
        (["--controller", "usermod_cli:plain"], "must be compiled with @numba.njit"),
        (["--controller", "nosuchmod:f"], "cannot import 'nosuchmod'"),
        (["--controller", "usermod_cli:nope"], "usermod_cli has no 'nope'"),
        (["--controller", "usermod_cli:lqr", "--controller-data", "1,x"], "expected numbers"),
        (["--controller", "lqr", "--controller-data", "1"], "--controller-data applies to"),
        (["--controller", "usermod_cli:lqr", "--gains", "1,2,3,4"], "apply to a controller family"),
        (["--controller", "nosuch"], "or module:function"),
    ],
)
def test_cli_bad_user_controller_is_one_line_exit_2(tmp_path, monkeypatch, capsys, extra, msg):
    from acrobot.cli import main

    _write_module(tmp_path, name="usermod_cli")
    monkeypatch.syspath_prepend(str(tmp_path))
    assert main(["simulate", "--t-final", "0.1", *extra]) == 2
    err = capsys.readouterr().err
    assert msg in err
    assert len(err.strip().splitlines()) == 1, err  # one line, no traceback


# ------------------------------------------------------------------ caching
_PROBE = """
import json, sys
import numpy as np
import usermod
from acrobot import AcrobotParams
from acrobot.batch import simulate_many
from acrobot.controllers import Compiled
from acrobot import kernels

ctrl = Compiled(usermod.lqr, [-266.0, -107.0, -115.0, -54.0])
simulate_many(AcrobotParams.spong(), ctrl, np.full((4, 4), 0.05), 0.2)
simulate_many(AcrobotParams.spong(), [ctrl, ctrl], np.full((2, 4), 0.05), 0.2)
ctrl(0.0, np.zeros(4))  # the Python path too
st = usermod.lqr.stats
print(json.dumps({
    "engine_misses": sum(kernels._batch_kernel.stats.cache_misses.values()),
    "user_misses": sum(st.cache_misses.values()),
    "user_hits": sum(st.cache_hits.values()),
    "user_overloads": len(usermod.lqr.overloads),
}))
"""


@pytest.mark.parametrize("cache", [True, False])
def test_a_second_process_compiles_the_user_function_at_most_once(tmp_path, cache):
    """The engine's kernel is never recompiled for a user function (it calls it through its
    address), and the function itself is compiled once per process (``cache=False``) or
    loaded from numba's cache next to the user's module (``cache=True``)."""
    import os

    _write_module(tmp_path, cache)
    (tmp_path / "probe.py").write_text(_PROBE)
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(tmp_path), env.get("PYTHONPATH", "")])
    runs = []
    for _ in range(2):
        r = subprocess.run([sys.executable, "probe.py"], capture_output=True, text=True,
                           cwd=tmp_path, env=env, timeout=300)  # fmt: skip
        assert r.returncode == 0, r.stderr
        runs.append(json.loads(r.stdout.strip().splitlines()[-1]))
    first, second = runs
    assert second["engine_misses"] == 0  # the kernel came from the package's cache
    for run in runs:
        assert run["user_overloads"] == 1  # one specialisation, also for the Python path
    # numba's cache of a module: beside it in __pycache__, or under NUMBA_CACHE_DIR (where
    # containers and CI often put it) in a directory named by numba from the module's
    from numba.core.caching import _CacheLocator

    user_dir = os.environ.get("NUMBA_CACHE_DIR")
    module = str(tmp_path / "usermod.py")
    where = (
        Path(user_dir, _CacheLocator.get_suitable_cache_subpath(module))
        if user_dir
        else tmp_path / "__pycache__"
    )
    if cache:
        assert first["user_misses"] == 1
        assert second["user_misses"] == 0 and second["user_hits"] == 1
        assert list(where.glob("usermod.lqr-*.nbi"))
    else:
        assert not list(where.glob("usermod.lqr-*.nbi"))
