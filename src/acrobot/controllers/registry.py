"""Controller families by name: what each controller's parameters are and how to build it.

One place that turns a name (as on the command line, in a design file, or in an analysis
configuration) and a parameter vector into a controller object, so that the CLI, the design
search (:mod:`acrobot.analysis.tune`) and the design files (:mod:`acrobot.design`) build the
same thing from the same words.

A :class:`~acrobot.controllers.family.Family` is data: its parameters (name, default, unit,
search range and scale, :mod:`acrobot.controllers.family`), its options (e.g. the CoM-SIP
``variant``) and a builder. **Adding a controller family is one entry** of :data:`FAMILIES`
(or one :func:`register` call): the commands, the search and the design files pick it up from
there.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from ..params import AcrobotParams
from .base import Controller
from .com_sip import PAPER_GAINS, VARIANTS, ComSip
from .energy import EnergyLQR, gain_bounds
from .family import SCALES, Family, Parameter
from .lqr import LQR
from .mpc import MPC
from .pfl import NonCollocatedPFL
from .spong import SpongSwingUp
from .switching import ComSipThenLQR

__all__ = [
    "Parameter",
    "Family",
    "FAMILIES",
    "CONTROLLER_NAMES",
    "COMSIP_NAMES",
    "SCALES",
    "register",
    "family",
    "make_controller",
    "family_of",
    "describe_controller",
]

#: The registry, in the order of the batch engine's kinds.
FAMILIES: dict[str, Family] = {}


def register(fam: Family) -> Family:
    """Add ``fam`` to :data:`FAMILIES` (its name must be new); returns it."""
    if fam.name in FAMILIES:
        raise ValueError(f"a controller family {fam.name!r} is already registered")
    FAMILIES[fam.name] = fam
    return fam


def family(name: str) -> Family:
    """The family called ``name``."""
    try:
        return FAMILIES[name]
    except KeyError:
        raise ValueError(f"unknown controller {name!r} (choose {', '.join(FAMILIES)})") from None


# ------------------------------------------------------------------------- the families
_GAINS = (
    Parameter("Kpt", PAPER_GAINS[0], -2000.0, 2000.0, "symlog", "N m/rad", "Kpθ of eq. (27)"),
    Parameter("Kdt", PAPER_GAINS[1], -2000.0, 2000.0, "symlog", "N m s/rad", "Kdθ of eq. (27)"),
    Parameter("Kpr", PAPER_GAINS[2], -2000.0, 2000.0, "symlog", "N/m", "Kpr of eq. (28)"),
    Parameter("Kdr", PAPER_GAINS[3], -2000.0, 2000.0, "symlog", "N s/m", "Kdr of eq. (28)"),
)
_LQR_WEIGHTS = (
    Parameter("q_p", 10.0, 0.1, 1e4, "log", "1/rad²", "LQR weight on θp", searched=False),
    Parameter("q_a", 10.0, 0.1, 1e4, "log", "1/rad²", "LQR weight on θa", searched=False),
    Parameter("q_dp", 1.0, 0.01, 1e3, "log", "s²/rad²", "LQR weight on θ̇p", searched=False),
    Parameter("q_da", 1.0, 0.01, 1e3, "log", "s²/rad²", "LQR weight on θ̇a", searched=False),
    Parameter("r", 1.0, 1e-4, 1e2, "log", "1/(N m)²", "LQR weight on τa", searched=False),
)


#: The same weights with Q searched (R stays: only the ratio Q/R shapes K and S).
_LQR_WEIGHTS_SEARCHED = tuple(dataclasses.replace(p, searched=p.name != "r") for p in _LQR_WEIGHTS)


def _qr(v: Mapping[str, float]) -> tuple[np.ndarray | None, float | None]:
    """LQR weights ``(Q, R)`` from the values; ``(None, None)`` at the defaults, so that the
    controller is the very object the class builds by default (equal, same repr)."""
    w = (v["q_p"], v["q_a"], v["q_dp"], v["q_da"], v["r"])
    if w == tuple(p.default for p in _LQR_WEIGHTS):
        return None, None
    return np.diag(w[:4]), float(w[4])


def _build_comsip(params, Kpt, Kdt, Kpr, Kdr, variant):
    return ComSip(params, gains=(Kpt, Kdt, Kpr, Kdr), variant=variant)


def _build_lqr(params, **v):
    q, r = _qr(v)
    return LQR(params, q, r)


def _build_spong(params, k_e, k_p, k_d, threshold, limit, **v):
    # The family's value keeps the name ``limit`` (design files store ``values["limit"]``,
    # the command line takes ``--param limit=``); the controller calls it ``torque_limit``.
    q, r = _qr(v)
    return SpongSwingUp(params, k_e, k_p, k_d, threshold, torque_limit=limit, Q=q, R=r)


def _build_ncpfl(params, k_p, k_d):
    return NonCollocatedPFL(params, k_p, k_d)


def _build_comsip_then_lqr(params, Kpt, Kdt, Kpr, Kdr, threshold, variant, **v):
    q, r = _qr(v)
    return ComSipThenLQR(
        ComSip(params, gains=(Kpt, Kdt, Kpr, Kdr), variant=variant), LQR(params, q, r), threshold
    )


def _build_energy_lqr(params, k_p, k_d, k_v, threshold, kick, kick_energy, **v):
    q, r = _qr(v)
    return EnergyLQR(params, k_p, k_d, k_v, threshold, kick, kick_energy, q, r)


def _kp_min(params: AcrobotParams) -> float:
    return gain_bounds(params)["k_P_min"]


def _kd_min(params: AcrobotParams) -> float:
    return gain_bounds(params)["k_D_min"]


_THRESHOLD = "LQR takes over when x̃ᵀSx̃ < threshold"


def _fmt_gains(c: ComSip) -> str:
    return ", ".join(f"{v:g}" for v in c.gains)


def _describe_comsip(c: ComSip) -> str:
    return f"comsip ({c.variant}, gains Kpθ,Kdθ,Kpr,Kdr = {_fmt_gains(c)})"


def _describe_lqr(c: LQR) -> str:
    return f"lqr (K = {', '.join(f'{v:.4g}' for v in c.K)})"


def _describe_spong(c: SpongSwingUp) -> str:
    clip = "" if math.isinf(c.torque_limit) else f"; |τa| <= {c.torque_limit:g} N m"
    return (
        f"spong (k_e = {c.k_e:g}, k_p = {c.k_p:g}, k_d = {c.k_d:g}; LQR when "
        f"x̃ᵀ S x̃ < {c.threshold:g}{clip})"
    )


def _describe_ncpfl(c: NonCollocatedPFL) -> str:
    return f"ncpfl (k_p = {c.k_p:g}, k_d = {c.k_d:g})"


def _describe_comsip_then_lqr(c: ComSipThenLQR) -> str:
    s = c.comsip
    return (
        f"comsip_then_lqr ({s.variant}, gains Kpθ,Kdθ,Kpr,Kdr = {_fmt_gains(s)}; "
        f"LQR when x̃ᵀ S x̃ < {c.threshold:g})"
    )


def _describe_energy_lqr(c: EnergyLQR) -> str:
    return (
        f"energy_lqr (k_p = {c.k_p:.4g}, k_d = {c.k_d:.4g}, k_v = {c.k_v:.4g}, "
        f"kick = {c.kick:g} N m; LQR when x̃ᵀ S x̃ < {c.threshold:g})"
    )


register(
    Family(
        "comsip",
        "CoM-SIP (paper)",
        "the paper's CoM-SIP law, eq. (6)-(28)",
        _GAINS,
        _build_comsip,
        {"variant": tuple(VARIANTS)},
        ComSip,
        _describe_comsip,
    )
)
register(
    Family(
        "lqr",
        "LQR",
        "LQR at upright on the linearisation",
        _LQR_WEIGHTS,
        _build_lqr,
        cls=LQR,
        describe=_describe_lqr,
    )
)
register(
    Family(
        "spong",
        "Spong swing-up → LQR",
        "Spong's energy swing-up with collocated PFL, LQR near upright",
        (
            Parameter("k_e", 5.0, 1e-4, 1e2, "log", "N m/(J rad/s)", "energy-shaping gain"),
            Parameter("k_p", 50.0, 0.1, 1e3, "log", "1/s²", "collocated PD stiffness"),
            Parameter("k_d", 5.0, 0.01, 1e2, "log", "1/s", "collocated PD damping"),
            Parameter("threshold", 1e3, 1e-3, 1e5, "log", "", _THRESHOLD),
            Parameter(
                "limit",
                math.inf,
                1.0,
                1e4,
                "log",
                "N m",
                "own torque clip (the run's torque_limit; default none)",
                searched=False,
            ),
            *_LQR_WEIGHTS,
        ),
        _build_spong,
        cls=SpongSwingUp,
        describe=_describe_spong,
        torque_parameter="limit",
    )
)
register(
    Family(
        "ncpfl",
        "non-collocated PFL",
        "non-collocated partial feedback linearisation of the passive joint",
        (
            Parameter("k_p", 25.0, 0.1, 1e3, "log", "1/s²", "PD stiffness on θp"),
            Parameter("k_d", 10.0, 0.01, 1e2, "log", "1/s", "PD damping on θp"),
        ),
        _build_ncpfl,
        cls=NonCollocatedPFL,
        describe=_describe_ncpfl,
    )
)
register(
    Family(
        "comsip_then_lqr",
        "CoM-SIP → LQR",
        "the paper's CoM-SIP law far from upright, LQR inside its region",
        (
            *_GAINS,
            Parameter("threshold", 50.0, 1e-3, 1e4, "log", "", _THRESHOLD),
            *_LQR_WEIGHTS_SEARCHED,
        ),
        _build_comsip_then_lqr,
        {"variant": tuple(VARIANTS)},
        ComSipThenLQR,
        _describe_comsip_then_lqr,
    )
)
register(
    Family(
        "energy_lqr",
        "energy swing-up (Xin–Kaneda) → LQR",
        "Xin and Kaneda's energy-based swing-up with a hanging-rest kick, LQR near upright",
        (
            Parameter(
                "k_p",
                lambda p: 2.0 * _kp_min(p) + 1.0,
                lambda p: 1.01 * _kp_min(p) + 1.0,
                lambda p: 100.0 * _kp_min(p) + 1.0,
                "log",
                "J²",
                "weight of θa² in W (> k_P_min)",
            ),  # fmt: skip
            Parameter(
                "k_d",
                lambda p: 2.0 * _kd_min(p),
                lambda p: 1.01 * _kd_min(p),
                lambda p: 100.0 * _kd_min(p),
                "log",
                "J² s²",
                "weight of θ̇a² in W (> k_D_min)",
            ),  # fmt: skip
            Parameter("k_v", 1e4, 1.0, 1e7, "log", "J² s", "damping of W"),
            Parameter("threshold", 500.0, 1e-3, 1e4, "log", "", _THRESHOLD),
            Parameter("kick", 20.0, -500.0, 500.0, "symlog", "N m", "torque near hanging rest"),
            Parameter(
                "kick_energy",
                1.0,
                0.0,
                100.0,
                "linear",
                "J",
                "energy band of the kick",
                searched=False,
            ),  # fmt: skip
            *_LQR_WEIGHTS,
        ),
        _build_energy_lqr,
        cls=EnergyLQR,
        describe=_describe_energy_lqr,
    )
)


# The family's value keeps the name ``limit`` (design files store ``values["limit"]``); the
# controller calls it ``torque_limit``.
def _build_mpc(params, limit, horizon, dt_plan, iterations, cold_iterations, guesses, seed,
               q_p, q_a, q_dp, q_da, r, elbow_bound, elbow_weight, rho, knot, amplitude,
               recold_interval, elbow_range=0.0):  # fmt: skip
    return MPC(params, torque_limit=limit, horizon=int(round(horizon)), dt_plan=dt_plan,
               iterations=int(round(iterations)), cold_iterations=int(round(cold_iterations)),
               guesses=int(round(guesses)), seed=int(round(seed)), q=(q_p, q_a, q_dp, q_da),
               r=r, elbow_bound=elbow_bound, elbow_weight=elbow_weight, rho=rho, knot=knot,
               amplitude=amplitude, recold_interval=recold_interval,
               elbow_range=elbow_range)  # fmt: skip


def _describe_mpc(c: MPC) -> str:
    bound = f", |θa − θa(0)| bound {c.elbow_bound:.3g} rad" if c.elbow_bound > 0 else ""
    if c.elbow_range > 0:
        bound = f", elbow range max θa − min θa < {c.elbow_range:.3g} rad"
    return (
        f"mpc (iLQR, H = {c.horizon} × {c.dt_plan * 1e3:g} ms, {c.iterations} it/update, "
        f"|τa| ≤ {c.torque_limit:g} N m{bound}; LQR when x̃ᵀ S x̃ < {c.rho:g})"
    )


register(
    Family(
        "mpc",
        "receding-horizon iLQR → LQR",
        "iLQR re-planned every plan step on the protocol's RK4 step, LQR inside its region",
        (
            Parameter(
                "limit",
                150.0,
                1.0,
                1e4,
                "log",
                "N m",
                "the plan's torque box: the run's torque_limit (this default without one)",
                searched=False,
            ),
            Parameter("horizon", 200.0, 50.0, 400.0, "linear", "steps", "plan steps H"),
            Parameter(
                "dt_plan",
                0.02,
                0.005,
                0.05,
                "log",
                "s",
                "plan step and update period",
                searched=False,
            ),
            Parameter(
                "iterations",
                2.0,
                1.0,
                10.0,
                "linear",
                "",
                "iLQR iterations per update",
                searched=False,
            ),
            Parameter(
                "cold_iterations",
                60.0,
                10.0,
                200.0,
                "linear",
                "",
                "iLQR iterations per cold-start guess",
                searched=False,
            ),
            Parameter(
                "guesses", 6.0, 1.0, 20.0, "linear", "", "cold-start guesses", searched=False
            ),
            Parameter("seed", 0.0, 0.0, 1e6, "linear", "", "seed of the guesses", searched=False),
            Parameter("q_p", 1.0, 0.01, 100.0, "log", "1/rad²", "plan weight on θp"),
            Parameter("q_a", 1.0, 0.01, 100.0, "log", "1/rad²", "plan weight on θa"),
            Parameter("q_dp", 0.05, 1e-3, 10.0, "log", "s²/rad²", "plan weight on θ̇p"),
            Parameter("q_da", 0.05, 1e-3, 10.0, "log", "s²/rad²", "plan weight on θ̇a"),
            Parameter("r", 10.0, 0.01, 1e3, "log", "", "plan weight on (τa / limit)²"),
            Parameter(
                "elbow_bound",
                0.0,
                0.0,
                20.0,
                "linear",
                "rad",
                "bound on |θa − θa(0)| (0: none)",
                searched=False,
            ),
            Parameter(
                "elbow_weight",
                1e3,
                1.0,
                1e6,
                "log",
                "",
                "weight of the elbow penalty",
                searched=False,
            ),
            Parameter(
                "rho", 0.99, 1e-3, 1e3, "log", "", "verified level of the catch LQR", searched=False
            ),
            Parameter("knot", 0.5, 0.05, 2.0, "log", "s", "knot spacing of the guesses"),
            Parameter("amplitude", 0.3, 0.01, 1.0, "log", "", "guess amplitude / limit"),
            Parameter(
                "recold_interval",
                1.0,
                0.1,
                10.0,
                "log",
                "s",
                "a plan missing the catch this long is replaced",
                searched=False,
            ),
            Parameter(
                "elbow_range",
                0.0,
                0.0,
                20.0,
                "linear",
                "rad",
                "bound on the run's elbow range max θa − min θa (0: none; not with elbow_bound)",
                searched=False,
            ),
        ),  # fmt: skip
        _build_mpc,
        cls=MPC,
        describe=_describe_mpc,
        torque_parameter="limit",
    )
)


#: Names of the registered families (``--controller`` choices), in registry order.
CONTROLLER_NAMES: tuple[str, ...] = tuple(FAMILIES)
#: The names whose controller uses the CoM-SIP gains and the E/G variant.
COMSIP_NAMES: tuple[str, ...] = ("comsip", "comsip_then_lqr")


def make_controller(
    name: str,
    params: AcrobotParams,
    gains: Sequence[float] | None = None,
    variant: str = "literal",
    *,
    threshold: float | None = None,
    values: Mapping[str, float] | Sequence[float] | None = None,
    torque_limit: float | None = None,
) -> Controller:
    """The controller called ``name``, on the model ``params``, with its defaults.

    Parameters
    ----------
    name : str
        A key of :data:`FAMILIES`: ``comsip`` (:class:`ComSip`), ``lqr`` (:class:`LQR`,
        ``Q = diag(10, 10, 1, 1)``, ``R = 1``), ``spong`` (:class:`SpongSwingUp`, Drake's
        gains), ``ncpfl`` (:class:`NonCollocatedPFL`), ``comsip_then_lqr``
        (:class:`ComSipThenLQR`), ``energy_lqr`` (:class:`EnergyLQR`).
    params : AcrobotParams
        The model the controller believes in.
    gains : (float, float, float, float), optional
        ``(Kpθ, Kdθ, Kpr, Kdr)`` [N m/rad, N m s/rad, N/m, N s/m] of the CoM-SIP part;
        default :data:`~acrobot.controllers.com_sip.PAPER_GAINS`. Only for
        :data:`COMSIP_NAMES`.
    variant : {"literal", "consistent"}
        Reading of the paper's E and G. ``"literal"`` (the default) is accepted by every
        controller; ``"consistent"`` only by :data:`COMSIP_NAMES`.
    threshold : float, optional
        The LQR switch level of a family that has one.
    values : mapping or vector, optional
        Any of the family's parameters (:meth:`~acrobot.controllers.family.Family.values`);
        ``gains`` and ``threshold`` override the matching entries.
    torque_limit : float, optional
        The torque limit [N m] of the runs it is made for: a family's own clip
        (:attr:`~acrobot.controllers.family.Family.torque_parameter`, ``spong``'s ``limit``,
        ``mpc``'s plan box) is ``min(value, torque_limit)``, by default ``torque_limit``
        (:meth:`~acrobot.controllers.family.Family.run_values`).
        The controller is not saturated: the run clips (``simulate(..., torque_limit=)``).

    Returns
    -------
    controller
        A callable ``ctrl(t, x) -> τa`` [N m] with a ``kernel_spec()``.

    Raises
    ------
    ValueError
        Unknown name or variant, or an option the named controller does not take.
    """
    fam = family(name)
    if variant not in VARIANTS:
        raise ValueError(f"unknown variant {variant!r} (choose {', '.join(VARIANTS)})")
    if name not in COMSIP_NAMES and (gains is not None or variant != "literal"):
        raise ValueError(
            f"gains and variant apply to the controllers {' and '.join(COMSIP_NAMES)} only, "
            f"not {name}"
        )
    if threshold is not None and "threshold" not in fam.names:
        raise ValueError(f"threshold applies to {name} only if it has one; {name} has none")
    v: dict[str, float]
    if values is None:
        v = {}
    elif isinstance(values, Mapping):
        v = dict(values)
    else:
        v = fam.values(values, params)
    if gains is not None:
        g = tuple(float(x) for x in gains)
        if len(g) != 4:
            raise ValueError(f"gains must be 4 numbers (Kpθ, Kdθ, Kpr, Kdr), got {len(g)}")
        v.update(zip(("Kpt", "Kdt", "Kpr", "Kdr"), g, strict=True))
    if threshold is not None:
        v["threshold"] = float(threshold)
    options: dict[str, Any] = {"variant": variant} if "variant" in fam.options else {}
    return fam.build(params, v, torque_limit=torque_limit, **options)


def family_of(controller: Any) -> Family | None:
    """The family whose builder makes controllers of ``controller``'s class (a
    :class:`~acrobot.controllers.Saturated` is looked through), or None."""
    from .base import Saturated

    while isinstance(controller, Saturated):
        controller = controller.inner
    for fam in FAMILIES.values():
        if fam.cls is not None and type(controller) is fam.cls:
            return fam
    return None


def describe_controller(controller: Any) -> str:
    """One line naming a controller and its settings: its family's ``describe``, a
    :class:`~acrobot.controllers.Saturated` clip appended; ``repr`` for a foreign one."""
    from .base import Saturated

    if isinstance(controller, Saturated):
        return f"{describe_controller(controller.inner)}, |τa| <= {controller.torque_limit:g} N m"
    fam = family_of(controller)
    if fam is not None and fam.describe is not None:
        return fam.describe(controller)
    return repr(controller)
