"""The Gymnasium environment ``acrobot/Balance-v0`` (:mod:`acrobot.gym`)."""

from __future__ import annotations

import importlib
import json
import math
import subprocess
import sys
import warnings

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium")

from gymnasium.utils.env_checker import check_env  # noqa: E402

import acrobot.gym as agym  # noqa: E402
from acrobot import LQR, ConvergenceCriterion, simulate  # noqa: E402
from acrobot.dynamics import linearize_upright  # noqa: E402
from acrobot.extras import MissingExtra  # noqa: E402


def _angles(obs: np.ndarray) -> np.ndarray:
    """The state (θp, θa, θ̇p, θ̇a) reconstructed from an observation with atan2."""
    return np.array(
        [math.atan2(obs[1], obs[0]), math.atan2(obs[3], obs[2]), obs[4], obs[5]], dtype=float
    )


def _rollout(env, seed: int, n: int, actions=None):
    """Observations, rewards, true states and flags of up to ``n`` steps under random actions
    (seeded with ``seed``) or the given action sequence."""
    obs, info = env.reset(seed=seed)
    env.action_space.seed(seed)
    out = {"obs": [obs], "rew": [], "state": [info["state"]], "term": []}
    for k in range(n):
        a = env.action_space.sample() if actions is None else actions[k]
        obs, r, term, trunc, info = env.step(a)
        out["obs"].append(obs)
        out["rew"].append(r)
        out["state"].append(info["state"])
        out["term"].append(term)
        if term or trunc:
            break
    return {k: np.array(v) for k, v in out.items()}


# ------------------------------------------------------------------ API and registration
def test_check_env_passes():
    env = gymnasium.make(agym.ENV_ID, render_mode="rgb_array")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped)
    # The only warning allowed: Gymnasium's advice to normalise the action box to [-1, 1];
    # the action is a torque in N m by design (the brief asks for Box(±torque_limit)).
    rest = [str(w.message) for w in caught if "symmetric and normalized" not in str(w.message)]
    assert rest == []
    env.close()


def test_spaces():
    env = agym.BalanceEnv(torque_limit=150.0)
    assert env.action_space.dtype == np.float32 and env.action_space.shape == (1,)
    assert env.action_space.low[0] == -150.0 and env.action_space.high[0] == 150.0
    assert env.observation_space.dtype == np.float32 and env.observation_space.shape == (6,)
    np.testing.assert_array_equal(env.observation_space.high[:4], 1.0)
    np.testing.assert_array_equal(env.observation_space.high[4:], agym.MAX_RATE)
    obs, _ = env.reset(seed=0)
    assert obs.dtype == np.float32 and env.observation_space.contains(obs)


def test_register_envs_is_idempotent():
    spec = gymnasium.envs.registry[agym.ENV_ID]
    assert spec.entry_point == "acrobot.gym:BalanceEnv"
    assert spec.max_episode_steps == agym.MAX_EPISODE_STEPS
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        agym.register_envs()
        agym.register_envs()
    assert caught == [] and gymnasium.envs.registry[agym.ENV_ID] is spec
    del gymnasium.envs.registry[agym.ENV_ID]
    try:
        agym.register_envs()  # registers again once removed
        assert gymnasium.envs.registry[agym.ENV_ID].entry_point == "acrobot.gym:BalanceEnv"
    finally:
        gymnasium.envs.registry[agym.ENV_ID] = spec


def test_make_after_import():
    env = gymnasium.make(agym.ENV_ID, init_noise=0.0)
    obs, info = env.reset(seed=0)
    np.testing.assert_array_equal(info["state"], np.zeros(4))
    assert isinstance(env.unwrapped, agym.BalanceEnv)
    env.close()


