"""Physics of the plant: an independent Lagrangian, structural identities, derivatives."""

from __future__ import annotations

import numpy as np
import pytest

from acrobot import AcrobotParams, from_hanging, to_hanging
from acrobot import dynamics as dyn

from ._lagrangian import lagrangian_model

RIGID = AcrobotParams(lp=0.9, la=1.3, lcp=0.4, lca=0.7, mp=2.5, ma=1.5, Ip=0.21, Ia=0.17, g=9.7)
PARAMS = {
    "paper": AcrobotParams.paper(),
    "spong": AcrobotParams.spong(),
    "gymnasium": AcrobotParams.gymnasium(),
    "rigid": RIGID,
}


def random_states(n: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    q = rng.uniform(-np.pi, np.pi, size=(n, 2))
    dq = rng.uniform(-6.0, 6.0, size=(n, 2))
    return np.hstack([q, dq])


@pytest.mark.parametrize("name", ["paper", "rigid", "spong"])
def test_mass_and_bias_equal_sympy_lagrangian(name):
    m_fn, b_fn, _, _ = lagrangian_model()
    params = PARAMS[name]
    p = params.as_array()
    for x in random_states(120, seed=1):
        m_ref = m_fn(p, x[:2])
        b_ref = b_fn(p, x[:2], x[2:])
        m = dyn.mass_matrix(params, x[:2])
        b = dyn.bias(params, x[:2], x[2:])
        # Both are sums of O(1..100) terms in double precision: 1e-10 relative to the
        # largest entry leaves four orders of magnitude above rounding.
        np.testing.assert_allclose(m, m_ref, rtol=0, atol=1e-10 * np.abs(m_ref).max())
        np.testing.assert_allclose(b, b_ref, rtol=0, atol=1e-10 * max(np.abs(b_ref).max(), 1))


@pytest.mark.parametrize("name", list(PARAMS))
def test_mass_matrix_symmetric_positive_definite(name):
    params = PARAMS[name]
    for x in random_states(200, seed=2):
        m = dyn.mass_matrix(params, x[:2])
        assert m[0, 1] == m[1, 0]
        assert np.all(np.linalg.eigvalsh(m) > 0)


def _dmdq(params, q, eps=1e-6):
    """∂M/∂q_k by central differences, shape (2, 2, 2) [k, i, j]."""
    out = np.empty((2, 2, 2))
    for k in range(2):
        e = np.zeros(2)
        e[k] = eps
        out[k] = (dyn.mass_matrix(params, q + e) - dyn.mass_matrix(params, q - e)) / (2 * eps)
    return out


@pytest.mark.parametrize("name", ["paper", "rigid"])
def test_christoffel_coriolis_matches_bias_and_mdot_minus_2c_is_skew(name):
    params = PARAMS[name]
    for x in random_states(50, seed=3):
        q, dq = x[:2], x[2:]
        dm = _dmdq(params, q)
        c = np.zeros((2, 2))
        for i in range(2):
            for j in range(2):
                for k in range(2):
                    c[i, j] += 0.5 * (dm[k, i, j] + dm[j, i, k] - dm[i, j, k]) * dq[k]
        gvec = dyn.bias(params, q, np.zeros(2))
        # C q̇ + g(q) must be the bias; FD error of ∂M ~ eps² |M''| ~ 1e-11 relative.
        np.testing.assert_allclose(c @ dq + gvec, dyn.bias(params, q, dq), atol=1e-6)
        mdot = np.tensordot(dq, dm, axes=1)
        s = mdot - 2 * c
        np.testing.assert_allclose(s, -s.T, atol=1e-7)


def test_forward_dynamics_solves_manipulator_equation_with_tip_force():
    params = RIGID
    rng = np.random.default_rng(4)
    for x in random_states(50, seed=4):
        tau = rng.normal(scale=5.0)
        f = rng.normal(scale=3.0, size=2)
        xd = dyn.forward_dynamics(params, x, tau, f)
        m = dyn.mass_matrix(params, x[:2])
        lhs = m @ xd[2:] + dyn.bias(params, x[:2], x[2:])
        rhs = np.array([0.0, tau]) + dyn.tip_jacobian(params, x[:2]).T @ f
        np.testing.assert_allclose(lhs, rhs, atol=1e-10)
        np.testing.assert_array_equal(xd[:2], x[2:])


def test_tip_jacobian_is_derivative_of_tip_position_and_matches_sympy():
    _, _, _, tip_fn = lagrangian_model()
    params = RIGID
    eps = 1e-6
    for x in random_states(40, seed=5):
        q = x[:2]
        np.testing.assert_allclose(
            dyn.tip_position(params, q)[1], tip_fn(params.as_array(), q), atol=1e-12
        )
        j = dyn.tip_jacobian(params, q)
        for k in range(2):
            e = np.zeros(2)
            e[k] = eps
            fd = (dyn.tip_position(params, q + e)[1] - dyn.tip_position(params, q - e)[1]) / (
                2 * eps
            )
            # central differences: error ~ eps² l / 6 ~ 1e-12 m/rad
            np.testing.assert_allclose(j[:, k], fd, atol=1e-8)


@pytest.mark.parametrize("name", ["paper", "spong", "rigid", "damped"])
def test_linearisation_equals_finite_differences(name):
    # "damped": viscous friction enters A's rate block (the Coulomb term is not smooth at 0)
    params = RIGID.replace(damping_p=0.3, damping_a=0.2) if name == "damped" else PARAMS[name]
    a, b = dyn.linearize_upright(params)
    eps = 1e-6
    a_fd = np.empty((4, 4))
    for k in range(4):
        e = np.zeros(4)
        e[k] = eps
        a_fd[:, k] = (dyn.forward_dynamics(params, e) - dyn.forward_dynamics(params, -e)) / (
            2 * eps
        )
    b_fd = (dyn.forward_dynamics(params, np.zeros(4), eps) - dyn.forward_dynamics(
        params, np.zeros(4), -eps)) / (2 * eps)  # fmt: skip
    # the dynamics are smooth; FD truncation ~ eps² |f'''| ≪ 1e-6
    np.testing.assert_allclose(a, a_fd, atol=1e-6 * np.abs(a).max())
    np.testing.assert_allclose(b.ravel(), b_fd, atol=1e-6 * np.abs(b).max())


def test_energy_split_and_upright_potential(paper):
    x = np.array([0.3, -0.7, 1.1, -2.0])
    t = dyn.kinetic_energy(paper, x)
    v = dyn.potential_energy(paper, x)
    m = dyn.mass_matrix(paper, x[:2])
    assert t == pytest.approx(0.5 * x[2:] @ m @ x[2:], rel=1e-14)
    # at upright the potential is Σ m g y of the two point masses
    v0 = dyn.potential_energy(paper, np.zeros(4))
    assert v0 == pytest.approx(9.81 * (7 * 0.75 + 8 * 1.25), rel=1e-14)
    assert dyn.total_energy(paper, x) == pytest.approx(t + v, rel=1e-14)
    xs = random_states(5)
    assert dyn.total_energy(paper, xs).shape == (5,)


def test_hanging_convention_round_trip():
    xs = random_states(30, seed=6)
    back = from_hanging(to_hanging(xs))
    np.testing.assert_allclose(np.cos(back[:, 0]), np.cos(xs[:, 0]), atol=1e-12)
    np.testing.assert_allclose(np.sin(back[:, 0]), np.sin(xs[:, 0]), atol=1e-12)
    np.testing.assert_array_equal(back[:, 1:], xs[:, 1:])
    # hanging straight down is θ1 = 0 there and θp = ±π here
    assert abs(abs(from_hanging(np.zeros(4))[0]) - np.pi) < 1e-15


@pytest.mark.parametrize(
    "field,value", [("mp", -1.0), ("la", 0.0), ("Ip", -5.0), ("g", float("nan")), ("lp", "x")]
)
def test_params_validation_names_the_field(field, value):
    d = AcrobotParams.paper().to_dict()
    d[field] = value
    with pytest.raises(ValueError, match=field):
        AcrobotParams(**d)


def test_params_toml(tmp_path):
    f = tmp_path / "a.toml"
    f.write_text('preset = "paper"\nma = 9.0\n')
    p = AcrobotParams.from_toml(f)
    assert p.ma == 9.0 and p.lp == 0.75
    f.write_text("[acrobot]\n" + "\n".join(f"{k} = {v}" for k, v in RIGID.to_dict().items()))
    assert AcrobotParams.from_toml(f) == RIGID
    f.write_text("lp = [")
    with pytest.raises(ValueError, match="malformed TOML"):
        AcrobotParams.from_toml(f)
    f.write_text('preset = "paper"\nbogus = 1\n')
    with pytest.raises(ValueError, match="bogus"):
        AcrobotParams.from_toml(f)
    with pytest.raises(ValueError, match="not found"):
        AcrobotParams.from_toml(tmp_path / "missing.toml")
    with pytest.raises(ValueError, match="unknown preset"):
        AcrobotParams.preset("nope")


def test_joint_friction_enters_as_generalized_force_and_dissipates():
    fr = RIGID.replace(damping_p=0.3, damping_a=0.2, coulomb_p=0.05, coulomb_a=0.1)
    assert fr.has_friction and not RIGID.has_friction
    assert fr.as_array().shape == (9,) and fr.plant_array().shape == (13,)
    xs = random_states(30, seed=7)
    xs[:3, 2] = 0.0  # a joint at rest: sign(0) = 0, no Coulomb torque on it
    xs[2:5, 3] = 0.0
    for x in xs:
        d = dyn.forward_dynamics(fr, x)[2:] - dyn.forward_dynamics(RIGID, x)[2:]
        expect = -np.array([0.3 * x[2] + 0.05 * np.sign(x[2]), 0.2 * x[3] + 0.1 * np.sign(x[3])])
        np.testing.assert_allclose(dyn.mass_matrix(fr, x[:2]) @ d, expect, atol=1e-10)
    from acrobot import simulate

    tr = simulate(fr.replace(coulomb_p=0.0, coulomb_a=0.0), None, random_states(1)[0], 3.0)
    assert np.all(np.diff(tr.energy) < 1e-9)  # viscous damping only removes energy
    with pytest.raises(ValueError, match="damping_a"):
        RIGID.replace(damping_a=-1.0)


def test_a_nine_entry_parameter_array_is_the_plant_without_friction():
    """``p = as_array()`` (9,) has no friction entries; ``plant_array()`` (13,) has them."""
    fr = RIGID.replace(damping_p=0.3, damping_a=0.2, coulomb_p=0.05, coulomb_a=0.1)
    for x in random_states(10, seed=8):
        np.testing.assert_array_equal(
            dyn.forward_dynamics(fr.as_array(), x, 1.5), dyn.forward_dynamics(RIGID, x, 1.5)
        )
        np.testing.assert_array_equal(
            dyn.forward_dynamics(fr.plant_array(), x, 1.5), dyn.forward_dynamics(fr, x, 1.5)
        )


@pytest.mark.parametrize("name", ["paper", "rigid"])
def test_energies_equal_the_lagrangian_and_keep_their_shapes(name):
    """T = ½ q̇ᵀ M q̇ and V = g ms yc with the independent SymPy M and CoM; one state gives
    floats, N states give (N,) arrays."""
    m_fn, _, com_fn, _ = lagrangian_model()
    params = PARAMS[name]
    p = params.as_array()
    xs = random_states(30, seed=9)
    for x in xs:
        t_ref = 0.5 * x[2:] @ m_fn(p, x[:2]) @ x[2:]
        v_ref = params.g * (params.mp + params.ma) * com_fn(p, x[:2])[1]
        t = dyn.kinetic_energy(params, x)
        v = dyn.potential_energy(params, x)
        e = dyn.total_energy(params, x)
        assert all(type(y) is float for y in (t, v, e))
        assert t == pytest.approx(t_ref, rel=1e-12, abs=1e-12)
        assert v == pytest.approx(v_ref, rel=1e-12, abs=1e-12)
        assert e == pytest.approx(t_ref + v_ref, rel=1e-12, abs=1e-12)
    for f in (dyn.kinetic_energy, dyn.potential_energy, dyn.total_energy):
        batch = f(params, xs)
        assert batch.shape == (30,)
        np.testing.assert_array_equal(batch, [f(params, x) for x in xs])


def test_power_balance_along_the_flow():
    """dE/dt along ẋ = f(x) is the power of the inputs less the friction's,
    τp θ̇p + τa θ̇a + F · v_tip − Σ (d θ̇² + c |θ̇|), with v_tip from finite differences of the
    tip position: the energy and the equations of motion agree term by term."""
    fr = RIGID.replace(damping_p=0.3, damping_a=0.2, coulomb_p=0.05, coulomb_a=0.1)
    p = fr.plant_array()
    rng = np.random.default_rng(10)
    eps = 1e-6
    for x in random_states(30, seed=10):
        tau_p, tau_a = rng.normal(scale=3.0, size=2)
        f = rng.normal(scale=3.0, size=2)
        ddp, dda = dyn.accel_tq_jit(p, x[0], x[1], x[2], x[3], tau_p, tau_a, f[0], f[1])
        xd = np.array([x[2], x[3], ddp, dda])
        de = (dyn.total_energy(fr, x + eps * xd) - dyn.total_energy(fr, x - eps * xd)) / (2 * eps)
        tip = [dyn.tip_position(fr, x[:2] + s * eps * x[2:])[1] for s in (1.0, -1.0)]
        v_tip = (tip[0] - tip[1]) / (2 * eps)
        friction = 0.3 * x[2] ** 2 + 0.05 * abs(x[2]) + 0.2 * x[3] ** 2 + 0.1 * abs(x[3])
        power = tau_p * x[2] + tau_a * x[3] + f @ v_tip - friction
        # central differences: truncation ~ eps² × (third derivative), far below 1e-6 W here
        # (E ~ 10..100 J, rates up to ~100/s); rounding ~ 1e-16 E / eps ~ 1e-8 W
        assert de == pytest.approx(power, abs=1e-5 * max(1.0, abs(power)))


def test_without_a_torque_the_plant_is_passive_and_conserves_energy():
    """``forward_dynamics(params, x)``: no elbow torque, no force; without friction the
    energy is constant along the flow (dE/dt by central differences)."""
    eps = 1e-6
    for x in random_states(10, seed=11):
        xd = dyn.forward_dynamics(RIGID, x)
        de = (dyn.total_energy(RIGID, x + eps * xd) - dyn.total_energy(RIGID, x - eps * xd)) / (
            2 * eps
        )
        assert abs(de) < 1e-5 * max(1.0, np.abs(xd).max() ** 2)
