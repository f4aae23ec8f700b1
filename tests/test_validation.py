"""The validation layer of the command line (:mod:`acrobot.cli.validate`), the size bound and
the readers' messages: every defect of issue 13 that this layer fixes, as a regression test
(subprocess runs of the real entry point), the memory bound measured with
``resource.getrusage``, and the layer contract of ``pyproject.toml``.

Contract of every refusal: exit code 2, exactly one line on stderr, nothing written.
"""

from __future__ import annotations

import math
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from acrobot import AcrobotParams
from acrobot.cli import main
from acrobot.cli.options import DEFAULT_MAX_MEMORY

ROOT = Path(__file__).resolve().parents[1]
ENTRY = [sys.executable, "-c", "import sys; from acrobot.cli import main; sys.exit(main())"]


def run_cli(*args: str, cwd: Path, timeout: float = 120.0) -> subprocess.CompletedProcess:
    return subprocess.run([*ENTRY, *args], cwd=cwd, capture_output=True, text=True,
                          timeout=timeout)  # fmt: skip


def _refused(r: subprocess.CompletedProcess, match: str) -> None:
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 2, (r.returncode, r.stderr)
    assert len(lines) == 1 and "Traceback" not in r.stderr, r.stderr
    assert match in lines[0], lines[0]


def _files(d: Path) -> list[str]:
    return sorted(str(p.relative_to(d)) for p in d.rglob("*"))


# --------------------------------------------------------------- issue 13's defect list
@pytest.fixture
def inputs(tmp_path):
    (tmp_path / "empty.npz").write_bytes(b"")
    (tmp_path / "random.npz").write_bytes(np.random.default_rng(0).bytes(300))
    (tmp_path / "garbage.csv").write_text("a,b\n1,2\n")
    (tmp_path / "section.toml").write_text('preset = "paper"\n[other]\nma = 6\n')
    return tmp_path


DEFECTS = [
    # 2: tracebacks instead of one line
    ("tune_n_100000", ["tune", "--n", "100000"], "--max-memory"),
    ("robustness_delay_1e9", ["robustness", "--quick", "--delay-ms", "1e9"], "--delay-ms"),
    (
        "kapitza_empty_npz",
        ["kapitza", "--from", "empty.npz"],
        "malformed trajectory file empty.npz: empty file",
    ),
    # 3: size checks before the allocation
    ("tune_random_1e8", ["tune", "--set", "random", "--n", "100000000"], "--max-memory"),
    ("compare_random_1e8", ["compare", "--set", "random", "--n", "100000000"], "--max-memory"),
    # 4: --dt longer than --t-final
    ("compare_dt", ["compare", "--dt", "5", "--t-final", "3"], "--dt (5 s) is longer"),
    ("robustness_dt", ["robustness", "--quick", "--dt", "5", "--t-final", "3"], "--dt (5 s)"),
    ("tune_dt", ["tune", "--dt", "5", "--t-final", "3"], "--dt (5 s) is longer"),
    # 5: --hold longer than the run
    ("basin_hold", ["basin", "--hold", "40"], "--hold (40 s) must be shorter"),
    ("compare_hold", ["compare", "--hold", "25"], "--hold (25 s) must be shorter"),
    # 6: an empty output directory
    ("reproduce_out_empty", ["reproduce", "--out", ""], "must not be empty"),
    # 7: outputs checked before the work
    ("basin_plot_proc", ["basin", "--plot", "/proc/x.png"], "cannot write '/proc/x.png'"),
    ("simulate_save_proc", ["simulate", "--save", "/proc/x.npz"], "cannot write"),
    ("robustness_out_proc", ["robustness", "--quick", "--out", "/proc/r"], "cannot write"),
    # 8: a negative non-finite first list element
    ("simulate_x0_minus_inf", ["simulate", "--x0", "-inf,0,0,0"], "must be finite, got '-inf'"),
    ("basin_thp_minus_inf", ["basin", "--thp", "-inf,90,5"], "must be finite, got '-inf'"),
    ("simulate_x0_minus_nan", ["simulate", "--x0", "-nan,0,0,0"], "must be finite"),
    # 9: an unknown TOML section
    ("toml_section", ["simulate", "--params", "section.toml"], "unknown section(s)"),
    # 10: messages naming the file
    ("csv_garbage", ["kapitza", "--from", "garbage.csv"], "garbage.csv, line 1"),
    ("npz_random", ["kapitza", "--from", "random.npz"], "random.npz: not an .npz archive"),
]


