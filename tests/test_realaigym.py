"""RealAIGym: their plant, their criteria and scores, recomputed from their published data.

The data under ``tests/data/realaigym/`` are RealAIGym's own (README there: source
repository, paths, commits). The published leaderboard rows are recomputed from the
published trajectories and must match every printed digit; the full-precision criteria in
their ``scores.csv`` to rounding of the last bits (their reader, pandas, parses decimals
to within an ulp, Python's ``float`` exactly).
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np
import pytest

from acrobot.analysis import realaigym as rg
from acrobot.dynamics import mass_matrix, potential_energy, tip_position
from acrobot.params import AcrobotParams

DATA = Path(__file__).parent / "data" / "realaigym"
#: (file prefix, leaderboard version, entry folder name in their leaderboard CSV)
ENTRIES = [
    ("simulation_ilqr_tvlqr", "v1", "ilqr_tvlqr"),
    ("simulation_pflcol_lqr", "v1", "pflcol_lqr"),
    ("simulation_v2_ilqr_tvlqr", "v2", "ilqr_tvlqr"),
]
#: Columns of their full-precision ``scores.csv`` -> our criterion names.
SCORE_COLS = {
    "Swingup Success": "success",
    "Swingup Time [s]": "swingup_time",
    "Energy [J]": "energy",
    "Max. Torque [Nm]": "max_tau",
    "Integrated Torque [Nms]": "integ_tau",
    "Torque Cost[N²m²]": "tau_cost",
    "Torque Smoothness [Nm]": "tau_smoothness",
    "Velocity Cost [m²/s²]": "velocity_cost",
}


def _traj(prefix: str) -> rg.Trajectory:
    return rg.read_csv(DATA / f"{prefix}_sim_swingup.csv.gz")


@pytest.mark.parametrize("prefix, version, entry", ENTRIES)
def test_published_table_row_recomputed(prefix, version, entry):
    """Every printed cell of the entry's leaderboard row, from the trajectory alone."""
    c = rg.criteria(AcrobotParams.realaigym(version), _traj(prefix))
    text = (DATA / f"acrobot_simulation_performance_leaderboard_{version}.csv").read_text()
    (row,) = [r for r in rg.read_leaderboard(text) if r["entry"] == entry]
    header = rg.table_header(version)
    assert [row[h] for h in header] == rg.table_row(c, version)


@pytest.mark.parametrize("prefix, version, entry", ENTRIES)
def test_full_precision_scores(prefix, version, entry):
    c = rg.criteria(AcrobotParams.realaigym(version), _traj(prefix))
    with open(DATA / f"{prefix}_scores.csv", newline="") as f:
        (theirs,) = list(csv.DictReader(f))
    for col, val in theirs.items():
        ours = (
            rg.real_ai_score(c, version) if col == "RealAI Score" else getattr(c, SCORE_COLS[col])
        )
        assert ours == pytest.approx(float(val), rel=1e-12, abs=1e-15), col


def test_v2_formula_has_pi():
    """Their v2 code uses tanh(π w c / n); the Markdown page's tanh(c / n) would not give the
    published 0.504."""
    c = rg.criteria(AcrobotParams.realaigym("v2"), _traj("simulation_v2_ilqr_tvlqr"))
    assert round(rg.real_ai_score(c, "v2"), 3) == 0.504
    spec = rg.SCORES["v2"]
    no_pi = 1 - np.mean([np.tanh(getattr(c, k) / spec.normalize[k])
                         for k in spec.weights if spec.weights[k]])  # fmt: skip
    assert round(float(no_pi), 3) != 0.504


def test_swingup_time_rule():
    """Up must hold until sample N-2 (their loop skips the last sample); a fall resets it."""
    p = AcrobotParams.realaigym()
    n = 11
    t = np.arange(n) * 1.0
    x = np.zeros((n, 4))
    x[:3, 0] = -math.pi  # hanging for samples 0-2, then up
    x[6, 0] = -math.pi  # falls at sample 6
    x[-1, 0] = -math.pi  # down at the last sample: ignored by their rule
    traj = rg.Trajectory(t=t, x=x, u=np.zeros((n, 2)))
    assert rg.swingup_time(p, traj, t_final=10.0) == 7.0
    c = rg.criteria(p, traj)
    assert c.success == 1
    assert c.uptime == 6.0  # samples 3, 4, 5, 7, 8, 9 (dt = 1 each)
    assert c.number_of_swingups == 2  # rising edges at t = 3 and 7, more than 1 s apart
    x[8, 0] = -math.pi  # now sample 9 is the only up one of the final run
    traj = rg.Trajectory(t=t, x=x, u=np.zeros((n, 2)))
    assert rg.swingup_time(p, traj, t_final=10.0) == 9.0
    x[9, 0] = -math.pi
    traj = rg.Trajectory(t=t, x=x, u=np.zeros((n, 2)))
    assert rg.criteria(p, traj).success == 0
    assert rg.real_ai_score(rg.criteria(p, traj), "v1") == 0.0
    short = rg.Trajectory(t=t * 0.5, x=x, u=np.zeros((n, 2)))
    assert rg.swingup_time(p, short, t_final=10.0) == math.inf


