"""acrobot.dynamics and acrobot.simulate against an independent engine, MuJoCo.

MuJoCo needs positive inertias, so :func:`acrobot.mujoco.mjcf` gives the paper's point
masses ``Ip = Ia = EPS_INERTIA = 1e-9`` kg m^2. Where a tolerance is tighter than the effect
of that (about 5e-8 rad after 1 s of large passive motion), the project's model is given
the same tiny inertias (``_as_in_mujoco``) so that the comparison sees only the engines.
"""

from __future__ import annotations

import sys

import numpy as np
import pytest

from acrobot import AcrobotParams, ComSip, simulate
from acrobot.dynamics import bias, mass_matrix, tip_position, total_energy
from acrobot.mujoco import EPS_INERTIA, MujocoNotInstalled, mjcf
from acrobot.mujoco import simulate as mj_simulate

mujoco = pytest.importorskip("mujoco")

DT = 1e-4  # [s], the step of both engines
# Large passive motion: θp = 30°, θa = -60°, both rates 1 rad/s.
X0 = np.array([np.radians(30.0), np.radians(-60.0), 1.0, 1.0])
PRESETS = ["paper", "spong"]


def _as_in_mujoco(params: AcrobotParams) -> AcrobotParams:
    """The project's model with the inertias MuJoCo is given (>= EPS_INERTIA)."""
    return params.replace(Ip=max(params.Ip, EPS_INERTIA), Ia=max(params.Ia, EPS_INERTIA))


def _model(params: AcrobotParams, xml: str | None = None):
    m = mujoco.MjModel.from_xml_string(mjcf(params) if xml is None else xml)
    return m, mujoco.MjData(m)


def _full_mass(m, d, out: np.ndarray) -> None:
    """Dense mass matrix into ``out``; older MuJoCo: mj_fullM(m, dst, qM)."""
    if hasattr(d, "qM"):
        mujoco.mj_fullM(m, out, d.qM)
    else:
        mujoco.mj_fullM(m, d, out)


