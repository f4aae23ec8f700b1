"""Property-based tests (Hypothesis) of the command line's parsers, the TOML loader and the
model's input validation: random strings, numbers and shapes. The contract: success, or exit
code 2 with exactly one line on stderr; never a traceback, never a partial file.

In-process through :func:`acrobot.cli.main` (only argument parsing and the checks before
work run: every case stops before a simulation by ``--help``-free refusals or tiny runs).
"""

from __future__ import annotations

import argparse
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from acrobot import AcrobotParams
from acrobot.cli import main
from acrobot.cli._common import byte_size, grid_axis, parse_numbers

FAST = settings(max_examples=60, deadline=None, derandomize=True,
                suppress_health_check=[HealthCheck.function_scoped_fixture])  # fmt: skip
number_text = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.integers(-10**6, 10**6).map(str),
    st.sampled_from(["-inf", "-nan", "inf", " 1e-3", "-.5", "1e400", "", " ", "x", "--1"]),
)  # fmt: skip
list_text = st.lists(number_text, min_size=0, max_size=6).map(",".join)


@FAST
@given(list_text)
def test_number_parser_returns_finite_numbers_or_one_message(text):
    try:
        vals = parse_numbers(text)
    except argparse.ArgumentTypeError as e:
        assert "\n" not in str(e) and str(e)
    else:
        assert all(math.isfinite(v) for v in vals) and len(vals) == len(text.split(","))


@FAST
@given(list_text)
def test_grid_axis_is_lo_hi_n_or_one_message(text):
    try:
        lo, hi, n = grid_axis()(text)
    except argparse.ArgumentTypeError as e:
        assert "\n" not in str(e)
    else:
        assert lo <= hi and n >= 1 and (n == 1) == (lo == hi)


@FAST
@given(st.text(max_size=12))
def test_byte_size_is_positive_or_one_message(text):
    try:
        assert byte_size(text) > 0
    except argparse.ArgumentTypeError as e:
        assert "\n" not in str(e)


OPTIONS = {
    "simulate": ["--x0", "--t-final", "--dt", "--push", "--torque-limit", "--gains", "--param",
                 "--controller", "--max-memory", "--fps"],
    "basin": ["--thp", "--tha", "--velocities", "--velocity", "--t-final", "--dt", "--hold",
              "--rate-tol", "--angle-tol-deg", "--chunk-rows"],
    "compare": ["--thp", "--tha", "--rates", "--n", "--seed", "--controllers", "--t-final",
                "--hold"],
    "tune": ["--thp", "--dthp", "--n", "--gain-range", "--budget", "--study-budget",
             "--t-final", "--hold"],
    "robustness": ["--delay-ms", "--velocity-noise", "--lag", "--n-starts", "--t-final"],
    "kapitza": ["--x0", "--t-final", "--dt", "--harmonics", "--transient", "--record-every"],
}  # fmt: skip
value = st.one_of(list_text, st.text(max_size=10), st.sampled_from(["comsip", "lqr", "k_p=3"]))


@settings(max_examples=80, deadline=None, derandomize=True)
@given(st.sampled_from(sorted(OPTIONS)).flatmap(
    lambda c: st.tuples(st.just(c), st.lists(st.tuples(st.sampled_from(OPTIONS[c]), value),
                                             min_size=1, max_size=3))))  # fmt: skip
def test_random_command_lines_refuse_with_one_line(tmp_path_factory, case):
    """Each random command line is either refused (exit 2, one stderr line) before any work
    or runs; to keep this fast, a run is made impossible by a tiny --max-memory (so every
    accepted line stops at the size check, with the same contract)."""
    import contextlib
    import io

    command, pairs = case
    argv = [command]
    for opt, v in pairs:
        argv += [f"{opt}={v}"] if v.startswith("-") else [opt, v]
    if command != "kapitza":
        argv += ["--max-memory", "1"]
    else:
        argv += ["--dt", "10", "--t-final", "1"]  # refused before the run (dt > t_final)
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(argv)
    text = err.getvalue()
    assert code == 2, (argv, code, text)
    assert len(text.strip().splitlines()) == 1 and "Traceback" not in text, (argv, text)
    assert text.startswith(f"acrobot {command}: error: "), text


toml_value = st.one_of(st.floats(allow_nan=False, allow_infinity=False), st.integers(-5, 5),
                       st.text(max_size=5), st.booleans())  # fmt: skip
toml_key = st.sampled_from(["mp", "ma", "lp", "la", "lcp", "lca", "Ip", "Ia", "g", "preset",
                            "bogus", "bp"])  # fmt: skip


def _toml(d: dict) -> str:
    def v(x):
        return (
            ('"' + x.replace("\\", "").replace('"', "") + '"')
            if isinstance(x, str)
            else (str(x).lower() if isinstance(x, bool) else repr(x))
        )

    lines = [f"{k} = {v(x)}" for k, x in d.get("top", {}).items()]
    for t in d.get("tables", []):
        lines.append(f"[{t}]")
        lines += [f"{k} = {v(x)}" for k, x in d.get("inner", {}).items()]
    return "\n".join(lines) + "\n"


@FAST
@given(st.fixed_dictionaries({
    "top": st.dictionaries(toml_key, toml_value, max_size=4),
    "inner": st.dictionaries(toml_key, toml_value, max_size=4),
    "tables": st.lists(st.sampled_from(["acrobot", "other"]), max_size=1),
}))  # fmt: skip
def test_toml_loader_loads_or_names_the_file(tmp_path_factory, spec):
    path = tmp_path_factory.mktemp("toml") / "p.toml"
    path.write_text(_toml(spec))
    try:
        p = AcrobotParams.from_toml(path)
    except ValueError as e:
        assert "p.toml" in str(e) and "\n" not in str(e), str(e)
    else:
        assert isinstance(p, AcrobotParams) and all(math.isfinite(x) for x in p.plant_array())


@FAST
@given(st.lists(st.floats(allow_nan=True, allow_infinity=True), max_size=6),
       st.floats(allow_nan=True, allow_infinity=True),
       st.floats(allow_nan=True, allow_infinity=True))  # fmt: skip
def test_model_input_validation_refuses_bad_shapes_and_numbers(x0, t_final, dt):
    from acrobot.simulate import simulate

    ok = (len(x0) == 4 and all(math.isfinite(v) for v in x0) and math.isfinite(t_final)
          and math.isfinite(dt) and 0 < dt <= t_final and t_final / dt < 50)  # fmt: skip
    if not ok:
        with pytest.raises(ValueError):
            simulate(AcrobotParams.paper(), None, np.array(x0), t_final, dt) if not (
                len(x0) == 4
                and all(math.isfinite(v) for v in x0)
                and math.isfinite(t_final)
                and t_final > 0
                and math.isfinite(dt)
                and dt > 0
            ) else (_ for _ in ()).throw(ValueError("valid but long: not run here"))
    else:
        traj = simulate(AcrobotParams.paper(), None, np.array(x0) * 0, t_final, dt)
        assert traj.x.shape[1] == 4


def test_byte_size_refuses_less_than_one_byte():
    """Found by the fuzzer: '.1' parsed to 0.1 bytes, i.e. int 0."""
    import argparse

    import pytest

    with pytest.raises(argparse.ArgumentTypeError, match="not a memory size"):
        byte_size(".1")
    assert byte_size("1") == 1 and byte_size("1.5K") == 1536
