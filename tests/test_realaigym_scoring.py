"""RealAIGym's criteria and scores against sample-by-sample rewrites of their definitions.

:mod:`acrobot.analysis.realaigym.scoring` computes each criterion with NumPy; here each is
written again as the plain loop over samples that its docstring states (the pairing of
``u_k`` with the step ``x_k -> x_{k+1}``, ``Δt_0 = t_0`` in the uptime, the swing-up scan from
``N - 2``), and compared on random trajectories with uneven steps and a start after 0. The
scores are checked against their formulas and against the v3 table they published; the CSV
reader's refusals name the line and column at fault. (``bench/mutation.py
realaigym_scoring`` runs these with ``tests/test_realaigym.py``'s recomputed tables.)
"""

from __future__ import annotations

import gzip
import math
from pathlib import Path

import numpy as np
import pytest

from acrobot.analysis import realaigym as rg
from acrobot.analysis.realaigym import scoring, trajectory
from acrobot.params import AcrobotParams

DATA = Path(__file__).parent / "data" / "realaigym"
PLANT = AcrobotParams.realaigym("v2")
HEADER = "time,pos_meas1,pos_meas2,vel_meas1,vel_meas2,tau_con1,tau_con2"


def _random_traj(seed: int, n: int = 40) -> rg.Trajectory:
    """Uneven steps from t0 = 0.37 s; the tip up (θp ≈ 0) or down (θp ≈ ±π) in runs."""
    rng = np.random.default_rng(seed)
    t = 0.37 + np.cumsum(rng.uniform(0.05, 0.6, n))
    up = np.repeat(rng.random(n // 4) < 0.6, 4)[:n]
    x = rng.normal(0.0, 0.2, (n, 4))
    x[:, 0] += np.where(up, 0.0, np.pi * rng.choice([-1.0, 1.0], n))
    x[:, 2:] = rng.normal(0.0, 3.0, (n, 2))
    u = rng.normal(0.0, 2.0, (n, 2))
    return rg.Trajectory(t=t, x=x, u=u)


def _ref_up(traj: rg.Trajectory, height: float = scoring.HEIGHT) -> list[bool]:
    lp, la = PLANT.lp, PLANT.la
    return [lp * math.cos(x[0]) + la * math.cos(x[0] + x[1]) > height * (lp + la) for x in traj.x]


def _ref_swingup_time(traj: rg.Trajectory, t_final: float) -> float:
    t, up, n = traj.t, _ref_up(traj), len(traj.t)
    if t[-1] < 0.99 * t_final:
        return math.inf
    if not up[n - 2]:
        return float(t[n - 1])
    i = n - 2
    while i - 1 >= 1 and up[i - 1]:
        i -= 1
    return float(t[i])


def _ref_costs(traj: rg.Trajectory) -> dict[str, float]:
    t, x, u, n = traj.t, traj.x, traj.u, len(traj.t)
    out = dict.fromkeys(("energy", "integ_tau", "tau_cost", "velocity_cost"), 0.0)
    for k in range(n - 1):
        dt = t[k + 1] - t[k]
        for j in range(2):
            out["energy"] += abs(u[k, j] * (x[k + 1, j] - x[k, j]))
            out["integ_tau"] += abs(u[k, j]) * dt
            out["tau_cost"] += u[k, j] ** 2 * dt
            out["velocity_cost"] += x[k, 2 + j] ** 2 * dt
    du = np.array([[u[k + 1, j] - u[k, j] for j in range(2)] for k in range(n - 1)])
    out["tau_smoothness"] = sum(
        math.sqrt(sum((d - du[:, j].mean()) ** 2 for d in du[:, j]) / len(du)) for j in range(2)
    )
    out["max_tau"] = max(abs(v) for v in u.ravel())
    return out


def _ref_uptime(traj: rg.Trajectory) -> float:
    up = _ref_up(traj)
    return sum((traj.t[k] - (traj.t[k - 1] if k else 0.0)) * up[k] for k in range(len(up)))


def _ref_swingups(traj: rg.Trajectory, deadtime: float = 1.0) -> int:
    up, last, count = _ref_up(traj), -deadtime, 0
    for k in range(len(up)):
        if up[k] and (k == 0 or not up[k - 1]) and traj.t[k] - last > deadtime:
            count, last = count + 1, traj.t[k]
    return count


@pytest.mark.parametrize("seed", range(12))
def test_every_criterion_equals_its_sample_by_sample_definition(seed: int) -> None:
    traj = _random_traj(seed)
    c = rg.criteria(PLANT, traj, t_final=traj.t[-1])
    assert rg.is_up(PLANT, traj.x).tolist() == _ref_up(traj)
    ref = _ref_costs(traj)
    for name, value in ref.items():
        assert getattr(c, name) == pytest.approx(value, rel=1e-12), name
    assert c.swingup_time == _ref_swingup_time(traj, t_final=traj.t[-1])
    assert c.success == int(c.swingup_time < traj.t[-1])
    assert c.uptime == pytest.approx(_ref_uptime(traj), rel=1e-12)
    assert c.number_of_swingups == _ref_swingups(traj)


def test_the_random_trajectories_exercise_every_branch() -> None:
    """Among the seeds above: successes and failures, several swing-ups, a first sample up."""
    trajs = [_random_traj(s) for s in range(12)]
    cs = [rg.criteria(PLANT, tr, t_final=tr.t[-1]) for tr in trajs]
    assert {c.success for c in cs} == {0, 1}
    assert max(c.number_of_swingups for c in cs) >= 3
    assert any(_ref_up(tr)[0] for tr in trajs)
    assert any(c.swingup_time > tr.t[1] and c.success for c, tr in zip(cs, trajs, strict=True))


def test_tip_height_at_known_poses() -> None:
    lp, la = PLANT.lp, PLANT.la
    x = np.array([[0, 0, 0, 0], [np.pi, 0, 0, 0], [np.pi / 2, -np.pi / 2, 0, 0],
                  [0, np.pi, 0, 0]], dtype=float)  # fmt: skip
    np.testing.assert_allclose(
        rg.tip_height(PLANT, x), [lp + la, -(lp + la), la, lp - la], atol=1e-15
    )
    assert rg.tip_height(PLANT, x[0]).shape == (1,)


def test_up_is_strictly_above_the_line_and_the_line_is_at_0_9() -> None:
    assert "``height = 0.9``" in scoring.__doc__ and scoring.HEIGHT == 0.9
    upright = np.zeros((1, 4))
    assert not rg.is_up(PLANT, upright, height=1.0)[0]  # on the line: not above it
    assert rg.is_up(PLANT, upright, height=np.nextafter(1.0, 0.0))[0]
    # tip at 0.92 and 0.88 of lp + la (elbow straight, θp = arccos(h))
    assert rg.is_up(PLANT, np.array([[math.acos(0.92), 0, 0, 0]]))[0]
    assert not rg.is_up(PLANT, np.array([[math.acos(0.88), 0, 0, 0]]))[0]


def test_swingup_time_needs_a_record_of_at_least_0_99_t_final() -> None:
    assert scoring.T_FINAL == 10.0
    n = 11
    x = np.zeros((n, 4))
    t = np.linspace(0.0, 9.9, n)  # ends at exactly 0.99 · 10 s
    traj = rg.Trajectory(t=t, x=x, u=np.zeros((n, 2)))
    assert rg.swingup_time(PLANT, traj) == t[1]
    short = rg.Trajectory(t=np.linspace(0.0, 9.89, n), x=x, u=np.zeros((n, 2)))
    assert rg.swingup_time(PLANT, short) == math.inf
    assert rg.swingup_time(PLANT, traj, t_final=9.9 / 0.99 + 0.01) == math.inf


def test_swingup_counts_edges_more_than_deadtime_apart() -> None:
    """Rising edges at 2, 3 and 4.5 s: the one at 3 s is exactly 1 s after 2 s (not more)."""
    t = np.arange(0.0, 6.0, 0.5)
    up = np.isin(t, [2.0, 3.0, 4.5])
    x = np.zeros((len(t), 4))
    x[~up, 0] = np.pi
    traj = rg.Trajectory(t=t, x=x, u=np.zeros((len(t), 2)))
    assert rg.number_of_swingups(PLANT, traj) == 2
    assert rg.number_of_swingups(PLANT, traj, deadtime=0.9) == 3


def test_uptime_counts_the_first_sample_from_time_zero() -> None:
    t = np.array([0.25, 0.5, 1.5, 2.0])
    x = np.zeros((4, 4))
    x[2, 0] = np.pi  # down over (0.5, 1.5]
    traj = rg.Trajectory(t=t, x=x, u=np.zeros((4, 2)))
    assert rg.uptime(PLANT, traj) == 0.25 + 0.25 + 0.5


def _criteria(**kw: float) -> rg.Criteria:
    base = dict(success=1, swingup_time=4.0, energy=10.0, max_tau=5.0, integ_tau=2.5,
                tau_cost=2.0, tau_smoothness=0.05, velocity_cost=100.0, uptime=18.40812,
                number_of_swingups=34)  # fmt: skip
    return rg.Criteria(**(base | kw))


def _vals(c: rg.Criteria) -> dict[str, float]:
    return {k: getattr(c, k) for k in rg.CRITERIA}


def test_v1_score_is_success_times_one_minus_the_weighted_sum() -> None:
    spec = rg.SCORES["v1"]
    c = _criteria()
    penalty = sum(spec.weights[k] * v / spec.normalize[k] for k, v in _vals(c).items())
    assert rg.real_ai_score(c, "v1") == pytest.approx(1.0 - penalty, rel=1e-14)
    assert rg.real_ai_score(c) == rg.real_ai_score(c, "v1")
    assert rg.real_ai_score(_criteria(success=0), "v1") == 0.0


def test_v2_score_is_the_mean_tanh_over_the_weighted_criteria() -> None:
    spec = rg.SCORES["v2"]
    c = _criteria()
    weighted = [k for k in rg.CRITERIA if spec.weights[k] != 0.0]
    assert len(weighted) == 5 and "max_tau" not in weighted and "integ_tau" not in weighted
    terms = [math.tanh(math.pi * spec.weights[k] * getattr(c, k) / spec.normalize[k])
             for k in weighted]  # fmt: skip
    assert rg.real_ai_score(c, "v2") == pytest.approx(1.0 - sum(terms) / 5, rel=1e-14)
    assert rg.real_ai_score(_criteria(success=0), "v2") == 0.0


def test_v3_score_is_uptime_over_60_s_as_published() -> None:
    """Their ICRA 2025 table: score = uptime / 60 s, to the printed three decimals."""
    assert "t_final = 60 s" in Path(scoring.__file__).read_text()
    _, rows = rg.PUBLISHED["v3"]
    for _name, _entry, _user, (swingups, up, score) in rows:
        c = _criteria(uptime=float(up), number_of_swingups=int(swingups))
        assert str(round(rg.real_ai_score(c, "v3"), 3)) == score
        assert rg.real_ai_score(c, "v3") == pytest.approx(float(up) / 60.0, rel=1e-15)
    assert rg.real_ai_score(_criteria(uptime=60.0), "v3") == 1.0


def test_v3_row_prints_uptime_and_score_to_three_decimals() -> None:
    c = _criteria(uptime=18.40812, number_of_swingups=34)
    assert rg.table_header("v3") == ["#swingups", "Uptime [s]", "RealAI Score"]
    assert rg.table_row(c, "v3") == ["34", "18.408", str(round(18.40812 / 60, 3))]


def test_v1_row_prints_two_decimals_three_for_smoothness() -> None:
    c = _criteria(swingup_time=4.12345, energy=10.98765, tau_smoothness=0.076543)
    row = rg.table_row(c, "v1", n_runs=3)
    assert row[0] == "1/3" and rg.table_row(c, "v1")[0] == "1/1"
    assert row[1:3] == ["4.12", "10.99"] and row[6] == "0.077"
    assert len(row) == len(rg.table_header("v1")) == 9


def test_a_zero_weight_drops_its_criterion_even_when_infinite(monkeypatch) -> None:
    """An infinite swing-up time (a record too short) under weight 0 leaves a finite linear
    score; a weight of 1 counts its criterion in full."""
    names = list(rg.CRITERIA)
    w = dict.fromkeys(names, 0.0) | {"energy": 1.0}
    spec = rg.ScoreSpec("linear", w, dict.fromkeys(names, 100.0))
    monkeypatch.setitem(scoring.SCORES, "test", spec)
    c = _criteria(swingup_time=math.inf)
    assert rg.real_ai_score(c, "test") == pytest.approx(1.0 - 10.0 / 100.0, rel=1e-15)


def test_unknown_score_version_names_the_choices() -> None:
    with pytest.raises(ValueError, match="unknown score version 'v9'.*v1, v2, v3"):
        rg.real_ai_score(_criteria(), "v9")


# ------------------------------------------------------------------------- CSV edge
def _csv(rows: list[list[float]], header: str = HEADER) -> str:
    return header + "\n" + "\n".join(",".join(repr(v) for v in r) for r in rows) + "\n"


def _rows(n: int = 4, dt: float = 0.002) -> list[list[float]]:
    return [[k * dt, math.pi, 0.1, 0.2, 0.3, 0.0, 0.5 * k] for k in range(n)]


def test_reader_converts_their_angles_and_keeps_every_row() -> None:
    traj = rg.read_csv_text(_csv(_rows()))
    assert traj.t.tolist() == [k * 0.002 for k in range(4)]
    np.testing.assert_array_equal(traj.x, np.tile([0.0, 0.1, 0.2, 0.3], (4, 1)))
    np.testing.assert_array_equal(traj.u[:, 1], [0.0, 0.5, 1.0, 1.5])
    back = rg.read_csv_text(rg.to_csv_text(traj))
    np.testing.assert_array_equal(back.x, traj.x)
    first = rg.to_csv_text(traj).splitlines()[1].split(",")
    assert float(first[1]) == math.pi


def test_reader_falls_back_to_plain_columns_and_skips_blank_lines() -> None:
    text = _csv(_rows(), header="time,pos1,pos2,vel1,vel2,tau1,tau2").replace(
        "\n0.002", "\n\n0.002"
    )
    traj = rg.read_csv_text(text)
    assert len(traj.t) == 4 and traj.x[0, 0] == 0.0


@pytest.mark.parametrize(
    "edit, message",
    [
        (lambda s: "", "empty file"),
        (lambda s: s.replace("vel_meas1", "pos_meas1", 1), "column pos_meas1 named twice"),
        (lambda s: s.replace("time", "tijd", 1), "no 'time' column"),
        (lambda s: s.replace("vel_meas2", "v2", 1), "no state columns"),
        (lambda s: s.replace("tau_con1", "t1", 1), "no torque columns"),
    ],
)
def test_reader_refuses_a_bad_header(edit, message: str) -> None:
    with pytest.raises(ValueError, match=f"^CSV: {message}"):
        rg.read_csv_text(edit(_csv(_rows())))


def test_reader_names_the_line_of_a_short_row_and_of_the_first_non_finite_entry() -> None:
    lines = _csv(_rows(6)).splitlines()
    lines[3] = lines[3].rsplit(",", 1)[0]
    with pytest.raises(ValueError, match="line 4 has 6 fields, the header 7"):
        rg.read_csv_text("\n".join(lines))
    rows = _rows(6)
    rows[2][2] = math.nan
    rows[4][1] = math.inf
    with pytest.raises(ValueError, match=r"line 4: pos_meas2 is not finite \(nan\)"):
        rg.read_csv_text(_csv(rows))
    with pytest.raises(ValueError, match="malformed row"):
        rg.read_csv_text(_csv(_rows()).replace("0.1,", "x,", 1))


def test_reader_needs_three_samples() -> None:
    assert len(rg.read_csv_text(_csv(_rows(3))).t) == 3
    for n in (0, 2):
        with pytest.raises(ValueError, match="fewer than 3 samples"):
            rg.read_csv_text(_csv(_rows(n)))


def test_reader_needs_increasing_uniform_time() -> None:
    rows = _rows(6)
    rows[3][0] = rows[2][0]  # repeated at line 5
    rows[5][0] = rows[4][0] - 1e-3
    with pytest.raises(ValueError, match="line 5 has t = 0.004 s after 0.004 s"):
        rg.read_csv_text(_csv(rows))
    rows = _rows(6)
    rows[4][0] += 0.01 * 0.002  # 1 % late: refused
    with pytest.raises(ValueError, match="uniformly sampled.*line 6"):
        rg.read_csv_text(_csv(rows))
    rows = _rows(6)
    rows[4][0] += 1e-5 * 0.002  # printing noise: accepted
    assert len(rg.read_csv_text(_csv(rows)).t) == 6
    assert trajectory.UNIFORM_TOL == 1e-3


def test_read_csv_reads_plain_and_gzip_and_refuses_what_it_cannot(tmp_path: Path) -> None:
    text = _csv(_rows())
    (tmp_path / "a.csv").write_text(text)
    (tmp_path / "a.csv.gz").write_bytes(gzip.compress(text.encode()))
    a, b = rg.read_csv(tmp_path / "a.csv"), rg.read_csv(tmp_path / "a.csv.gz")
    np.testing.assert_array_equal(a.x, b.x)
    (tmp_path / "bad.csv").write_bytes(b"\xff\xfe\x00")
    with pytest.raises(ValueError, match="cannot read trajectory file"):
        rg.read_csv(tmp_path / "bad.csv")
    with pytest.raises(ValueError, match="cannot read trajectory file"):
        rg.read_csv(tmp_path)
    with pytest.raises(ValueError, match=f"^{tmp_path / 'a.csv'}: "):
        rg.read_csv_text("x\n", source=str(tmp_path / "a.csv"))


@pytest.mark.parametrize("n", [0, 1, 2])
def test_trajectory_needs_three_samples_of_the_right_shapes(n: int) -> None:
    with pytest.raises(ValueError, match="N >= 3"):
        rg.Trajectory(t=np.zeros(n), x=np.zeros((n, 4)), u=np.zeros((n, 2)))


@pytest.mark.parametrize(
    "x, u", [((3, 3), (3, 2)), ((3, 4), (3, 1)), ((4, 4), (3, 2)), ((3, 4), (4, 2))]
)
def test_trajectory_refuses_mismatched_shapes(x: tuple, u: tuple) -> None:
    with pytest.raises(ValueError, match="trajectory needs"):
        rg.Trajectory(t=np.zeros(3), x=np.zeros(x), u=np.zeros(u))
    assert len(rg.Trajectory(t=np.zeros(3), x=np.zeros((3, 4)), u=np.zeros((3, 2))).t) == 3


# ------------------------------------------------------------------ the two layouts
def _sim_run(u: np.ndarray):
    from acrobot.simulate import Trajectory as Run

    n = len(u)
    return Run(t=0.01 * np.arange(n), x=np.full((n, 4), 0.1), u=u, params=PLANT)


def test_a_simulated_run_is_scored_as_their_record_with_a_passive_shoulder() -> None:
    run = _sim_run(np.array([1.0, -2.0, 3.0, 0.5]))
    rec = rg.Trajectory.from_run(run)
    assert rec.u.tolist() == [[0.0, 1.0], [0.0, -2.0], [0.0, 3.0], [0.0, 0.5]]
    assert rg.as_trajectory(rec) is rec
    np.testing.assert_array_equal(rg.as_trajectory(run).u, rec.u)
    assert rg.max_tau(run) == 3.0
    with pytest.raises(ValueError, match=r"one torque per sample \(N,\), got \(4, 2\)"):
        rg.Trajectory.from_run(_sim_run(np.ones((4, 2))))
    with pytest.raises(TypeError, match="got ndarray"):
        rg.as_trajectory(np.zeros((4, 4)))


def test_a_record_becomes_a_run_only_with_a_passive_shoulder() -> None:
    u = np.zeros((4, 2))
    u[:, 1] = [1.0, 2.0, 3.0, 4.0]
    rec = rg.Trajectory(t=0.01 * np.arange(4), x=np.zeros((4, 4)), u=u)
    run = rec.to_run(PLANT)
    assert run.u.tolist() == [1.0, 2.0, 3.0, 4.0] and run.params == PLANT
    u[-1, 0] = 1e-9  # one sample drives the shoulder
    with pytest.raises(ValueError, match="drives the shoulder"):
        rg.Trajectory(t=rec.t, x=rec.x, u=u).to_run(PLANT)


def test_a_swing_up_reached_at_the_second_to_last_sample_is_a_success() -> None:
    """The final up run may be sample N − 2 alone (their loop skips sample N − 1): the
    swing-up time is t_{N−2}, before the record's end, so it succeeded."""
    n = 8
    t = np.arange(n) * 0.5
    x = np.zeros((n, 4))
    x[:, 0] = np.pi
    x[n - 2, 0] = 0.0
    c = rg.criteria(PLANT, rg.Trajectory(t=t, x=x, u=np.zeros((n, 2))), t_final=t[-1])
    assert c.swingup_time == t[n - 2] and c.success == 1