@pytest.mark.parametrize("version", ["v1", "v2"])
def test_preset_against_their_equations(version):
    """Their mass matrix (I about the joints), gravity and kinematics, written out from
    ``double_pendulum.model.plant`` with their yml values, in their angles q = θ + (π, 0)."""
    m1, m2, r2, i1, i2 = {
        "v1": (0.6416937799349799, 0.563935954099688, 0.3212669909674605,
               0.02671076499939512, 0.053878129629650884),
        "v2": (0.5234602302310271, 0.6255677234174437, 0.25569305436052964,
               0.031887199591513114, 0.05086984812807257),
    }[version]  # fmt: skip
    l1, l2, r1, g = 0.2, 0.3, 0.2, 9.81
    p = AcrobotParams.realaigym(version)
    rng = np.random.default_rng(9)
    for q1, q2 in rng.uniform(-4, 4, (20, 2)):
        th = (q1 - math.pi, q2)
        c2 = math.cos(q2)
        m_theirs = np.array(
            [[i1 + i2 + m2 * l1**2 + 2 * m2 * l1 * r2 * c2, i2 + m2 * l1 * r2 * c2],
             [i2 + m2 * l1 * r2 * c2, i2]]
        )  # fmt: skip
        np.testing.assert_allclose(mass_matrix(p, th), m_theirs, rtol=1e-13)
        pot = -m1 * g * r1 * math.cos(q1) - m2 * g * (l1 * math.cos(q1) + r2 * math.cos(q1 + q2))
        assert potential_energy(p, np.array([*th, 0, 0])) == pytest.approx(pot, rel=1e-12)
        tip = (
            l1 * math.sin(q1) + l2 * math.sin(q1 + q2),
            -l1 * math.cos(q1) - l2 * math.cos(q1 + q2),
        )
        np.testing.assert_allclose(tip_position(p, th)[1], tip, atol=1e-15)
    assert AcrobotParams.preset("realaigym") == AcrobotParams.realaigym("v1")
    assert AcrobotParams.preset("realaigym-v2") == AcrobotParams.realaigym("v2")


def test_preset_v1_negative_inertia_kept_and_invalid_rejected(realaigym_v1):
    assert realaigym_v1.Ia == pytest.approx(
        0.053878129629650884 - 0.563935954099688 * 0.3212669909674605**2
    )
    assert realaigym_v1.Ia < 0
    with pytest.raises(ValueError, match="positive definite"):
        realaigym_v1.replace(Ia=-realaigym_v1.ma * realaigym_v1.lca**2)
    with pytest.raises(ValueError, match="unknown RealAIGym version"):
        AcrobotParams.realaigym("v9")


@pytest.mark.parametrize("prefix, version, entry", ENTRIES)
def test_replay_follows_their_record(prefix, version, entry):
    """Our plant, driven by their recorded torques, follows their recorded states: same
    plant, conventions and integrator (RK4, torque held, dt = 2 ms) to round-off."""
    rep = rg.replay(AcrobotParams.realaigym(version), _traj(prefix), t_final=2.0)
    assert rep.pairing == ("end" if version == "v1" else "start")
    assert rep.max_error(1.0) < 1e-11
    assert rep.max_error(2.0) < 1e-9


def test_csv_round_trip(tmp_path):
    traj = _traj("simulation_ilqr_tvlqr")
    text = rg.to_csv_text(traj)
    back = rg.read_csv_text(text)
    np.testing.assert_allclose(back.x, traj.x, rtol=0, atol=1e-15)
    np.testing.assert_array_equal(back.u, traj.u)
    with pytest.raises(ValueError, match="no 'time' column"):
        rg.read_csv_text("a,b\n1,2\n")
    with pytest.raises(ValueError, match="not found"):
        rg.read_csv(tmp_path / "missing.csv")


@pytest.mark.parametrize(
    "version, name",
    [
        ("v1", "acrobot_simulation_performance_leaderboard_v1"),
        ("v2", "acrobot_simulation_performance_leaderboard_v2"),
        ("v3", "ICRA_2025_acrobot_simulation_results"),
    ],
)
def test_published_tables_are_their_csv(version, name):
    rows = rg.read_leaderboard((DATA / f"{name}.csv").read_text())
    header = rg.table_header(version)
    want = tuple(
        (r["Controller"], r["entry"], r["Username"], tuple(r[h] for h in header)) for r in rows
    )
    source, published = rg.PUBLISHED[version]
    assert published == want
    assert source.endswith(f"{name}.csv")