def _random_states(n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return np.column_stack(
        [rng.uniform(-np.pi, np.pi, (n, 2)), rng.uniform(-5.0, 5.0, (n, 2))]
    )  # angles over the whole circle [rad], rates [rad/s]


# ------------------------------------------------------------------- the model itself
@pytest.mark.parametrize("name", ["paper", "spong", "gymnasium"])
def test_sites_follow_our_kinematics_and_hinge_sign(name):
    """Elbow and tip of the MJCF sit where tip_position puts them, with MuJoCo's joint
    angles equal to (θp, θa) (hinges about -y); with hinges about +y (the other choice noted in
    docs/reading.md) the same picture needs joint angles -(θp, θa)."""
    params = AcrobotParams.preset(name)
    xml = mjcf(params)
    m, d = _model(params, xml)
    m_plus, d_plus = _model(params, xml.replace('axis="0.0 -1.0 0.0"', 'axis="0.0 1.0 0.0"'))
    assert m_plus.jnt_axis[0, 1] == 1.0  # the replacement took effect
    for x in _random_states(20, seed=1):
        want = tip_position(params, x[:2])  # rows elbow, tip; columns (x, y)
        for mm, dd, q in ((m, d, x[:2]), (m_plus, d_plus, -x[:2])):
            dd.qpos[:] = q
            mujoco.mj_kinematics(mm, dd)
            for row, site in enumerate(("elbow", "tip")):
                pos = dd.site(site).xpos
                # exact geometry evaluated in two orders: a few ulps of a metre
                np.testing.assert_allclose(pos[[0, 2]], want[row], rtol=0, atol=1e-12)
                assert abs(pos[1]) < 1e-15  # planar: nothing leaves MuJoCo's x-z plane
    assert m.body("proximal").mass[0] == params.mp and m.body("distal").mass[0] == params.ma


@pytest.mark.parametrize("name", PRESETS)
def test_mass_matrix_bias_and_energy_at_random_states(name):
    """MuJoCo's M (mj_fullM), bias qfrc_bias and energy (energy flag) equal eq. (1) and
    total_energy at 100 random states, for the model with MuJoCo's inertias."""
    params = _as_in_mujoco(AcrobotParams.preset(name))
    m, d = _model(params)
    assert m.opt.enableflags & mujoco.mjtEnableBit.mjENBL_ENERGY
    full = np.zeros((2, 2))
    for x in _random_states(100, seed=2):
        d.qpos[:] = x[:2]
        d.qvel[:] = x[2:]
        mujoco.mj_forward(m, d)
        _full_mass(m, d, full)
        scale_m = np.abs(mass_matrix(params, x[:2])).max()
        # same quantity by two algorithms (CRB vs closed form): roundoff, 1e-13 relative
        np.testing.assert_allclose(full, mass_matrix(params, x[:2]), rtol=0, atol=1e-13 * scale_m)
        b = bias(params, x[:2], x[2:])
        np.testing.assert_allclose(d.qfrc_bias, b, rtol=0, atol=1e-12 * (1 + np.abs(b).max()))
        e = total_energy(params, x)
        # d.energy = (potential, kinetic); both zero references at the base height
        assert abs(d.energy.sum() - e) < 1e-12 * (1 + abs(e))


# ---------------------------------------------------------------------- trajectories
@pytest.mark.parametrize("name", PRESETS)
def test_passive_motion_agrees_after_1s(name):
    params = AcrobotParams.preset(name)
    mj = mj_simulate(params, None, X0, 1.0, dt=DT)
    ours = simulate(params, None, X0, 1.0, dt=DT, method="rk4")
    assert mj.info["engine"] == "mujoco" and mj.x.shape == ours.x.shape
    np.testing.assert_array_equal(mj.t, ours.t)
    # The requirement of issue 5: 1e-6 after 1 s at 0.1 ms. The only model difference is the
    # 1e-9 kg m^2 inertia MuJoCo gives point masses (measured effect 5e-8 for the paper).
    assert np.abs(mj.x - ours.x).max() < 1e-6
    # With that inertia given to our model too, both engines run the same RK4 on the same
    # ODE: only floating-point order differs (1e4 steps of ~1e-16, amplified by the motion;
    # measured 2e-14), so 1e-10 leaves a wide margin and still proves the same integrator.
    same = simulate(_as_in_mujoco(params), None, X0, 1.0, dt=DT, method="rk4")
    assert np.abs(mj.x - same.x).max() < 1e-10
    # MuJoCo's own energy along its run: RK4 at 0.1 ms conserves it to ~1e-12 relative
    # over 1 s (h^4 truncation); 1e-9 relative is a clear margin.
    m, d = _model(params)
    e = np.empty(mj.x.shape[0])
    for k, x in enumerate(mj.x):
        d.qpos[:], d.qvel[:] = x[:2], x[2:]
        mujoco.mj_forward(m, d)  # fills d.energy (energy flag of the MJCF)
        e[k] = d.energy.sum()
    scale = 1.0 + np.abs(total_energy(params, mj.x)).max()
    assert np.ptp(e) < 1e-9 * scale
    np.testing.assert_allclose(e, total_energy(_as_in_mujoco(params), mj.x), atol=1e-12 * scale)


def test_elbow_motor_sign_and_record_every(spong_plant):
    """A state-dependent torque, same on both engines: the motor's gear is +1 in our sign."""

    def ctrl(t, x):
        return 3.0 - 2.0 * x[1] - 0.5 * x[3] + np.sin(7.0 * t)

    mj = mj_simulate(spong_plant, ctrl, X0, 0.5, dt=DT)
    ours = simulate(spong_plant, ctrl, X0, 0.5, dt=DT, method="rk4", zoh=True)
    # same zero-order-hold RK4 on the same ODE: roundoff only (see the passive test)
    assert np.abs(mj.x - ours.x).max() < 1e-10
    np.testing.assert_allclose(mj.u, ours.u, rtol=0, atol=1e-9)
    flipped = mj_simulate(spong_plant, lambda t, x: -ctrl(t, x), X0, 0.5, dt=DT)
    assert np.abs(flipped.x - ours.x).max() > 1e-2  # the torque matters at this size
    sub = mj_simulate(spong_plant, ctrl, X0, 0.5, dt=DT, record_every=10)
    np.testing.assert_array_equal(sub.x, mj.x[::10])
    np.testing.assert_array_equal(sub.t, mj.t[::10])


@pytest.mark.parametrize("name", PRESETS)
def test_tip_push_agrees_with_exact_integration(name):
    """A tip force over a window inside the run. The reference is acrobot.simulate's
    adaptive method, which integrates the continuous system and restarts at the window's
    edges. Windows on the step grid, and off it (MuJoCo splits the step at an edge)."""
    params = _as_in_mujoco(AcrobotParams.preset(name))
    # edges written as k * dt, exactly the grid values acrobot.simulate uses
    on_grid = (5.0, -3.0, 2000 * DT, 7000 * DT)
    off_grid = (5.0, -3.0, 4001 * (DT / 2), 14001 * (DT / 2))
    for push, ref_dt, stride in ((on_grid, DT, 1), (off_grid, DT / 2, 2)):
        mj = mj_simulate(params, None, X0, 1.0, dt=DT, push=push)
        ref = simulate(params, None, X0, 1.0, dt=ref_dt, method="adaptive", push=push,
                       rtol=1e-12, atol=1e-12)  # fmt: skip
        assert mj.info["push"] == list(push)
        # DOP853 at 1e-12 tolerances: ~1e-10 (measured 2e-10 vs MuJoCo); RK4 at 0.1 ms is
        # converged far below that. A push misplaced by one step gives 1e-4 to 1e-2.
        assert np.abs(mj.x - ref.x[::stride]).max() < 1e-8
    free = mj_simulate(params, None, X0, 1.0, dt=DT)
    assert np.abs(free.x - mj.x).max() > 0.1  # the push does move the Acrobot


def test_fig3_outcome_is_the_same_on_both_engines(paper):
    """Fig. 3: ComSip(paper, (900, 900, 350, -900), literal) from θp = 10°, θa = -35° at
    rest over 10 s. docs/reading.md (defect 14): θs stays within about 2° of upright and rs keeps
    oscillating. Both engines must give that outcome, with the same ranges."""
    ctrl = ComSip(paper, (900.0, 900.0, 350.0, -900.0), "literal")
    x0 = np.array([np.radians(10.0), np.radians(-35.0), 0.0, 0.0])
    mj = mj_simulate(paper, ctrl, x0, 10.0, dt=DT)
    ours = simulate(paper, ctrl, x0, 10.0, dt=DT, method="rk4")
    first = mj.t <= 1.0
    # as the passive case: the 1e-9 inertia is the only difference (measured 1.3e-8)
    assert np.abs(mj.x[first] - ours.x[first]).max() < 1e-6
    ranges = []
    for tr in (mj, ours):
        s = tr.sip[tr.t >= 8.0]  # the last 2 s
        ths, rs = s[:, 0], s[:, 1]
        assert np.all(np.isfinite(s))
        assert np.abs(ths).max() < np.radians(5.0)  # "within a few degrees" of upright
        assert np.ptp(rs) > 0.1  # still oscillating: not settled to rdes
        ranges.append([ths.min(), ths.max(), rs.min(), rs.max()])
    # The loop is not chaotic here: the two runs stay within ~4e-7 of each other over the
    # 10 s, and a range differs by at most the pointwise difference of θs or rs (each <=
    # (lp + la) x the state difference). 1e-5 [rad, m] keeps margin for roundoff and is
    # 1e4 times below the oscillation of rs (~0.3 m).
    np.testing.assert_allclose(ranges[0], ranges[1], rtol=0, atol=1e-5)


@pytest.mark.parametrize("name", PRESETS)
def test_viscous_damping_agrees_after_1s(name):
    """Joint damping of the plant is MuJoCo's hinge ``damping``: the same ODE on both."""
    params = AcrobotParams.preset(name).replace(damping_p=0.3, damping_a=0.5)
    m, _ = _model(params)
    np.testing.assert_array_equal(m.dof_damping, [params.damping_p, params.damping_a])
    np.testing.assert_array_equal(m.dof_frictionloss, [0.0, 0.0])
    mj = mj_simulate(params, None, X0, 1.0, dt=DT)
    ours = simulate(params, None, X0, 1.0, dt=DT, method="rk4")
    # the requirement: 1e-6 after 1 s at 0.1 ms; as in the passive test only the 1e-9
    # inertia of point masses differs (measured 4e-8 for the paper, roundoff for Spong's)
    assert np.abs(mj.x - ours.x).max() < 1e-6
    # RK4 treats MuJoCo's damping explicitly in every stage, like ours: with equal inertias
    # roundoff only (measured 1.4e-14), as in the passive test
    same = simulate(_as_in_mujoco(params), None, X0, 1.0, dt=DT, method="rk4")
    assert np.abs(mj.x - same.x).max() < 1e-10
    undamped = simulate(params.replace(damping_p=0.0, damping_a=0.0), None, X0, 1.0, dt=DT)
    assert np.abs(undamped.x - ours.x).max() > 0.1  # the damping does act (measured ~3.7)


def test_coulomb_friction_is_refused_or_approximated(spong_plant):
    """No exact MuJoCo model of -c sign(θ̇): refused by default; frictionloss on request."""
    params = spong_plant.replace(coulomb_p=0.2, coulomb_a=0.2)
    with pytest.raises(ValueError, match="Coulomb"):
        mjcf(params)
    with pytest.raises(ValueError, match="Coulomb"):
        mj_simulate(params, None, X0, 1.0)
    with pytest.raises(ValueError, match="coulomb must be one of"):
        mjcf(spong_plant, coulomb="exact")
    m = mujoco.MjModel.from_xml_string(mjcf(params, coulomb="frictionloss"))
    np.testing.assert_array_equal(m.dof_frictionloss, [params.coulomb_p, params.coulomb_a])
    mj = mj_simulate(params, None, X0, 1.0, dt=DT, coulomb="frictionloss")
    assert mj.info["coulomb"] == "frictionloss"
    ours = simulate(params, None, X0, 1.0, dt=DT, method="rk4")
    frictionless = simulate(spong_plant, None, X0, 1.0, dt=DT, method="rk4")
    effect = np.abs(ours.x - frictionless.x).max()  # what the friction does (measured 0.77)
    # an approximation, not the same model: it must capture most of the friction's effect
    # (measured error 0.044, 6 % of the effect; a missing friction would be 100 %)
    assert np.abs(mj.x - ours.x).max() < 0.25 * effect


# ------------------------------------------------------------------------- bad input
def test_bad_input_and_missing_mujoco(paper, monkeypatch):
    with pytest.raises(ValueError, match="x0"):
        mj_simulate(paper, None, [0.0, 0.0], 1.0)
    with pytest.raises(ValueError, match="dt"):
        mj_simulate(paper, None, X0, 1.0, dt=0.0)
    with pytest.raises(ValueError, match="record_every"):
        mj_simulate(paper, None, X0, 1.0, record_every=0)
    with pytest.raises(ValueError, match="timestep"):
        mjcf(paper, timestep=-1.0)
    monkeypatch.setitem(sys.modules, "mujoco", None)  # `import mujoco` now fails
    with pytest.raises(MujocoNotInstalled, match=r"pip install 'acrobot\[mujoco\]'") as e:
        mj_simulate(paper, None, X0, 1.0)
    assert isinstance(e.value, ImportError) and "\n" not in str(e.value)
    assert "<mujoco" in mjcf(paper)  # writing the model does not need MuJoCo


@pytest.mark.parametrize("period", [1, 4])
def test_a_stateful_controller_is_reset_and_runs_at_its_period(paper, period):
    """A controller that counts its own updates (tests/test_stateful.py) replayed twice on
    MuJoCo with the same object: each run starts from its state0 (the second run's torques
    are the first's) and updates at the steps 0, k, 2k, ... with the torque held between,
    as in this package's simulate."""
    from tests.test_stateful import SCALE, _counter

    c = _counter(period)
    n = 60
    first = mj_simulate(paper, c, X0, n * 1e-3, dt=1e-3)
    second = mj_simulate(paper, c, X0, n * 1e-3, dt=1e-3)
    count = np.arange(n + 1) // period + 1  # updates so far at each sample
    assert np.array_equal(first.u, SCALE * count) and np.array_equal(second.u, first.u)
    assert np.array_equal(c.state, [n // period + 1])
    ours = simulate(paper, c, X0, n * 1e-3, 1e-3)
    assert np.array_equal(ours.u, first.u)
    assert first.info.get("control_period", 1) == period
