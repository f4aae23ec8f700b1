"""The fast (SIMD) kernel gives the same bits whether compiled in the process or loaded from
numba's cache, and what it does not share with the exact kernel is the loop's own rounding.

Why compiled and cached could differ: numba optimises a parallel loop's body twice, as its
own library (the copy that runs in the process that compiled it) and again linked into the
caller's module (the copy written to the cache, run by every later process). With a
fast-math flag that leaves a choice to LLVM (``contract`` fusing ``a * b + c``, ``arcp``)
the two optimisations chose differently; without one, every LLVM transformation preserves
IEEE results (:data:`acrobot.batch._fastmath.FASTMATH`).
"""

from __future__ import annotations

import importlib
import os
import pkgutil
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
from numba.core.registry import CPUDispatcher

import acrobot
from acrobot import AcrobotParams
from acrobot.analysis.almost_global import torus_states
from acrobot.batch import simulate_many
from acrobot.batch._fastmath import FASTMATH
from acrobot.controllers import SpongSwingUp

ROOT = Path(__file__).resolve().parents[1]

#: The batches compared bit for bit: ComSip with the printed gains (the issue's case: 12² torus,
#: 5 s), LQR near upright, Spong's swing-up on the paper plant (a loop that amplifies a
#: rounding by ~1e13 per second, so any difference of one bit shows) and a design file's
#: controller at its torque limit.
_BATCHES = textwrap.dedent(
    """
    import sys
    import numpy as np
    from acrobot import LQR, AcrobotParams, ComSip, design
    from acrobot.analysis.almost_global import torus_states
    from acrobot.batch import simulate_many
    from acrobot.controllers import SpongSwingUp

    p = AcrobotParams.paper()
    torus = torus_states(12)
    near = np.random.default_rng(0).uniform(-1, 1, (144, 4)) * [0.005, 0.005, 0.01, 0.01]
    d = design.load(sys.argv[2])
    runs = {
        "comsip": (p, ComSip(p), torus, None),
        "lqr": (p, LQR(p), near, None),
        "spong": (p, SpongSwingUp(p), torus, None),
        "design": (d.params, d.controller, torus, d.torque_limit),
    }
    out = {}
    for name, (plant, ctrl, x0, limit) in runs.items():
        r = simulate_many(plant, ctrl, x0, 5.0, precision="fast", torque_limit=limit)
        assert r.info["precision"] == "fast", r.info
        for f in ("x_final", "settle_time", "max_abs_torque", "converged", "diverged"):
            out[f"{name}.{f}"] = getattr(r, f)
    np.savez(sys.argv[1], **out)
    """
)


def _fast_batches(out: Path, cache: Path) -> dict[str, np.ndarray]:
    src = str(Path(acrobot.__file__).parents[1])
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache), PYTHONPATH=src)
    design = ROOT / "designs" / "paper" / "comsip_then_lqr_500.json"
    subprocess.run(
        [sys.executable, "-c", _BATCHES, str(out), str(design)], env=env, check=True, timeout=1800
    )
    with np.load(out) as data:
        return {k: data[k] for k in data.files}


def _dispatchers():
    """Every numba dispatcher defined at module level in the package."""
    for info in pkgutil.walk_packages(acrobot.__path__, "acrobot."):
        if info.name.endswith("__main__"):
            continue
        try:
            mod = importlib.import_module(info.name)
        except ImportError:  # an optional extra (mujoco, drake, ...) not installed
            continue
        for obj in vars(mod).values():
            if isinstance(obj, CPUDispatcher) and obj.py_func.__module__ == info.name:
                yield obj


def test_no_compiled_function_lets_llvm_choose_its_rounding():
    """The cheap guard of the subprocess test below: no fast-math flag anywhere (a flag makes
    the result depend on where the optimiser inlined the code, hence on the cache)."""
    seen = [d for d in _dispatchers()]
    assert len(seen) > 20  # the model, the controllers, both kernels
    flagged = [d.py_func.__qualname__ for d in seen if d.targetoptions.get("fastmath")]
    assert not flagged
    assert not FASTMATH


@pytest.mark.slow  # a fresh compile of the fast kernel: about a minute
def test_fast_kernel_compiled_and_cached_give_the_same_bits(tmp_path):
    cache = tmp_path / "numba-cache"
    cache.mkdir()
    compiled = _fast_batches(tmp_path / "compiled.npz", cache)  # an empty cache: compiles
    assert any(cache.rglob("*.nbi"))  # ... and writes the cache the second process loads
    cached = _fast_batches(tmp_path / "cached.npz", cache)
    assert compiled.keys() == cached.keys()
    differ = [k for k in compiled if compiled[k].tobytes() != cached[k].tobytes()]
    assert not differ
    assert compiled["comsip.x_final"].shape == (144, 4)


def test_spong_on_the_paper_plant_differs_from_exact_by_its_own_rounding_amplification():
    """Spong's gains on the paper plant: fast and exact differ by ~1e-3 (relative) after 1 s,
    and so does the exact kernel from itself when θp(0) moves by one ulp. The energy term
    ``u_e = -k_e (E - E_up) θ̇a`` with ``E - E_up`` of hundreds of J on this 15 kg plant is a
    strong negative damping of the elbow while unsaturated; a rounding grows by ~1e13 in the
    second (measured: ~14 decades/s between 0.2 and 1 s). The fast kernel's distance from the
    exact run stays within AMPLIFY times the loop's own at every time."""
    amplify = 10.0
    p = AcrobotParams.paper()
    ctrl = SpongSwingUp(p)
    x0 = torus_states(19)
    exact = simulate_many(p, ctrl, x0, 1.0, record_every=50)
    fast = simulate_many(p, ctrl, x0, 1.0, record_every=50, precision="fast")
    x1 = x0.copy()
    x1[:, 0] = np.nextafter(x1[:, 0], np.inf)
    nudged = simulate_many(p, ctrl, x1, 1.0, record_every=50)
    scale = np.maximum(np.abs(exact.x), 1.0)
    own = np.max(np.abs(nudged.x - exact.x) / scale, axis=(0, 2))  # per sample time
    diff = np.max(np.abs(fast.x - exact.x) / scale, axis=(0, 2))
    assert own[-1] > 1e-4  # the loop itself amplifies one ulp to ~1e-3 in 1 s
    assert own[-1] > 1e6 * own[4]  # ... by growth over the run, not by one jump at the start
    later = own > 1e-12  # once the nudge has grown above the first roundings
    table = np.c_[fast.t[later], diff[later], own[later]]
    assert np.all(diff[later] <= amplify * own[later]), table
