"""Errors that say what is accepted, and the one-line notice of a first compile (issue 22,
item 6)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

import acrobot
from acrobot.notices import COMPILE_NOTICE
from acrobot.params import AcrobotParams

SRC = str(Path(acrobot.__file__).resolve().parents[1])
#: Two small kernels of the package, compiled in a child process.
CHILD = (
    "import logging, sys\n"
    "if sys.argv[1] == 'log': logging.basicConfig()\n"
    "from acrobot.integrate import state_ok, rk4_point\n"
    "state_ok(0.0, 0.0, 0.0, 0.0, 1e3)\n"
    "rk4_point(0.0, 0.0, 0.0, 0.0, 0.5, 0.0, 0.0, 0.0, 0.0)\n"
)


def _child(cache: Path, how: str) -> str:
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache), PYTHONPATH=SRC)
    out = subprocess.run([sys.executable, "-c", CHILD, how], env=env, capture_output=True,
                         text=True, check=True)  # fmt: skip
    return out.stderr


def test_a_first_compile_says_so_once_and_a_cached_run_is_silent(tmp_path):
    """With logging configured the notice is logged (stderr here); off a terminal without
    logging nothing is printed (a pipe: the CLI's output stays clean, as without a bar)."""
    assert COMPILE_NOTICE not in _child(tmp_path / "a", "plain")  # compiled, off a terminal
    first = _child(tmp_path / "b", "log")
    assert first.count(COMPILE_NOTICE) == 1  # two kernels compiled, one line
    assert COMPILE_NOTICE not in _child(tmp_path / "b", "log")  # loaded from the cache


def test_basin_map_refuses_a_python_callable_naming_what_it_accepts():
    from acrobot.analysis.basin import basin_map

    with pytest.raises(ValueError) as e:
        basin_map(AcrobotParams.paper(), lambda t, x: 0.0, thp_deg=(-1, 1, 2), t_final=2.5)
    msg = str(e.value)
    for accepted in ("Compiled(fn, data)", "compare_grid", "simulate_many", "make_controller"):
        assert accepted in msg


def test_acrobot_analysis_says_what_it_holds():
    """The package a user imports first documents its modules and lists them in ``__all__``
    (it had neither): every public submodule, each named in the docstring."""
    import pkgutil

    import acrobot.analysis as analysis

    public = sorted(m.name for m in pkgutil.iter_modules(analysis.__path__)
                    if not m.name.startswith("_"))  # fmt: skip
    assert sorted(analysis.__all__) == public
    for name in public:
        assert f"acrobot.analysis.{name}`" in (analysis.__doc__ or ""), name
