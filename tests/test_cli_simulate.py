"""``acrobot simulate``: the summary, the outputs, and one-line errors with exit code 2.

A few tests run the real console script in a subprocess (the default Fig. 3 run, a
traceback check for each kind of failure, Ctrl-C). The rest call :func:`acrobot.cli.main`
in-process, which returns the exit code instead of raising ``SystemExit``: an uncaught
exception there fails the test, exactly where a subprocess would print a traceback.
"""

from __future__ import annotations

import re
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from acrobot import ConvergenceCriterion, Trajectory
from acrobot.cli import main

from . import _at_work

_SCRIPT = Path(sys.executable).with_name("acrobot")
#: The installed console script if it sits next to this interpreter, else the same entry
#: point through ``-c`` (``python -m acrobot.cli`` would need ``acrobot/cli/__main__.py``).
CLI = (
    [str(_SCRIPT)]
    if _SCRIPT.exists()
    else [sys.executable, "-c", "import sys; from acrobot.cli import main; sys.exit(main())"]
)

_NUM = r"(-?\d+(?:\.\d+)?)"
_FINAL = re.compile(rf"final state: θp = {_NUM}°, θa = {_NUM}°, θ̇p = {_NUM}°/s, θ̇a = {_NUM}°/s")
#: The summary prints the final state with 4 decimals: half a unit in the last place.
PRINT_TOL = 0.5e-4


def script(*args: str, timeout: float = 120.0) -> subprocess.CompletedProcess:
    return subprocess.run([*CLI, *args], capture_output=True, text=True, timeout=timeout)


def cli(capsys, *args: str) -> tuple[int, str, str]:
    """Run ``acrobot <args>`` in-process; (exit code, stdout, stderr)."""
    code = main(list(args))
    out, err = capsys.readouterr()
    return code, out, err


def printed_final_deg(out: str) -> np.ndarray:
    m = _FINAL.search(out)
    assert m, out
    return np.array([float(v) for v in m.groups()])


# ----------------------------------------------------------------------- the real script
def test_default_run_is_fig3_and_prints_the_summary():
    r = script("simulate")
    assert r.returncode == 0, r.stderr
    assert r.stderr == ""
    out = r.stdout
    assert "params paper" in out
    assert "literal" in out and "900, 900, 350, -900" in out
    assert "θp = 10.0000°, θa = -35.0000°, θ̇p = 0.0000°/s, θ̇a = 0.0000°/s" in out  # x0
    assert "rk4, dt = 0.001 s, t_final = 10 s" in out
    assert "(t = 10 s)" in out
    printed_final_deg(out)
    assert re.search(r"max \|τa\|: +\S+ N m", out)
    assert re.search(r"last 2 s: +θs in \[\S+, \S+\]°, rs in \[\S+, \S+\] m", out)
    assert re.search(r"settled: +(yes, at t = \S+ s|no)", out)
    assert ConvergenceCriterion().describe() in out


@pytest.mark.parametrize(
    "args",
    [
        ["simulate", "--x0", "1,2,3"],  # argparse usage error
        ["simulate", "--params", "/nonexistent/p.toml"],  # ValueError inside run
        ["simulate", "--t-final", "0.1", "--gains", "1e6,1e6,1e6,1e6", "--x0", "170,0,0,0"],
    ],
    ids=["usage", "value-error", "simulation-error"],
)
def test_script_failures_are_one_line_without_traceback(args):
    r = script(*args)
    assert r.returncode == 2
    assert "Traceback" not in r.stderr
    assert len(r.stderr.splitlines()) == 1, r.stderr
    assert "error:" in r.stderr


def test_ctrl_c_exits_130_with_one_line():
    # minutes of work: still running when hit, once it says it is at work (past its imports)
    proc, before = _at_work.start(["simulate", "--t-final", "2000"], stdout=subprocess.PIPE)
    try:
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert before == []
    assert proc.returncode == 130, err
    assert err.splitlines() == ["acrobot simulate: error: interrupted"]  # one prefix everywhere


