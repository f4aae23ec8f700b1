"""The perturbation cases of a :class:`~.config.RobustnessConfig` (one per category and
severity, the nominal reference first), the perturbed plants of the ``model`` category, and
the random draws: the starts and the pulses, each from its own seeded stream
(``SeedSequence(seed, spawn_key=(category, severity index, start index))``)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...params import AcrobotParams
from .config import CATEGORIES, MODEL_CASES, RobustnessConfig, gravity_torque_scale

#: spawn_key[0] of the random streams: 0 for the starts, then one per category.
_STREAM = {"starts": 0, **{c: i + 1 for i, c in enumerate(CATEGORIES)}}
#: Channel codes of :mod:`acrobot.batch.perturbed` pulses.
_CH_TAU_P, _CH_TAU_A, _CH_FX = 0, 1, 2


@dataclass(frozen=True)
class _Case:
    category: str
    case: str  # model sub-case, else the category
    index: int  # severity index within the category (the random stream)
    level: float  # the configured severity
    value: float  # in physical units
    unit: str


def _model_plant(params: AcrobotParams, case: str, level: float, g_scale: float):
    if case in ("mp", "ma", "Ip", "Ia"):
        return params.replace(**{case: level * getattr(params, case)})
    if case == "lp":
        return params.replace(lp=level * params.lp, lcp=level * params.lcp)
    if case == "la":
        return params.replace(la=level * params.la, lca=level * params.lca)
    if case == "damping":
        b = level * g_scale
        return params.replace(damping_p=params.damping_p + b, damping_a=params.damping_a + b)
    c = level * g_scale
    return params.replace(coulomb_p=params.coulomb_p + c, coulomb_a=params.coulomb_a + c)


def _cases(cfg: RobustnessConfig, params: AcrobotParams, dt: float) -> list[_Case]:
    g_scale = gravity_torque_scale(params)
    out: list[_Case] = [_Case("nominal", "nominal", 0, 0.0, 0.0, "")]  # the reference
    for cat in cfg.categories:
        if cat == "model":
            i = 0
            for case in MODEL_CASES:
                if case in ("Ip", "Ia") and getattr(params, case) == 0.0:
                    continue  # scaling a zero inertia tests nothing
                if case == "damping":
                    levels, unit, scale = cfg.damping, "N m s/rad", g_scale
                elif case == "coulomb":
                    levels, unit, scale = cfg.coulomb, "N m", g_scale
                else:
                    levels, unit, scale = cfg.model_factors, "×", 1.0
                for lv in levels:
                    out.append(_Case(cat, case, i, lv, lv * scale, unit))
                    i += 1
        elif cat == "velocity_noise":
            out += [_Case(cat, cat, i, v, v, "rad/s") for i, v in enumerate(cfg.velocity_noise)]
        elif cat == "torque_noise":
            out += [_Case(cat, cat, i, v, v, "N m") for i, v in enumerate(cfg.torque_noise)]
        elif cat == "lag":
            out += [_Case(cat, cat, i, v, v, "κ") for i, v in enumerate(cfg.lag)]
        elif cat == "delay":
            out += [_Case(cat, cat, i, v, 1e3 * round(v / dt) * dt, "ms")
                    for i, v in enumerate(cfg.delay)]  # fmt: skip
        else:
            tip = cfg.pulse_mode == "tip"
            scale = g_scale / (params.lp + params.la) if tip else g_scale
            unit = "N" if tip else "N m"
            out += [_Case(cat, cat, i, v, v * scale, unit) for i, v in enumerate(cfg.pulse)]
    return out


def _rng(seed: int, *key: int) -> np.random.Generator:
    return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=tuple(key)))


def robustness_starts(seed: int, n_starts: int, start_deg: float) -> np.ndarray:
    """The perturbed upright starts, shape (n_starts, 4): θp, θa uniform in
    ``±start_deg`` [deg → rad], at rest; from the ``"starts"`` stream of ``seed``."""
    a = math.radians(start_deg)
    ang = _rng(seed, _STREAM["starts"]).uniform(-a, a, size=(n_starts, 2))
    return np.column_stack([ang, np.zeros((n_starts, 2))])


def _pulse_rows(cfg, case: _Case, seed: int, starts, t_final: float) -> np.ndarray:
    """Pulses ``(μ, σ, a, channel)`` of the start indices ``starts``, shape (len, m, 4)."""
    k = cfg.pulses_per_joint
    channels = [_CH_FX] * (2 * k) if cfg.pulse_mode == "tip" else [_CH_TAU_P] * k + [
        _CH_TAU_A] * k  # fmt: skip
    per_channel = len(channels) if cfg.pulse_mode == "tip" else k
    t0, t1 = 0.5, t_final - 0.5
    width = (t1 - t0) / per_channel
    starts = np.asarray(starts, dtype=np.int64)
    out = np.empty((starts.size, len(channels), 4))
    for row, s in enumerate(starts):
        rng = _rng(seed, _STREAM["pulses"], case.index, int(s))
        for j, ch in enumerate(channels):
            slot = j % per_channel
            mu = t0 + width * (slot + rng.uniform())
            sigma = rng.uniform(*cfg.pulse_sigma)
            amp = case.value * rng.uniform(0.5, 1.0) * (1.0 if rng.uniform() < 0.5 else -1.0)
            out[row, j] = (mu, sigma, amp, ch)
    return out