_FRESH = """
import json, sys, importlib.metadata as md
import gymnasium
out = {"preloaded": "acrobot.gym" in sys.modules}
eps = [ep for ep in md.entry_points(group="gymnasium.envs") if ep.name == "acrobot"]
out["entry_points"] = [ep.value for ep in eps]
out["plugin_loader"] = hasattr(gymnasium.envs.registration, "load_plugin_envs")
# Gymnasium < 1.0 runs the entry point at import; >= 1.0 dropped plugins and takes a
# module-qualified id instead
env_id = "acrobot/Balance-v0" if out["plugin_loader"] else "acrobot.gym:acrobot/Balance-v0"
env = gymnasium.make(env_id)
obs, info = env.reset(seed=1)
out["obs_shape"] = list(obs.shape)
out["step_ok"] = len(env.step(env.action_space.sample())) == 5
# what the plugin loader calls: the entry point's function, after which the plain id works
fn = eps[0].load()
import acrobot.gym
out["entry_is_register_envs"] = fn is acrobot.gym.register_envs
fn()
out["plain_make"] = type(gymnasium.make("acrobot/Balance-v0").unwrapped).__name__
print(json.dumps(out))
"""


def test_make_in_fresh_process_via_entry_point():
    res = subprocess.run(
        [sys.executable, "-c", _FRESH], capture_output=True, text=True, timeout=120
    )
    assert res.returncode == 0, res.stderr
    out = json.loads(res.stdout.strip().splitlines()[-1])
    assert out["preloaded"] is False
    assert out["entry_points"] == ["acrobot.gym:register_envs"]
    assert out["obs_shape"] == [6] and out["step_ok"]
    assert out["entry_is_register_envs"] and out["plain_make"] == "BalanceEnv"


def test_import_without_gymnasium_names_the_extra(monkeypatch):
    monkeypatch.setitem(sys.modules, "gymnasium", None)  # makes `import gymnasium` fail
    monkeypatch.delitem(sys.modules, "acrobot.gym")
    with pytest.raises(ImportError) as err:
        importlib.import_module("acrobot.gym")
    assert isinstance(err.value, MissingExtra)
    assert str(err.value) == "acrobot.gym needs gymnasium: pip install 'acrobot[gym]'"


@pytest.mark.parametrize(
    "kwargs",
    [
        {"torque_limit": 0.0},
        {"dt": -1e-3},
        {"frame_skip": 0},
        {"frame_skip": 2.5},
        {"init_noise": -1.0},
        {"obs_noise_std": float("nan")},
        {"delay_steps": -1},
        {"reward_torque_weight": -0.1},
        {"terminate_deg": 200.0},
        {"render_mode": "human"},
        {"params": 3},
        {"params": "nope"},
    ],
)
def test_bad_arguments_are_rejected(kwargs):
    with pytest.raises(ValueError):
        agym.BalanceEnv(**kwargs)


def test_bad_reset_options_and_actions_are_rejected():
    env = agym.BalanceEnv()
    with pytest.raises(ValueError):
        env.reset(options={"sate": np.zeros(4)})
    with pytest.raises(ValueError):
        env.reset(options={"state": np.zeros(3)})
    env.reset(seed=0)
    with pytest.raises(ValueError):
        env.step(np.array([np.nan], dtype=np.float32))


# ------------------------------------------------------------------ physics
def test_step_matches_simulate_bit_for_bit(paper):
    # the env's compiled RK4 performs simulate()'s operations in the same order, in IEEE
    # double precision with fastmath off, so the states must be identical, not just close
    env = agym.BalanceEnv(dt=1e-3, frame_skip=10)
    rng = np.random.default_rng(3)
    for _ in range(5):
        x0 = np.concatenate([rng.uniform(-0.5, 0.5, 2), rng.uniform(-2.0, 2.0, 2)])
        tau = float(np.float32(rng.uniform(-150.0, 150.0)))  # exactly representable action
        env.reset(options={"state": x0})
        _, _, _, _, info = env.step(np.array([tau], dtype=np.float32))
        ref = simulate(paper, lambda t, x, u=tau: u, x0, t_final=env.control_period, dt=env.dt)
        np.testing.assert_array_equal(info["state"], ref.x[-1])
        assert info["t"] == pytest.approx(ref.t[-1], abs=1e-15)  # sum of 10 ms steps


def test_actions_are_clipped_to_the_box():
    env = agym.BalanceEnv(torque_limit=100.0)
    x0 = np.array([0.01, -0.02, 0.0, 0.0])
    env.reset(options={"state": x0})
    _, _, _, _, over = env.step(np.array([1e4], dtype=np.float32))
    env.reset(options={"state": x0})
    _, _, _, _, at = env.step(np.array([100.0], dtype=np.float32))
    assert over["torque"] == 100.0
    np.testing.assert_array_equal(over["state"], at["state"])