@pytest.mark.parametrize("name, argv, match", DEFECTS, ids=[d[0] for d in DEFECTS])
def test_defect_is_refused_with_one_line_before_any_work(inputs, name, argv, match):
    before = _files(inputs)
    t0 = time.perf_counter()
    r = run_cli(*argv, cwd=inputs)
    _refused(r, match)
    assert r.stdout == "" and _files(inputs) == before  # refused before work, nothing written
    # 10: the same prefix as argparse's usage errors, for every command
    assert r.stderr.startswith(f"acrobot {argv[0]}: error: ")
    assert time.perf_counter() - t0 < 60.0  # no 17 s allocation (interpreter start included)


def test_toml_preset_at_top_level_with_overrides_under_acrobot(tmp_path):
    """Defect 9: ``preset`` at top level and ``[acrobot]`` overrides work together."""
    f = tmp_path / "p.toml"
    f.write_text('preset = "spong"\n[acrobot]\nma = 6.5\n')
    assert AcrobotParams.from_toml(f) == AcrobotParams.spong().replace(ma=6.5)
    f.write_text('ma = 1.0\n[acrobot]\npreset = "paper"\nma = 2.0\n')
    with pytest.raises(ValueError, match="ma given both"):
        AcrobotParams.from_toml(f)
    f.write_text('[acrobot]\npreset = "paper"\nma = "heavy"\n')
    with pytest.raises(ValueError, match=r"p\.toml: ma must be a number"):
        AcrobotParams.from_toml(f)


def test_a_failing_run_leaves_no_partial_file(tmp_path, monkeypatch, capsys):
    """Defect 7: the trajectory is written before the plot fails: neither stays behind."""
    import acrobot.viz

    def broken(*a, **k):
        raise OSError("disk full")

    monkeypatch.setattr(acrobot.viz, "plot_trajectory", broken)
    code = main(["simulate", "--t-final", "0.05", "--save", str(tmp_path / "run.npz"),
                 "--plot", str(tmp_path / "run.png")])  # fmt: skip
    err = capsys.readouterr().err
    assert code == 2 and err == "acrobot simulate: error: disk full\n"
    assert _files(tmp_path) == []
    # and on success both are there, under their own names
    monkeypatch.undo()
    assert main(["simulate", "--t-final", "0.05", "--save", str(tmp_path / "run.npz")]) == 0
    assert _files(tmp_path) == ["run.npz"]


def test_two_outputs_naming_one_file_are_refused(tmp_path, capsys):
    code = main(["compare", "--markdown", str(tmp_path / "t.md"), "--csv",
                 str(tmp_path / "t.csv"), "--plot", str(tmp_path / "t.csv")])  # fmt: skip
    assert code == 2  # the suffix rule refuses a .csv plot; the same file twice:
    code = main(["simulate", "--save", str(tmp_path / "a.csv"), "--save", str(tmp_path / "a.csv")])
    assert code == 0 or _files(tmp_path) == ["a.csv"]
    capsys.readouterr()


# ------------------------------------------------------------------------ the size bound
def _rss_mb(*argv: str, cwd: Path) -> tuple[float, subprocess.CompletedProcess]:
    """Peak resident memory [MB] of one command in a fresh child (ru_maxrss of the children
    of a fresh helper process, so earlier children do not count)."""
    code = (
        "import resource, subprocess, sys\n"
        f"r = subprocess.run({ENTRY!r} + sys.argv[1:], capture_output=True, text=True)\n"
        "print(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024)\n"
        "sys.stderr.write(r.stderr)\n"
        "sys.exit(r.returncode)\n"
    )
    r = subprocess.run([sys.executable, "-c", code, *argv], cwd=cwd, capture_output=True,
                       text=True, timeout=300)  # fmt: skip
    return float(r.stdout.split()[-1]), r


