"""A Gymnasium environment for balancing the Acrobot at upright: ``acrobot/Balance-v0``.

Convention (the package's one, :mod:`acrobot.conventions`): ``θp`` is the angle of the
passive base link from the **upward** vertical, counter-clockwise positive; ``θa`` is the
angle of the active (elbow-driven) link **relative** to the base link; upright is
``θp = θa = 0``. (Gymnasium's own ``Acrobot-v1`` measures ``θ1`` from hanging down.)

- Action: the elbow torque ``τa`` [N m], ``Box([-torque_limit], [torque_limit])`` float32;
  actions outside the box are clipped to it.
- Observation: ``(cos θp, sin θp, cos θa, sin θa, θ̇p, θ̇a)`` float32 [-, -, -, -, rad/s,
  rad/s]; the rates are bounded by ``±MAX_RATE`` (observed values are clipped to it).
  The observation is a *measurement*: it is ``delay_steps`` control steps old and its rates
  carry Gaussian noise of std ``obs_noise_std``. The true state is ``info["state"]``.
- Reward of a step, evaluated at the state it ends in, with ``τa`` the applied torque::

      r = (lp cos θp + la cos(θp + θa)) / (lp + la) − reward_torque_weight (τa / torque_limit)²

  The first term is the tip height over its upright value: 1 at upright, and for the
  paper's plant at least 0.1 until termination at 60° (its least at ``θp = θa = ±60°``).
- Termination: ``|wrap(θp)|`` or ``|wrap(θa)|`` above ``terminate_deg``, a rate above
  ``MAX_RATE``, or a non-finite state. Truncation: ``max_episode_steps`` (1000 control
  steps, 10 s by default) by the registration's ``TimeLimit``.
- Physics: the package's one compiled RK4 step with zero-order hold,
  :func:`acrobot.integrate.rk4_hold_step` of eq. (1)–(3), the step of :func:`acrobot.simulate`
  (``method="rk4"``), ``frame_skip`` steps of ``dt`` per control step. The two agree
  bit for bit (``tests/test_gym.py``); this compiled loop (~3 µs per 10 ms control step)
  is ~100 times faster than calling :func:`acrobot.simulate` for each control step.

Importing this module registers the environment; the ``gymnasium.envs`` entry point of the
package calls :func:`register_envs` too (Gymnasium < 1.0 loads such plugins by itself;
Gymnasium >= 1.0 does not, use ``gymnasium.make("acrobot.gym:acrobot/Balance-v0")`` or
import this module first).
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Sequence
from typing import Any

import numpy as np

from .extras import MissingExtra

try:
    import gymnasium as gym
    from gymnasium import spaces
except ImportError:
    raise MissingExtra("gymnasium", "gym", "acrobot.gym") from None

from ._jit import jit
from .dynamics import tip_position
from .integrate import rk4_hold_step, state_ok
from .params import AcrobotParams

__all__ = ["BalanceEnv", "register_envs", "ENV_ID", "MAX_RATE"]

#: Registered id of the environment.
ENV_ID = "acrobot/Balance-v0"
#: Bound of the observed joint rates [rad/s]; a true rate above it terminates the episode
#: (balancing motions stay below ~10 rad/s).
MAX_RATE = 1.0e3
#: Control steps per episode in the registration (10 s at the default 10 ms period).
MAX_EPISODE_STEPS = 1000


def register_envs() -> None:
    """Register ``acrobot/Balance-v0`` (entry point ``acrobot.gym:BalanceEnv``,
    ``max_episode_steps = 1000``) with Gymnasium. Idempotent: a second call does nothing."""
    if ENV_ID in gym.envs.registry:
        return
    gym.register(
        id=ENV_ID, entry_point="acrobot.gym:BalanceEnv", max_episode_steps=MAX_EPISODE_STEPS
    )


@jit
def _rk4_zoh(p, x, tau, h, n):
    """``n`` RK4 steps :func:`acrobot.integrate.rk4_hold_step` of ``h`` [s] from
    ``x = (θp, θa, θ̇p, θ̇a)`` under a held elbow torque ``tau`` [N m], no tip force: the step
    of :func:`acrobot.simulate` (``method="rk4"``, ``zoh=True``). Returns the state, shape (4,).
    """
    thp, tha, dthp, dtha = x[0], x[1], x[2], x[3]
    for _ in range(n):
        thp, tha, dthp, dtha = rk4_hold_step(p, thp, tha, dthp, dtha, 0.0, tau, 0.0, 0.0, h)
    out = np.empty(4)
    out[0], out[1], out[2], out[3] = thp, tha, dthp, dtha
    return out


def _positive(name: str, v: float) -> float:
    v = float(v)
    if not (math.isfinite(v) and v > 0.0):
        raise ValueError(f"{name} must be positive, got {v}")
    return v


def _non_negative(name: str, v: float) -> float:
    v = float(v)
    if not (math.isfinite(v) and v >= 0.0):
        raise ValueError(f"{name} must be non-negative, got {v}")
    return v


def _count(name: str, v: int, least: int) -> int:
    if isinstance(v, bool) or int(v) != v or v < least:
        raise ValueError(f"{name} must be an integer >= {least}, got {v!r}")
    return int(v)


class BalanceEnv(gym.Env):
    """Keep the Acrobot upright with the elbow torque (see the module docstring for the
    convention, spaces, reward and termination).

    Parameters
    ----------
    params : AcrobotParams or str, optional
        The plant, or a preset name; default the paper's (:meth:`AcrobotParams.paper`).
    torque_limit : float
        Elbow torque limit [N m], the action bound; default 200 (the paper's plant needs
        about 150 N m to hold its CoM 1 m out horizontally, ``ms g rs``).
    dt : float
        Integration step [s].
    frame_skip : int
        Integration steps per control step; the control period is ``dt * frame_skip``
        (10 ms by default).
    init_noise : float
        Half-width [rad] of the uniform perturbation of ``θp`` and ``θa`` at reset (rates
        start at zero); default 1° (``math.radians(1.0)``); 0 starts exactly upright.
    obs_noise_std : float
        Standard deviation [rad/s] of the Gaussian noise added to the observed rates.
    delay_steps : int
        Measurement delay [control steps]: the observation after step ``k`` is the state
        after step ``k - delay_steps`` (the initial state until then).
    reward_torque_weight : float
        Weight of the torque penalty ``(τa / torque_limit)²`` in the reward.
    terminate_deg : float
        Termination threshold [deg] on ``|wrap(θp)|`` and ``|wrap(θa)|``, in (0, 180].
    render_mode : {None, "rgb_array"}
        ``"rgb_array"``: :meth:`render` returns an image, shape (RENDER_SIZE, RENDER_SIZE, 3)
        uint8.

    Notes
    -----
    ``reset(options={"state": x0})`` starts from the state ``x0`` (4,) [rad, rad/s] exactly.
    ``info`` of ``reset`` and ``step`` holds the true state ``"state"`` (float64 (4,)), the
    time ``"t"`` [s] and the applied torque ``"torque"`` [N m] (0 at reset). All randomness
    (initial state, noise) comes from ``self.np_random``: the same seed gives the same
    episode under the same actions.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 100}
    #: Side of the rendered image [px].
    RENDER_SIZE = 400

    def __init__(
        self,
        params: AcrobotParams | str | None = None,
        torque_limit: float = 200.0,
        dt: float = 1e-3,
        frame_skip: int = 10,
        init_noise: float = math.radians(1.0),
        obs_noise_std: float = 0.0,
        delay_steps: int = 0,
        reward_torque_weight: float = 0.1,
        terminate_deg: float = 60.0,
        render_mode: str | None = None,
    ) -> None:
        if params is None:
            params = AcrobotParams.paper()
        elif isinstance(params, str):
            params = AcrobotParams.preset(params)
        elif not isinstance(params, AcrobotParams):
            raise ValueError(f"params must be AcrobotParams or a preset name, got {params!r}")
        self.params = params
        self.torque_limit = _positive("torque_limit", torque_limit)
        self.dt = _positive("dt", dt)
        self.frame_skip = _count("frame_skip", frame_skip, 1)
        self.init_noise = _non_negative("init_noise", init_noise)
        self.obs_noise_std = _non_negative("obs_noise_std", obs_noise_std)
        self.delay_steps = _count("delay_steps", delay_steps, 0)
        self.reward_torque_weight = _non_negative("reward_torque_weight", reward_torque_weight)
        self.terminate_deg = _positive("terminate_deg", terminate_deg)
        if self.terminate_deg > 180.0:
            raise ValueError(f"terminate_deg must be at most 180, got {terminate_deg}")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        self.render_mode = render_mode
        self.control_period = self.dt * self.frame_skip  # [s]
        self.metadata = {**self.metadata, "render_fps": max(1, round(1.0 / self.control_period))}

        self.action_space = spaces.Box(
            low=np.array([-self.torque_limit], dtype=np.float32),
            high=np.array([self.torque_limit], dtype=np.float32),
            dtype=np.float32,
        )
        hi = np.array([1.0, 1.0, 1.0, 1.0, MAX_RATE, MAX_RATE], dtype=np.float32)
        self.observation_space = spaces.Box(low=-hi, high=hi, dtype=np.float32)

        self._p = params.plant_array()
        self._cos_threshold = math.cos(math.radians(self.terminate_deg))
        self._x = np.zeros(4)
        self._t = 0.0
        self._buffer: deque[np.ndarray] = deque(maxlen=self.delay_steps + 1)

    # ------------------------------------------------------------------ helpers
    def _observe(self) -> np.ndarray:
        """Measurement of the oldest buffered state: angles as (cos, sin), noisy rates."""
        thp, tha, dthp, dtha = self._buffer[0].tolist()
        if self.obs_noise_std > 0.0:
            e = self.np_random.normal(0.0, self.obs_noise_std, size=2)
            dthp, dtha = dthp + float(e[0]), dtha + float(e[1])
        dthp = min(max(dthp, -MAX_RATE), MAX_RATE)
        dtha = min(max(dtha, -MAX_RATE), MAX_RATE)
        obs = [math.cos(thp), math.sin(thp), math.cos(tha), math.sin(tha), dthp, dtha]
        return np.array(obs, dtype=np.float32)

    def _info(self, tau: float) -> dict[str, Any]:
        return {"state": self._x.copy(), "t": self._t, "torque": tau}

    # ------------------------------------------------------------------ API
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Start an episode near upright (or at ``options["state"]``); returns (obs, info)."""
        super().reset(seed=seed)
        options = {} if options is None else dict(options)
        unknown = set(options) - {"state"}
        if unknown:
            raise ValueError(f"unknown reset options {sorted(unknown)} (known: 'state')")
        if "state" in options:
            x0 = np.array(options["state"], dtype=float)
            if x0.shape != (4,) or not np.all(np.isfinite(x0)):
                raise ValueError(f"options['state'] must be 4 finite numbers, got {x0}")
        else:
            half = self.init_noise
            x0 = np.zeros(4)
            x0[:2] = self.np_random.uniform(-half, half, size=2)
        self._x = x0
        self._t = 0.0
        self._buffer.clear()
        self._buffer.extend([x0] * (self._buffer.maxlen or 0))
        return self._observe(), self._info(0.0)

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """Hold the torque ``action`` (shape (1,), clipped to the box) for one control period.

        Returns
        -------
        obs : ndarray, shape (6,) float32
        reward : float
        terminated : bool
        truncated : bool
            Always False here; the registration's ``TimeLimit`` truncates.
        info : dict
        """
        tau = float(np.asarray(action, dtype=float).reshape(-1)[0])
        if not math.isfinite(tau):
            raise ValueError(f"action must be finite, got {action!r}")
        tau = min(max(tau, -self.torque_limit), self.torque_limit)
        x = _rk4_zoh(self._p, self._x, tau, self.dt, self.frame_skip)
        self._x = x
        self._t += self.control_period
        thp, tha, dthp, dtha = x.tolist()
        if state_ok(thp, tha, dthp, dtha, math.inf):  # finite
            self._buffer.append(x)
            c1, ca, c12 = math.cos(thp), math.cos(tha), math.cos(thp + tha)
            # |wrap(θ)| > θmax  <=>  cos θ < cos θmax, as |wrap(θ)| <= π and θmax <= π
            terminated = (
                c1 < self._cos_threshold
                or ca < self._cos_threshold
                or not state_ok(thp, tha, dthp, dtha, MAX_RATE)
            )
            p = self.params
            height = (p.lp * c1 + p.la * c12) / (p.lp + p.la)
        else:  # the observation repeats the last finite measurement, info shows the truth
            terminated = True
            height = 0.0
        reward = height - self.reward_torque_weight * (tau / self.torque_limit) ** 2
        return self._observe(), float(reward), terminated, False, self._info(tau)

    def render(self) -> np.ndarray | None:
        """The links as an RGB image, shape (RENDER_SIZE, RENDER_SIZE, 3) uint8, in
        ``"rgb_array"`` mode (None otherwise). Upward vertical dashed; base link blue,
        elbow-driven link orange."""
        if self.render_mode != "rgb_array":
            return None
        from PIL import Image, ImageDraw

        n = self.RENDER_SIZE
        img = Image.new("RGB", (n, n), (255, 255, 255))
        draw = ImageDraw.Draw(img)
        reach = self.params.lp + self.params.la
        scale = 0.45 * n / reach  # [px/m]
        c = n / 2.0

        def px(xy: Sequence[float] | np.ndarray) -> tuple[float, float]:
            return c + scale * float(xy[0]), c - scale * float(xy[1])

        for y in np.arange(0.0, reach, reach / 20.0)[::2]:
            draw.line([px((0.0, y)), px((0.0, y + reach / 20.0))], fill=(180, 180, 180))
        if np.all(np.isfinite(self._x)):
            elbow, tip = tip_position(self.params, self._x[:2])
            w = max(2, n // 80)
            draw.line([px((0.0, 0.0)), px(elbow)], fill=(31, 119, 180), width=w)
            draw.line([px(elbow), px(tip)], fill=(255, 127, 14), width=w)
            r = 1.5 * w
            for pt in (elbow, tip):
                u, v = px(pt)
                draw.ellipse([u - r, v - r, u + r, v + r], fill=(40, 40, 40))
        u, v = px((0.0, 0.0))
        draw.rectangle([u - 4, v - 4, u + 4, v + 4], fill=(0, 0, 0))
        return np.asarray(img, dtype=np.uint8)


register_envs()