def test_reward_definition(paper):
    w, tmax = 0.3, 200.0
    env = agym.BalanceEnv(reward_torque_weight=w, torque_limit=tmax)
    env.reset(options={"state": [0.1, -0.2, 0.0, 0.0]})
    _, r, _, _, info = env.step(np.array([50.0], dtype=np.float32))
    thp, tha = info["state"][:2]
    # tip height over its upright value, from the link geometry of acrobot.dynamics
    height = agym.tip_position(paper, info["state"][:2])[1, 1] / (paper.lp + paper.la)
    assert r == pytest.approx(height - w * (50.0 / tmax) ** 2, rel=1e-12)  # rounding only
    assert height == pytest.approx((0.75 * math.cos(thp) + 0.5 * math.cos(thp + tha)) / 1.25)


def test_upright_is_an_equilibrium_and_unstable(paper):
    env = gymnasium.make(agym.ENV_ID)
    env.reset(options={"state": np.zeros(4)})
    for _ in range(agym.MAX_EPISODE_STEPS):
        obs, r, term, trunc, info = env.step(np.zeros(1, dtype=np.float32))
        # exactly upright, no torque: every force is zero, so the state stays exactly 0
        assert not term and r == 1.0
        np.testing.assert_array_equal(info["state"], np.zeros(4))
    assert trunc  # the TimeLimit of the registration
    # a tiny perturbation grows at most like κ(V) |x0| e^{λmax t} while linear (V the
    # eigenvectors of the linearisation), which bounds the time to termination from below
    a, _ = linearize_upright(paper)
    lam, vec = np.linalg.eig(a)
    delta = 1e-6  # [rad]
    bound = math.log(math.radians(60.0) / (np.linalg.cond(vec) * delta)) / lam.real.max()
    raw = agym.BalanceEnv()
    raw.reset(options={"state": [delta, 0.0, 0.0, 0.0]})
    for _ in range(agym.MAX_EPISODE_STEPS):
        _, _, term, _, info = raw.step(np.zeros(1, dtype=np.float32))
        if term:
            break
    assert term  # falls within the episode: upright is unstable
    assert info["t"] > bound


def test_lqr_through_the_observation_balances_for_the_episode(paper):
    # The LQR's region of attraction on the paper's plant is small (about 1° of initial
    # tilt; its elbow swings ~45x the initial tilt): 0.5° starts are inside it.
    ctrl = LQR(paper)
    env = gymnasium.make(agym.ENV_ID, init_noise=math.radians(0.5))
    crit = ConvergenceCriterion()
    for seed in range(3):
        obs, _ = env.reset(seed=seed)
        total = 0.0
        for _ in range(agym.MAX_EPISODE_STEPS):
            u = ctrl(0.0, _angles(obs))
            obs, r, term, trunc, info = env.step(np.array([u], dtype=np.float32))
            total += r
            assert not term
            if trunc:
                break
        steps = round(info["t"] / env.unwrapped.control_period)
        assert trunc and steps == agym.MAX_EPISODE_STEPS
        assert crit.inside(info["state"])
        assert total > 0.9 * steps  # stays near the reward's upright value of 1 per step


def test_runaway_and_non_finite_states_terminate_inside_the_space():
    env = agym.BalanceEnv(torque_limit=1e6)  # a huge torque: rates beyond MAX_RATE in 10 ms
    env.reset(options={"state": np.zeros(4)})
    obs, _, term, _, info = env.step(np.array([1e6], dtype=np.float32))
    assert term and abs(info["state"][3]) > agym.MAX_RATE
    assert env.observation_space.contains(obs)  # observed rates clipped to the box
    env = agym.BalanceEnv(dt=0.5, frame_skip=10, torque_limit=1e30)  # absurd step: overflow
    obs0, _ = env.reset(options={"state": np.zeros(4)})
    obs, r, term, _, info = env.step(np.array([1e30], dtype=np.float32))
    assert term and not np.all(np.isfinite(info["state"])) and math.isfinite(r)
    np.testing.assert_array_equal(obs, obs0)  # the last finite measurement is repeated