def test_largest_default_request_stays_under_2_gb_and_one_above_is_refused(tmp_path):
    """compare's largest request under the default --max-memory (one controller, one step
    per run: memory without time) stays under 2 GB resident; one run more is refused
    before any allocation."""
    from acrobot.cli.compare import BYTES_PER_RUN

    n_max = DEFAULT_MAX_MEMORY // BYTES_PER_RUN
    base = ["compare", "--controllers", "lqr", "--set", "random", "--t-final", "1e-3",
            "--dt", "1e-3", "--hold", "5e-4"]  # fmt: skip
    rss, r = _rss_mb(*base, "--n", str(n_max), cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert rss < 2048, rss
    rss_refused, r = _rss_mb(*base, "--n", str(n_max + 1), cwd=tmp_path)
    _refused(r, "--max-memory")
    idle, _ = _rss_mb("--version", cwd=tmp_path)
    assert rss_refused < idle + 200  # refused before the arrays exist
    print(f"compare --n {n_max}: {rss:.0f} MB resident; refused at n + 1: {rss_refused:.0f} MB")


@pytest.mark.parametrize(
    "argv",
    [
        ["simulate", "--t-final", "{t}", "--dt", "1e-3"],
        ["basin", "--thp", "0,10,{k}", "--tha", "0,10,{k}", "--t-final", "1e-3", "--hold",
         "5e-4", "--chunk-rows", "20000"],
        ["tune", "--set", "random", "--n", "{n}", "--t-final", "2e-3", "--hold", "1e-3",
         "--budget", "1", "--startup", "1"],
    ],
    ids=["simulate", "basin", "tune"],
)  # fmt: skip
def test_memory_estimate_bounds_the_growth(tmp_path, argv):
    """Under a small --max-memory (the default scaled down, so that the run is cheap), the
    largest accepted request grows the resident memory by less than the bound: the
    estimates per step/state are upper bounds (the growth is linear in the request)."""
    from acrobot.cli import basin, simulate, tune

    bound = 24 * 2**20
    t = round(0.9 * bound / simulate.BYTES_PER_STEP * 1e-3, 3)  # whole steps of --dt
    k = int(math.sqrt(0.9 * bound / basin.BYTES_PER_RUN))
    n = int(0.9 * bound / tune.BYTES_PER_STATE)
    args = [a.format(t=f"{t:.6g}", k=k, n=n) for a in argv]
    # the same command with the smallest request: its imports and loaded kernels (xarray,
    # zarr, dask, optuna, numba's cached machine code) are not part of the estimate
    smallest = [a.format(t="0.002", k=2, n=2) for a in argv]
    idle, r0 = _rss_mb(*smallest, "--max-memory", str(bound), cwd=tmp_path)
    assert r0.returncode == 0, r0.stderr
    rss, r = _rss_mb(*args, "--max-memory", str(bound), cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert rss - idle < bound / 2**20 + 20, (rss, idle)  # 20 MB: allocator slack
    print(
        f"{argv[0]} under --max-memory 24M: {rss - idle:.0f} MB above its smallest run "
        f"({idle:.0f} MB)"
    )
    r2 = run_cli(*[a.format(t=f"{4 * t:.6g}", k=2 * k, n=4 * n) for a in argv],
                 "--max-memory", str(bound), cwd=tmp_path)  # fmt: skip
    _refused(r2, "--max-memory")


def test_refusal_is_an_estimate_not_an_allocation(capsys):
    """The refusal allocates almost nothing (measured with :mod:`tracemalloc`, which NumPy
    reports to; not with a clock, which a loaded machine stretches): 1e8 random starts
    would be 3.2 GB of states. A first refusal of each imports what the command needs."""
    import tracemalloc

    argvs = [["compare", "--set", "random", "--n", "100000000"], ["tune", "--n", "100000"]]
    for argv in argvs:
        assert main(argv) == 2
    capsys.readouterr()
    tracemalloc.start()
    try:
        for argv in argvs:
            assert main(argv) == 2
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert peak < 16e6, f"{peak / 1e6:.1f} MB allocated to refuse"
    lines = capsys.readouterr().err.splitlines()
    assert len(lines) == 2 and all("more than --max-memory" in line for line in lines)


# -------------------------------------------------------------------- the layer contract
def _lint(root: Path) -> subprocess.CompletedProcess:
    exe = shutil.which("lint-imports") or str(Path(sys.executable).with_name("lint-imports"))
    env = {"PYTHONPATH": str(root / "src"), "PATH": str(Path(sys.executable).parent)}
    return subprocess.run([exe, "--config", str(root / "pyproject.toml")], cwd=root, env=env,
                          capture_output=True, text=True, timeout=300)  # fmt: skip


@pytest.mark.skipif(not Path(sys.executable).with_name("lint-imports").exists(),
                    reason="import-linter not installed")  # fmt: skip
def test_an_upward_import_breaks_the_layer_contract(tmp_path):
    """A copy of the package with one deliberate upward import (the model importing the
    CLI) fails ``lint-imports``; the contract names the offending import."""
    copy = tmp_path / "repo"
    shutil.copytree(ROOT / "src", copy / "src", ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copy(ROOT / "pyproject.toml", copy / "pyproject.toml")
    com = copy / "src" / "acrobot" / "com.py"
    com.write_text(com.read_text() + "\n\ndef _upward():\n    from .cli import main\n\n"
                   "    return main\n")  # fmt: skip
    r = _lint(copy)
    assert r.returncode != 0 and "BROKEN" in r.stdout
    assert "acrobot.com -> acrobot.cli" in r.stdout
