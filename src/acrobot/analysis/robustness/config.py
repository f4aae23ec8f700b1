"""The categories of :mod:`acrobot.analysis.robustness` and its configuration: the severities
of each category, validated (:class:`RobustnessConfig`), and the plant's gravity-torque
scale ``G``, the unit of the friction and pulse severities."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, replace
from typing import Any

import numpy as np

from ...integrate import steps
from ...params import AcrobotParams

#: The categories, in the order of the score table.
CATEGORIES: tuple[str, ...] = (
    "model",
    "velocity_noise",
    "torque_noise",
    "lag",
    "delay",
    "pulses",
)
#: Titles of the categories for tables and figures.
CATEGORY_TITLES: dict[str, str] = {
    "nominal": "nominal",
    "model": "model mismatch",
    "velocity_noise": "velocity noise",
    "torque_noise": "torque noise",
    "lag": "torque response lag",
    "delay": "measurement delay",
    "pulses": "random pulses",
}
#: Sub-cases of ``model``: scaled parameters, then added friction.
MODEL_CASES: tuple[str, ...] = ("mp", "ma", "lp", "la", "Ip", "Ia", "damping", "coulomb")


def gravity_torque_scale(params: AcrobotParams) -> float:
    """``G = g (mp lcp + ma (lp + lca))`` [N m]: the gravity torque about the base of the
    arm held straight and horizontal; the unit of the friction and pulse severities."""
    return params.g * (params.mp * params.lcp + params.ma * (params.lp + params.lca))


def _levels(value: Any, what: str, *, low: float, strict: bool) -> tuple[float, ...]:
    try:
        vals = tuple(float(v) for v in value)
    except (TypeError, ValueError):
        raise ValueError(f"{what}: expected a list of numbers, got {value!r}") from None
    if not vals:
        raise ValueError(f"{what}: needs at least one severity")
    for v in vals:
        if not math.isfinite(v) or (v <= low if strict else v < low):
            rel = ">" if strict else ">="
            raise ValueError(f"{what} must be finite and {rel} {low:g}, got {v:g}")
    return vals


@dataclass(frozen=True)
class RobustnessConfig:
    """What :func:`robustness_benchmark` runs (module docstring for the meaning).

    Parameters
    ----------
    n_starts : int
        Perturbed upright starts (20).
    start_deg : float
        Starts uniform in ``[-start_deg, start_deg]`` on θp and θa, at rest [deg] (2).
    t_final, dt : float
        Duration (10) and RK4 / control step (1e-3) [s].
    hold_deg : float
        A run is held while both wrapped angles stay below this [deg] (30).
    categories : tuple of str
        Subset of :data:`CATEGORIES` to run (all).
    model_factors : tuple of float
        Scale factors of the ``model`` category (> 0).
    damping, coulomb : tuple of float
        Added joint damping and Coulomb friction, fractions of ``G`` (>= 0).
    velocity_noise : tuple of float
        Std of the rate noise [rad/s] (>= 0).
    torque_noise : tuple of float
        Std of the torque noise [N m] (>= 0).
    lag : tuple of float
        Response κ per step (> 0).
    delay : tuple of float
        Measurement delays [s] (>= 0).
    pulse : tuple of float
        Peak pulse amplitudes, fractions of ``G`` (>= 0).
    pulses_per_joint : int
        Pulses on each joint per run (2).
    pulse_sigma : (float, float)
        Range of the pulse widths [s] (0.01, 0.05).
    pulse_mode : {"joints", "tip"}
        Generalised torques on both joints, or horizontal tip forces.
    torque_limit : float, optional
        Run-wide elbow torque limit [N m] (with a controller's own, the tighter wins).
    """

    n_starts: int = 20
    start_deg: float = 2.0
    t_final: float = 10.0
    dt: float = 1e-3
    hold_deg: float = 30.0
    categories: tuple[str, ...] = CATEGORIES
    model_factors: tuple[float, ...] = (0.75, 0.875, 1.125, 1.25)
    damping: tuple[float, ...] = (0.005, 0.01, 0.02, 0.04)
    coulomb: tuple[float, ...] = (0.005, 0.01, 0.02, 0.04)
    velocity_noise: tuple[float, ...] = (0.0, 0.1, 0.2, 0.3, 0.4, 0.5)
    torque_noise: tuple[float, ...] = (0.0, 0.22, 0.44, 0.66, 0.88, 1.1)
    lag: tuple[float, ...] = (0.1, 0.25, 0.5, 1.0, 1.5, 2.0)
    delay: tuple[float, ...] = (0.0, 0.01, 0.02, 0.03, 0.04)
    pulse: tuple[float, ...] = (0.05, 0.1, 0.2, 0.4)
    pulses_per_joint: int = 2
    pulse_sigma: tuple[float, float] = (0.01, 0.05)
    pulse_mode: str = "joints"
    torque_limit: float | None = None

    def __post_init__(self) -> None:
        n = self.n_starts
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
            raise ValueError(f"n_starts must be a positive integer, got {n!r}")
        for name in ("start_deg", "t_final", "dt", "hold_deg"):
            v = float(getattr(self, name))
            ok = math.isfinite(v) and (v >= 0 if name == "start_deg" else v > 0)
            if not ok:
                rel = ">= 0" if name == "start_deg" else "> 0"
                raise ValueError(f"{name} must be finite and {rel}, got {v:g}")
            object.__setattr__(self, name, v)
        if self.hold_deg > 180.0:
            raise ValueError(f"hold_deg must be at most 180, got {self.hold_deg:g}")
        if steps(self.t_final, self.dt) < 1:
            raise ValueError(f"t_final = {self.t_final:g} is shorter than dt = {self.dt:g}")
        cats = tuple(self.categories)
        bad = [c for c in cats if c not in CATEGORIES]
        if bad or not cats or len(set(cats)) != len(cats):
            raise ValueError(
                f"categories must be distinct names from {', '.join(CATEGORIES)}, got "
                f"{', '.join(map(str, cats)) or '(none)'}"
            )
        object.__setattr__(self, "categories", cats)
        specs = {
            "model_factors": ("model scale factors", 0.0, True),
            "damping": ("added damping", 0.0, False),
            "coulomb": ("added Coulomb friction", 0.0, False),
            "velocity_noise": ("velocity noise σ", 0.0, False),
            "torque_noise": ("torque noise σ", 0.0, False),
            "lag": ("torque response κ", 0.0, True),
            "delay": ("measurement delay", 0.0, False),
            "pulse": ("pulse amplitude", 0.0, False),
        }
        for name, (what, low, strict) in specs.items():
            object.__setattr__(self, name, _levels(getattr(self, name), what, low=low,
                                                   strict=strict))  # fmt: skip
        k = self.pulses_per_joint
        if isinstance(k, bool) or not isinstance(k, (int, np.integer)) or k < 1:
            raise ValueError(f"pulses_per_joint must be a positive integer, got {k!r}")
        sig = _levels(self.pulse_sigma, "pulse widths", low=0.0, strict=True)
        if len(sig) != 2 or not sig[0] <= sig[1]:
            raise ValueError(f"pulse_sigma must be (lo, hi) [s] with 0 < lo <= hi, got {sig}")
        object.__setattr__(self, "pulse_sigma", sig)
        if self.pulse_mode not in ("joints", "tip"):
            raise ValueError(f"pulse_mode must be 'joints' or 'tip', got {self.pulse_mode!r}")
        if self.torque_limit is not None and not float(self.torque_limit) > 0:
            raise ValueError(f"torque limit must be positive, got {self.torque_limit}")
        if "pulses" in cats and self.t_final <= 1.0:
            raise ValueError("the pulses category needs t_final > 1 s (pulses in [0.5, T-0.5])")

    @classmethod
    def quick(cls, **changes: Any) -> RobustnessConfig:
        """A small configuration for smoke tests and CI: 4 starts, 3 s, two severities per
        category (the mild and the hardest of the defaults), one per friction kind."""
        base: dict[str, Any] = {
            "n_starts": 4,
            "t_final": 3.0,
            "model_factors": (0.75, 1.25),
            "damping": (0.02,),
            "coulomb": (0.02,),
            "velocity_noise": (0.25, 0.5),
            "torque_noise": (0.55, 1.1),
            "lag": (0.1, 2.0),
            "delay": (0.02, 0.04),
            "pulse": (0.1, 0.4),
            "pulses_per_joint": 1,
        }
        base.update(changes)
        return cls(**base)

    def replace(self, **changes: Any) -> RobustnessConfig:
        """A copy with some fields changed (validated again)."""
        return replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        """The fields as plain Python values."""
        return {k: list(v) if isinstance(v, tuple) else v for k, v in asdict(self).items()}