# ------------------------------------------------------------------ seeding, noise, delay
def test_same_seed_same_episode():
    env = agym.BalanceEnv(init_noise=math.radians(3.0), obs_noise_std=0.05)
    a = _rollout(env, seed=7, n=300)
    b = _rollout(env, seed=7, n=300)
    c = _rollout(env, seed=8, n=300)
    assert len(a["rew"]) > 10  # random torques: the episode lasts a while before it falls
    for key in a:
        np.testing.assert_array_equal(a[key], b[key])
    assert not np.array_equal(a["state"][0], c["state"][0])
    assert np.all(np.abs(np.degrees(a["state"][0][:2])) <= 3.0) and not a["state"][0][2:].any()


def test_observation_noise_on_the_rates_only():
    std, n = 0.2, agym.MAX_EPISODE_STEPS
    zeros = [np.zeros(1, dtype=np.float32)] * n
    noisy = agym.BalanceEnv(init_noise=0.0, obs_noise_std=std)
    a = _rollout(noisy, seed=1, n=n, actions=zeros)
    b = _rollout(noisy, seed=1, n=n, actions=zeros)
    c = _rollout(noisy, seed=2, n=n, actions=zeros)
    np.testing.assert_array_equal(a["obs"], b["obs"])  # deterministic under the seed
    assert not np.array_equal(a["obs"], c["obs"])
    # exactly upright under zero torque: the true state stays 0, the rates are pure noise
    np.testing.assert_array_equal(a["state"], 0.0)
    np.testing.assert_array_equal(a["obs"][:, :4], np.tile([1.0, 0.0, 1.0, 0.0], (n + 1, 1)))
    rates = a["obs"][:, 4:].ravel().astype(float)
    # 2002 samples: the sample std is within 5 standard errors (5 / sqrt(2 * 2002) = 8%),
    # the mean within 5 standard errors (5 std / sqrt(2002) = 0.11 std)
    assert np.std(rates) == pytest.approx(std, rel=0.08)
    assert abs(np.mean(rates)) < 0.11 * std


def test_delay_shifts_the_observations():
    d, n = 3, 80
    kwargs = {"init_noise": math.radians(2.0), "obs_noise_std": 0.0}
    acts = [np.array([v], dtype=np.float32) for v in np.linspace(-20.0, 20.0, n)]
    now = _rollout(agym.BalanceEnv(**kwargs), seed=4, n=n, actions=acts)
    late = _rollout(agym.BalanceEnv(delay_steps=d, **kwargs), seed=4, n=n, actions=acts)
    # open loop, both fall at the same step (the plant does not see the delay)
    assert len(now["obs"]) == len(late["obs"]) > 4 * d
    np.testing.assert_array_equal(late["state"], now["state"])  # the plant is the same
    np.testing.assert_array_equal(late["obs"][d:], now["obs"][:-d])
    np.testing.assert_array_equal(late["obs"][:d], np.tile(now["obs"][0], (d, 1)))
    assert not np.array_equal(late["obs"], now["obs"])
    # with noise as well, still deterministic under the seed
    env = agym.BalanceEnv(delay_steps=d, init_noise=math.radians(2.0), obs_noise_std=0.1)
    e1 = _rollout(env, seed=5, n=n, actions=acts)
    e2 = _rollout(env, seed=5, n=n, actions=acts)
    np.testing.assert_array_equal(e1["obs"], e2["obs"])


# ------------------------------------------------------------------ rendering
def test_render_rgb_array(paper):
    env = agym.BalanceEnv(render_mode="rgb_array")
    n = env.RENDER_SIZE
    env.reset(options={"state": np.zeros(4)})
    up = env.render()
    assert up.shape == (n, n, 3) and up.dtype == np.uint8
    scale = 0.45 * n / (paper.lp + paper.la)  # the drawing's scale [px/m]
    mid_up = up[int(n / 2 - scale * paper.lp / 2), n // 2]  # halfway up the base link
    assert tuple(mid_up) != (255, 255, 255)  # the link is drawn where the geometry says
    env.reset(options={"state": [math.pi / 2, 0.0, 0.0, 0.0]})  # lying to the left (−x)
    left = env.render()
    assert tuple(left[n // 2, int(n / 2 - scale * paper.lp / 2)]) != (255, 255, 255)
    assert tuple(left[int(n / 2 - scale * paper.lp / 2), n // 2]) != tuple(mid_up)
    assert agym.BalanceEnv().render() is None  # no render mode, no image
