"""A user-written numba controller (:class:`acrobot.controllers.Compiled`) against the built-in
kind of the same law, and against the row-by-row Python path.

Usage::

    python bench/bench_user.py [--rows N] [--t-final S] [--rounds R] [--cold]

The law is LQR, ``τa = -K x̃`` (angles wrapped), on Spong's Acrobot
(:meth:`AcrobotParams.spong`, where it balances at ``dt = 1 ms``), written three times:

- ``builtin``: :class:`acrobot.controllers.LQR`, the engine's kind 2 (its core inlined in
  the kernel);
- ``user``: the copy below, ``@numba.njit(cache=True)`` in this file, wrapped in
  ``Compiled`` (kind 7: the same cached kernel calls it through its native address);
- ``python``: the same law as a plain Python callable, which ``simulate_many`` runs row by
  row through ``simulate`` (what a user-written controller got before ``Compiled``).

``builtin`` and ``user`` run the same rows (random starts within 0.3 rad / 0.3 rad/s of
upright; no row diverges, so both do the same number of steps, and the final states are
checked to be bit-identical) in interleaved rounds, with 1 worker and with all of numba's;
the report gives the medians and the ratio of the medians. ``python`` runs the first few rows
(its steps per second do not depend on the number of rows).

``--cold`` adds what the other design, a kernel specialised (compiled) per user function,
would cost for every new function: a fresh interpreter with an empty numba cache compiling
the batch kernel (``NUMBA_CACHE_DIR`` pointed at a new directory), against the same
interpreter loading it from the package's cache. Figures depend on the machine's load
(printed).
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time

import numba
import numpy as np

from acrobot import LQR, AcrobotParams
from acrobot.batch import simulate_many
from acrobot.controllers import Compiled

PARAMS = AcrobotParams.spong()
DT = 1e-3  # [s]


@numba.njit(cache=True)
def user_lqr(data, t, thp, tha, dthp, dtha):
    """The user's copy of the LQR law: data = K (4)."""
    wp = math.pi - (math.pi - thp) % (2.0 * math.pi)
    wa = math.pi - (math.pi - tha) % (2.0 * math.pi)
    return -(data[0] * wp + data[1] * wa + data[2] * dthp + data[3] * dtha)


def python_lqr(k):
    def law(t, x):
        wp = math.pi - (math.pi - x[0]) % (2.0 * math.pi)
        wa = math.pi - (math.pi - x[1]) % (2.0 * math.pi)
        return -(k[0] * wp + k[1] * wa + k[2] * x[2] + k[3] * x[3])

    return law


def load() -> str:
    a, b, c = os.getloadavg()
    return f"load average {a:.2f} {b:.2f} {c:.2f}"


def run(ctrl, x0s, t_final, workers):
    t0 = time.perf_counter()
    res = simulate_many(PARAMS, ctrl, x0s, t_final, DT, workers=workers)
    return time.perf_counter() - t0, res


_COLD = """
import time, numpy as np
t0 = time.perf_counter()
from acrobot import LQR, AcrobotParams
from acrobot.batch import simulate_many
p = AcrobotParams.spong()
simulate_many(p, LQR(p), np.zeros((1, 4)), 0.01)
print(time.perf_counter() - t0)
"""


def cold(cache_dir: str | None) -> float:
    env = dict(os.environ)
    if cache_dir is not None:
        env["NUMBA_CACHE_DIR"] = cache_dir
    out = subprocess.run([sys.executable, "-c", _COLD], env=env, capture_output=True,
                         text=True, check=True)  # fmt: skip
    return float(out.stdout.strip().splitlines()[-1])


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rows", type=int, default=400)
    ap.add_argument("--t-final", type=float, default=2.0)
    ap.add_argument("--rounds", type=int, default=7)
    ap.add_argument("--python-rows", type=int, default=2)
    ap.add_argument("--cold", action="store_true")
    a = ap.parse_args(argv)

    lqr = LQR(PARAMS)
    user = Compiled(user_lqr, lqr.K, name="user_lqr")
    rng = np.random.default_rng(0)
    x0s = rng.uniform(-0.3, 0.3, (a.rows, 4))
    steps = a.rows * round(a.t_final / DT)
    print(f"user controller benchmark: LQR on Spong's Acrobot, {a.rows} rows x {a.t_final:g} s, "
          f"dt = {DT * 1e3:g} ms; {load()}")  # fmt: skip

    # warm-up (loads the kernels) and the equality check
    _, rb = run(lqr, x0s, a.t_final, None)
    _, ru = run(user, x0s, a.t_final, None)
    assert np.array_equal(rb.x_final, ru.x_final), "user copy differs from the built-in"
    assert not ru.diverged.any()  # every row runs all its steps

    top = numba.config.NUMBA_NUM_THREADS
    rates: dict[str, float] = {}
    for workers in sorted({1, top}):
        tb, tu = [], []
        for _ in range(a.rounds):  # interleaved: both see the same load
            tb.append(run(lqr, x0s, a.t_final, workers)[0])
            tu.append(run(user, x0s, a.t_final, workers)[0])
        mb, mu = statistics.median(tb), statistics.median(tu)
        rates[f"builtin/{workers}"] = steps / mb
        rates[f"user/{workers}"] = steps / mu
        print(f"  {workers} worker(s): builtin LQR {steps / mb / 1e6:7.2f} M steps/s, "
              f"user Compiled {steps / mu / 1e6:7.2f} M steps/s; user/builtin time ratio "
              f"{mu / mb:.3f} (median), {min(tu) / min(tb):.3f} (best)")  # fmt: skip

    k = a.python_rows
    law = python_lqr(lqr.K)
    tp, rp = run(law, x0s[:k], a.t_final, 1)
    assert rp.info["engine"] == "python"
    assert np.array_equal(rp.x_final, ru.x_final[:k]), "Python law differs from the user copy"
    py = k * round(a.t_final / DT) / tp
    print(f"  python path ({k} rows, row by row): {py / 1e3:7.1f} k steps/s; user Compiled is "
          f"{rates['user/1'] / py:.0f}x faster on 1 worker, "
          f"{rates[f'user/{top}'] / py:.0f}x on {top}")  # fmt: skip

    if a.cold:
        with tempfile.TemporaryDirectory() as d:
            c = cold(d)
        w = cold(None)
        print(f"  first batch result in a fresh interpreter: {c:.1f} s compiling the batch "
              f"kernel (empty cache; a per-function kernel would pay this per function), "
              f"{w:.1f} s from the cache")  # fmt: skip
    print(f"  {load()}")


if __name__ == "__main__":
    main()
