"""Physical parameters of the Acrobot.

One frozen dataclass, :class:`AcrobotParams`, with SI units, validated on construction, and
presets that cite their source. Inertias are about each link's own centre of mass.
The paper's model is two point masses at the link ends: ``lcp = lp, lca = la, Ip = Ia = 0``
(see ``docs/reading.md``, "Conventions").
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import asdict, dataclass, fields
from pathlib import Path

import numpy as np

__all__ = ["AcrobotParams", "PRESETS"]

#: Order of the fields in :meth:`AcrobotParams.as_array` (the compiled kernels use it).
PARAM_ORDER: tuple[str, ...] = ("lp", "la", "lcp", "lca", "mp", "ma", "Ip", "Ia", "g")
#: Joint friction of the plant, appended by :meth:`AcrobotParams.plant_array`.
FRICTION_ORDER: tuple[str, ...] = ("damping_p", "damping_a", "coulomb_p", "coulomb_a")
ALL_FIELDS: tuple[str, ...] = PARAM_ORDER + FRICTION_ORDER


@dataclass(frozen=True, slots=True)
class AcrobotParams:
    """Parameters of the fixed-base double pendulum with a passive base joint.

    Parameters
    ----------
    lp, la : float
        Lengths of the proximal (passive) and distal (active) links [m], > 0.
    lcp, lca : float
        Distance from each link's joint to its centre of mass [m], > 0.
    mp, ma : float
        Link masses [kg], > 0.
    Ip, Ia : float
        Link moments of inertia about their own centres of mass [kg m^2]; usually >= 0, but
        a negative value is accepted as long as the mass matrix stays positive definite
        (see :meth:`realaigym`, whose design C.0 set identifies ``Ia < 0``).
    g : float
        Gravitational acceleration [m/s^2], >= 0.
    damping_p, damping_a : float
        Viscous joint damping [N m s/rad], >= 0 (default 0). Plant only: the model-based
        controllers do not know it (a model mismatch, as in RealAIGym's robustness tests).
    coulomb_p, coulomb_a : float
        Coulomb joint friction torque [N m], >= 0 (default 0), ``-c sign(θ̇)``. Plant only.
    """

    lp: float
    la: float
    lcp: float
    lca: float
    mp: float
    ma: float
    Ip: float
    Ia: float
    g: float = 9.81
    damping_p: float = 0.0
    damping_a: float = 0.0
    coulomb_p: float = 0.0
    coulomb_a: float = 0.0

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            if isinstance(v, bool) or not isinstance(v, (int, float, np.floating, np.integer)):
                raise ValueError(f"{f.name} must be a number, got {v!r}")
            v = float(v)
            if not math.isfinite(v):
                raise ValueError(f"{f.name} must be finite, got {v}")
            if f.name in ("lp", "la", "lcp", "lca", "mp", "ma") and v <= 0.0:
                raise ValueError(f"{f.name} must be positive, got {v}")
            if f.name in ("g", *FRICTION_ORDER) and v < 0.0:
                raise ValueError(f"{f.name} must be non-negative, got {v}")
            object.__setattr__(self, f.name, v)
        # Ip, Ia may be negative (an identified set can break the parallel-axis bound, as
        # RealAIGym's design C.0 does): what the dynamics need is a positive-definite M(q),
        # i.e. positive pivot inertias and det M > 0 at cos θa = ±1 (the worst case).
        jp = self.Ip + self.mp * self.lcp**2  # inertia of the proximal link about the base
        ja = self.Ia + self.ma * self.lca**2  # inertia of the distal link about the elbow
        k = self.ma * self.lp * self.lca
        if jp <= 0.0 or ja <= 0.0 or (jp + self.ma * self.lp**2) * ja - k * k <= 0.0:
            raise ValueError(
                f"Ip = {self.Ip}, Ia = {self.Ia} give a mass matrix that is not positive "
                "definite (the link inertias about their joints must be positive)"
            )

    # ------------------------------------------------------------------ presets
    @classmethod
    def paper(cls) -> AcrobotParams:
        """The paper's Acrobot (sec. IV): point masses mp = 7 kg at the elbow, ma = 8 kg at
        the tip, lp = 0.75 m, la = 0.5 m, massless links; g = 9.81 m/s^2 (not printed)."""
        return cls(lp=0.75, la=0.5, lcp=0.75, lca=0.5, mp=7.0, ma=8.0, Ip=0.0, Ia=0.0, g=9.81)

    @classmethod
    def spong(cls) -> AcrobotParams:
        """Spong (1995), "The swing up control problem for the Acrobot", IEEE CSM; also the
        defaults of Drake's ``AcrobotPlant``: m = 1, 1 kg; l = 1, 2 m; lc = 0.5, 1 m;
        I = 0.083, 0.33 kg m^2 about the link CoMs."""
        return cls(lp=1.0, la=2.0, lcp=0.5, lca=1.0, mp=1.0, ma=1.0, Ip=0.083, Ia=0.33, g=9.81)

    @classmethod
    def gymnasium(cls) -> AcrobotParams:
        """Gymnasium's ``Acrobot-v1`` (``envs/classic_control/acrobot.py``): links 1 m, 1 kg,
        CoM at 0.5 m, moment of inertia 1 kg m^2, g = 9.8 m/s^2."""
        return cls(lp=1.0, la=1.0, lcp=0.5, lca=0.5, mp=1.0, ma=1.0, Ip=1.0, Ia=1.0, g=9.8)

    @classmethod
    def realaigym(cls, version: str = "v1") -> AcrobotParams:
        """The acrobot of RealAIGym's simulation leaderboards (``double_pendulum`` repository,
        ``leaderboard/acrobot/simulation_v*/sim_parameters.py``; values from
        ``data/system_identification/identified_parameters/<design>/<model>/model_parameters.yml``).

        ``version``: ``"v1"`` — leaderboard v1 (archived ``acrobot_simulation_performance_
        leaderboard_v1``, and the robustness leaderboard v1): design C.0, model 3.0 with motor
        inertia, damping and Coulomb friction set to 0 (= model 3.1); ``"v2"`` — leaderboards
        v2 and v3 (global policy): design C.1, model 1.0 zeroed the same way (= model 1.1).
        Both have ``l1 = 0.2``, ``l2 = 0.3``, ``r1 = 0.2`` m, ``g = 9.81``; the torque limits
        (shoulder 0, elbow 6 N m) belong to the protocol, not to the plant.

        Conversion at the edge: their ``I1, I2`` are the link inertias about the **joints**
        (their mass matrix is Tedrake's ``M11 = I1 + I2 + m2 l1² + 2 m2 l1 r2 cos q2``), so
        ``Ip = I1 − m1 r1²`` and ``Ia = I2 − m2 r2²`` about the CoMs; for v1 ``Ia`` comes out
        negative (−0.00433 kg m², the identified ``I2`` breaks the parallel-axis bound) and is
        kept so that ``M(q)`` is theirs exactly. Their angles: ``q1`` from hanging down, the
        same sense of rotation and the same relative ``q2``, so ``θp = q1 − π``, ``θa = q2``;
        torques and rates unchanged (their ``forward_kinematics`` and gravity vector agree
        with :mod:`acrobot.conventions` term by term).
        """
        sets = {
            # design_C.0/model_3.0 (Ir, b, cf zeroed by sim_parameters.py)
            "v1": (0.6416937799349799, 0.563935954099688, 0.3212669909674605,
                   0.02671076499939512, 0.053878129629650884),
            # design_C.1/model_1.0 (Ir, b, cf zeroed by sim_parameters.py)
            "v2": (0.5234602302310271, 0.6255677234174437, 0.25569305436052964,
                   0.031887199591513114, 0.05086984812807257),
        }  # fmt: skip
        try:
            m1, m2, r2, i1, i2 = sets[version]
        except KeyError:
            raise ValueError(
                f"unknown RealAIGym version {version!r} (choose from {', '.join(sets)})"
            ) from None
        l1, l2, r1 = 0.2, 0.3, 0.2
        return cls(lp=l1, la=l2, lcp=r1, lca=r2, mp=m1, ma=m2,
                   Ip=i1 - m1 * r1**2, Ia=i2 - m2 * r2**2, g=9.81)  # fmt: skip

    @classmethod
    def preset(cls, name: str) -> AcrobotParams:
        """A preset by name: ``"paper"``, ``"spong"``, ``"gymnasium"``, ``"realaigym"``
        (v1) or ``"realaigym-v2"``."""
        try:
            return PRESETS[name]()
        except KeyError:
            raise ValueError(
                f"unknown preset {name!r} (choose from {', '.join(sorted(PRESETS))})"
            ) from None

    @classmethod
    def from_toml(cls, path: str | Path) -> AcrobotParams:
        """Load from a TOML file.

        The file holds the fields at top level or under an ``[acrobot]`` table (or both: a
        top-level ``preset = "paper"`` with overrides under ``[acrobot]``), optionally with
        ``preset = NAME`` and any fields to override. Unknown keys, any other table and a key
        given twice (at top level and under ``[acrobot]``) are errors naming the key.
        """
        path = Path(path)
        try:
            data = tomllib.loads(path.read_text())
        except FileNotFoundError:
            raise ValueError(f"parameter file not found: {path}") from None
        except (OSError, UnicodeDecodeError) as e:
            raise ValueError(f"cannot read parameter file {path}: {e}") from None
        except tomllib.TOMLDecodeError as e:
            raise ValueError(f"malformed TOML in {path}: {e}") from None
        return cls.from_dict(_flatten_toml(data, path), source=str(path))

    @classmethod
    def from_dict(cls, data: dict, source: str = "mapping") -> AcrobotParams:
        """Build from a mapping of field names (optionally with ``preset``)."""
        data = dict(data)
        base = {}
        if "preset" in data:
            try:
                base = asdict(cls.preset(str(data.pop("preset"))))
            except ValueError as e:
                raise ValueError(f"{source}: {e}") from None
        unknown = sorted(set(data) - set(ALL_FIELDS))
        if unknown:
            raise ValueError(f"unknown parameter(s) in {source}: {', '.join(unknown)}")
        base.update(data)
        missing = [k for k in PARAM_ORDER if k not in base and k != "g"]
        if missing:
            raise ValueError(f"missing parameter(s) in {source}: {', '.join(missing)}")
        try:
            return cls(**base)
        except ValueError as e:
            raise ValueError(f"{source}: {e}") from None

    # ---------------------------------------------------------------- derived
    @property
    def ms(self) -> float:
        """Total mass ``mp + ma`` [kg]."""
        return self.mp + self.ma

    @property
    def r_upright(self) -> float:
        """Distance of the CoM from the base at ``x = 0`` [m]:
        ``(mp lcp + ma (lp + lca)) / ms`` (1.016667 m for the paper's values)."""
        return (self.mp * self.lcp + self.ma * (self.lp + self.lca)) / self.ms

    def as_array(self) -> np.ndarray:
        """The rigid-body fields as a float64 array in :data:`PARAM_ORDER`, shape (9,): the
        model that controllers use."""
        return np.array([getattr(self, k) for k in PARAM_ORDER], dtype=np.float64)

    def plant_array(self) -> np.ndarray:
        """:meth:`as_array` followed by the friction of :data:`FRICTION_ORDER`, shape (13,):
        what the integrators simulate."""
        return np.array([getattr(self, k) for k in ALL_FIELDS], dtype=np.float64)

    @property
    def has_friction(self) -> bool:
        """Whether any damping or Coulomb friction is set."""
        return any(getattr(self, k) != 0.0 for k in FRICTION_ORDER)

    def replace(self, **changes: float) -> AcrobotParams:
        """A copy with some fields changed (validated again)."""
        d = asdict(self)
        d.update(changes)
        return AcrobotParams(**d)

    def to_dict(self) -> dict[str, float]:
        """The fields as a plain dict."""
        return asdict(self)


def _flatten_toml(data: dict, path: Path) -> dict:
    """The top-level keys and those of the ``[acrobot]`` table as one mapping; refuses
    other tables and keys given in both places."""
    out = {k: v for k, v in data.items() if not isinstance(v, dict)}
    tables = {k: v for k, v in data.items() if isinstance(v, dict)}
    unknown = sorted(set(tables) - {"acrobot"})
    if unknown:
        raise ValueError(
            f"unknown section(s) in {path}: {', '.join(f'[{t}]' for t in unknown)} "
            "(only [acrobot] is read)"
        )
    inner = tables.get("acrobot", {})
    nested = sorted(k for k, v in inner.items() if isinstance(v, dict))
    if nested:
        raise ValueError(f"unknown section(s) in {path}: [acrobot.{nested[0]}]")
    twice = sorted(set(out) & set(inner))
    if twice:
        raise ValueError(f"{path}: {', '.join(twice)} given both at top level and in [acrobot]")
    out.update(inner)
    for k, v in out.items():
        if k == "preset":
            if not isinstance(v, str):
                raise ValueError(f"{path}: preset must be a name (a string), got {v!r}")
        elif isinstance(v, bool) or not isinstance(v, (int, float)):
            raise ValueError(f"{path}: {k} must be a number, got {v!r}")
    return out


PRESETS = {
    "paper": AcrobotParams.paper,
    "spong": AcrobotParams.spong,
    "gymnasium": AcrobotParams.gymnasium,
    "realaigym": AcrobotParams.realaigym,
    "realaigym-v2": lambda: AcrobotParams.realaigym("v2"),
}