def test_closed_stdout_pipe_exits_quietly():
    proc = subprocess.Popen(
        [*CLI, "simulate", "--t-final", "0.5"], stdout=subprocess.PIPE, stderr=subprocess.PIPE
    )
    proc.stdout.close()  # the reader leaves before the summary is printed (`| head -0`)
    try:
        err = proc.stderr.read().decode()
        proc.wait(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    proc.stderr.close()
    assert proc.returncode == 141  # 128 + SIGPIPE, what a shell reports
    assert err == ""


# ----------------------------------------------------------------------- outputs
def test_plot_writes_a_readable_png(tmp_path, capsys):
    import matplotlib.image as mpimg

    out_png = tmp_path / "run.png"
    code, out, err = cli(capsys, "simulate", "--t-final", "2", "--plot", str(out_png))
    assert code == 0, err
    assert f"wrote {out_png}" in out
    img = mpimg.imread(out_png)
    # an 8 x 9 in figure at 120 dpi: ~960 x 1080 px; accept anything clearly figure-sized
    assert img.ndim == 3 and 500 < img.shape[0] < 3000 and 500 < img.shape[1] < 3000
    assert img.std() > 0.01  # not a blank canvas


def test_animate_writes_a_gif_with_one_frame_per_tick(tmp_path, capsys):
    from PIL import Image

    gif = tmp_path / "run.gif"
    t_final, fps = 1.0, 10
    code, out, err = cli(
        capsys, "simulate", "--t-final", str(t_final), "--animate", str(gif), "--fps", str(fps)
    )
    assert code == 0, err
    with Image.open(gif) as im:
        assert im.n_frames == int(t_final * fps) + 1  # frames at 0, 1/fps, ..., t_final
        assert im.info["duration"] == 1000 // fps  # [ms]


@pytest.mark.parametrize("suffix", [".npz", ".csv"])
def test_save_loads_back_to_the_printed_final_state(tmp_path, capsys, suffix):
    path = tmp_path / f"run{suffix}"
    code, out, err = cli(capsys, "simulate", "--t-final", "2", "--save", str(path))
    assert code == 0, err
    traj = Trajectory.load(path)
    np.testing.assert_allclose(
        np.degrees(traj.x[-1]), printed_final_deg(out), rtol=0, atol=PRINT_TOL + 1e-9
    )
    assert traj.t[-1] == pytest.approx(2.0, abs=1e-12)  # 2000 steps of 1e-3, rounding only
    m = re.search(r"max \|τa\|: +(\S+) N m", out)
    # printed with 4 significant digits: half a unit in the 4th
    assert float(m.group(1)) == pytest.approx(np.abs(traj.u).max(), rel=5e-4)


def test_settled_run_reports_the_criterion_settle_time(tmp_path, capsys):
    path = tmp_path / "lqr.npz"
    code, out, err = cli(
        capsys,
        "simulate",
        "--preset",
        "spong",
        "--controller",
        "lqr",
        "--x0",
        "5,0,0,0",
        "--t-final",
        "5",
        "--save",
        str(path),
    )
    assert code == 0, err
    traj = Trajectory.load(path)
    converged, settle = ConvergenceCriterion().evaluate(traj.t, traj.x)
    m = re.search(r"settled: +yes, at t = (\S+) s", out)
    assert converged and m, out
    assert float(m.group(1)) == pytest.approx(settle, abs=0.5e-3)  # printed with 3 decimals


def test_options_reach_the_run(tmp_path, capsys):
    toml = tmp_path / "p.toml"
    toml.write_text('preset = "paper"\nma = 6.0\n')
    path = tmp_path / "run.npz"
    code, out, err = cli(
        capsys,
        "simulate",
        "--params",
        str(toml),
        "--x0",
        "-5,20,0,0",
        "--push",
        "5,0,0.1,0.3",
        "--torque-limit",
        "50",
        "--t-final",
        "0.5",
        "--dt",
        "2e-3",
        "--variant",
        "consistent",
        "--save",
        str(path),
    )
    assert code == 0, err
    traj = Trajectory.load(path)
    assert traj.params.ma == 6.0
    np.testing.assert_allclose(np.degrees(traj.x[0]), [-5, 20, 0, 0], atol=1e-12)  # deg->rad->deg
    assert traj.info["push"] == [5.0, 0.0, 0.1, 0.3]
    assert traj.info["torque_limit"] == 50.0
    assert np.abs(traj.u).max() <= 50.0
    assert traj.info["dt"] == 2e-3
    assert "consistent" in traj.info["controller"]


def test_help_lists_the_subcommand_and_returns_0(capsys):
    code, out, _ = cli(capsys, "--help")
    assert code == 0 and "simulate" in out
    code, out, _ = cli(capsys, "simulate", "--help")
    assert code == 0 and "--x0" in out and "--animate" in out


# ----------------------------------------------------------------------- bad input
BAD_INPUTS = {
    "x0-count": ["--x0", "10,-35,0"],
    "x0-malformed": ["--x0", "10,abc,0,0"],
    "x0-empty-entry": ["--x0", "10,,0,0"],
    "x0-nan": ["--x0", "nan,0,0,0"],
    "x0-inf": ["--x0", "0,-inf,0,0"],
    "gains-count": ["--gains", "900,900,350"],
    "push-count": ["--push", "5,0"],
    "push-window": ["--push", "5,0,3,1"],
    "dt-zero": ["--dt", "0"],
    "dt-negative": ["--dt", "-1e-3"],
    "dt-malformed": ["--dt", "fast"],
    "dt-above-t-final": ["--dt", "2", "--t-final", "1"],
    "t-final-zero": ["--t-final", "0"],
    "t-final-negative": ["--t-final", "-2"],
    "t-final-nan": ["--t-final", "nan"],
    "too-many-steps": ["--t-final", "1e9"],
    "torque-limit-zero": ["--torque-limit", "0"],
    "fps-zero": ["--fps", "0"],
    "fps-too-high": ["--fps", "100", "--animate", "{tmp}/out.gif"],
    "preset-unknown": ["--preset", "moon"],
    "preset-and-params": ["--preset", "paper", "--params", "p.toml"],
    "method-unknown": ["--method", "euler"],
    "variant-unknown": ["--variant", "typo"],
    "gains-with-lqr": ["--controller", "lqr", "--gains", "1,2,3,4"],
    "params-missing": ["--params", "{tmp}/missing.toml"],
    "params-malformed": ["--params", "{tmp}/bad.toml"],
    "params-unknown-key": ["--params", "{tmp}/unknown.toml"],
    "params-invalid-value": ["--params", "{tmp}/negative.toml"],
    "plot-no-directory": ["--plot", "{tmp}/no/such/dir/out.png"],
    "plot-parent-is-file": ["--plot", "{tmp}/bad.toml/out.png"],
    "plot-is-directory": ["--plot", "{tmp}"],
    "plot-suffix": ["--plot", "{tmp}/out.jpg"],
    "animate-suffix": ["--animate", "{tmp}/out.mp4"],
    "save-suffix": ["--save", "{tmp}/out.txt"],
    "save-no-suffix": ["--save", "{tmp}/out"],
    "unknown-option": ["--bogus"],
}


@pytest.mark.parametrize("args", BAD_INPUTS.values(), ids=BAD_INPUTS.keys())
def test_bad_input_is_one_line_and_exit_2(tmp_path, capsys, args):
    (tmp_path / "bad.toml").write_text("lp = [\n")
    (tmp_path / "unknown.toml").write_text('preset = "paper"\nlength = 1.0\n')
    (tmp_path / "negative.toml").write_text('preset = "paper"\nmp = -1.0\n')
    argv = [a.replace("{tmp}", str(tmp_path)) for a in args]
    code, out, err = cli(capsys, "simulate", *argv)
    assert code == 2
    assert out == ""  # rejected before anything ran
    assert len(err.splitlines()) == 1, err
    assert re.match(r"acrobot( simulate)?: error: \S", err), err
    assert list(tmp_path.glob("out*")) == []


def test_blow_up_is_one_line_naming_time_and_state(capsys):
    code, out, err = cli(
        capsys, "simulate", "--t-final", "0.1", "--gains", "1e6,1e6,1e6,1e6", "--x0", "170,0,0,0"
    )
    assert code == 2 and out == "" and len(err.splitlines()) == 1
    assert re.search(r"at t = \S+ s, state = \[", err), err


def test_no_command_is_a_usage_error(capsys):
    code, out, err = cli(capsys)
    assert code == 2 and out == "" and len(err.splitlines()) == 1


def test_physics_mujoco_runs_the_same_case(capsys):
    pytest.importorskip("mujoco")
    from acrobot.cli import main

    args = ["simulate", "--t-final", "0.5", "--dt", "1e-3"]
    assert main([*args, "--physics", "mujoco"]) == 0
    out_mj = capsys.readouterr().out
    assert main(args) == 0
    out = capsys.readouterr().out
    assert "mujoco mj_step" in out_mj
    # same closed loop on both engines: the printed final state (4 decimals) agrees
    final = [line for line in out.splitlines() if line.startswith("final state")]
    final_mj = [line for line in out_mj.splitlines() if line.startswith("final state")]
    assert final == final_mj


def test_missing_mujoco_is_one_line_naming_the_extra(capsys, monkeypatch):
    import sys

    from acrobot.cli import main

    monkeypatch.setitem(sys.modules, "mujoco", None)  # makes `import mujoco` fail
    assert main(["simulate", "--t-final", "0.1", "--physics", "mujoco"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "acrobot[mujoco]" in err[0]
