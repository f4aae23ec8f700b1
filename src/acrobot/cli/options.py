"""The option groups of the ``acrobot`` subcommands, each declared once.

Every group is an ``add_*`` that adds the options to a parser and a ``*_from_args`` that
builds the object from the parsed namespace:

- the plant: :func:`add_plant`, :func:`plant_from_args`, :func:`plant_label`
  (``--preset``, ``--params FILE.toml``);
- the controller, from the registry :data:`acrobot.controllers.FAMILIES` (a new family needs
  no edit here): :func:`add_controller`, :func:`controller_from_args`,
  :func:`controllers_from_args`, :func:`controller_label` (``--controller NAME`` or
  ``--controllers NAME,...``, ``--param NAME=VALUE,...`` for any parameter of the family,
  the shorthands ``--gains``, ``--variant``, ``--lqr-threshold``, and ``--design FILE``);
- the run: :func:`add_run` (``--t-final``, ``--dt``, ``--torque-limit``, ``--workers``,
  ``--seed``, ``--max-memory``);
- the kernel: :func:`add_precision`, :func:`precision_from_args`, :func:`precision_label`
  (``--fast``: the SIMD batch kernel, ``precision="fast"``);
- the convergence criterion: :func:`add_criterion`, :func:`criterion_from_args`;
- the outputs: :func:`add_output` (``--plot``, ``--save``, ``--markdown``, ``--csv``, ...),
  each a kind of :data:`OUTPUT_KINDS`;
- the grid axes of the one grid grammar (:data:`~acrobot.cli._common.GRID_RULE`):
  :func:`add_grid_axis`.

Units on the command line: angles in degrees, rates in deg/s, everywhere; the objects built
here are in the package's convention (rad, rad/s).
"""

from __future__ import annotations

import argparse
import math
from typing import Any

from ..controllers import FAMILIES, PAPER_GAINS, describe_controller, family, make_controller
from ..criteria import ConvergenceCriterion
from ..params import PRESETS, AcrobotParams
from ._common import (
    GRID_RULE,
    byte_size,
    grid_axis,
    nonnegative_int,
    number_list,
    output_path,
    positive_float,
    positive_int,
)
from ._user import add_controller_data, controller_choice, user_controller
from .validate import CONTROLLER_RULE, check_controller_options

__all__ = [
    "CONTROLLER_NAMES",
    "OUTPUT_KINDS",
    "PLOT_SUFFIXES",
    "DEFAULT_MAX_MEMORY",
    "add_plant",
    "plant_from_args",
    "plant_label",
    "add_controller",
    "add_variant",
    "controller_from_args",
    "controllers_from_args",
    "controller_label",
    "add_run",
    "add_precision",
    "precision_from_args",
    "precision_label",
    "add_criterion",
    "criterion_from_args",
    "add_output",
    "add_grid_axis",
]

#: Names of the controller families (``--controller`` choices), in registry order.
CONTROLLER_NAMES: tuple[str, ...] = tuple(FAMILIES)
PLOT_SUFFIXES = (".png", ".pdf", ".svg")
#: Output kinds of :func:`add_output`: the suffixes each accepts.
OUTPUT_KINDS: dict[str, tuple[str, ...]] = {
    "plot": PLOT_SUFFIXES,
    "animation": (".gif",),
    "trajectory": (".npz", ".csv"),
    "markdown": (".md",),
    "csv": (".csv",),
    "study": (".db", ".sqlite", ".sqlite3"),
    "design": (".json",),
}
#: Default ``--max-memory``: the estimated working memory of a request; with the interpreter,
#: NumPy, numba and matplotlib (about 0.3 GB) the largest accepted request stays under 2 GB
#: resident (tests/test_validation.py measures it).
DEFAULT_MAX_MEMORY = 1_500 * 2**20

_GAIN_NAMES = ("Kpt", "Kdt", "Kpr", "Kdr")


# ----------------------------------------------------------------------------- the plant
def add_plant(
    parser: argparse.ArgumentParser, *, default: str = "paper", title: str = "plant"
) -> argparse._MutuallyExclusiveGroup:
    """Add ``--preset NAME`` and ``--params FILE.toml`` (mutually exclusive) to ``parser``.

    Both parse to ``None`` when not given, so a command can tell whether either was (a
    ``--design`` file's plant is used only if neither is; ``kapitza --from`` refuses them).

    Parameters
    ----------
    parser : argparse.ArgumentParser
    default : str
        The preset :func:`plant_from_args` uses when neither option is given.
    title : str
        Title of the option group in ``--help``.

    Returns
    -------
    The mutually exclusive group (dests ``preset``, ``params``).
    """
    if default not in PRESETS:
        raise ValueError(f"unknown default preset {default!r}")
    parser.set_defaults(_default_preset=default)
    group = parser.add_argument_group(title).add_mutually_exclusive_group()
    group.add_argument("--preset", choices=sorted(PRESETS),
                       help=f"parameter preset (default: {default})")  # fmt: skip
    group.add_argument("--params", metavar="FILE.toml",
                       help="parameters from a TOML file (AcrobotParams.from_toml)")  # fmt: skip
    return group


def _design(args: argparse.Namespace) -> Any:
    """The loaded ``--design`` file (loaded once, kept on ``args``), or None."""
    path = getattr(args, "design", None)
    if path is None:
        return None
    if getattr(args, "_design_obj", None) is None:
        from .. import design  # the design-file reader (acrobot.design.load)

        args._design_obj = design.load(path)
    return args._design_obj


def plant_from_args(args: argparse.Namespace) -> AcrobotParams:
    """The plant: ``--params`` file, else ``--preset``, else the ``--design`` file's plant,
    else the command's default preset.

    Raises
    ------
    ValueError
        ``--preset``/``--params`` naming another plant than the ``--design`` file's (a design
        runs on its own plant, :data:`~acrobot.cli.validate.CONTROLLER_RULE`).
    """
    d = _design(args)
    if args.params is not None:
        params = AcrobotParams.from_toml(args.params)
    elif args.preset is not None:
        params = AcrobotParams.preset(args.preset)
    elif d is not None:
        return d.params
    else:
        return AcrobotParams.preset(plant_label(args))
    if d is not None:
        opt = f"--params {args.params}" if args.params is not None else f"--preset {args.preset}"
        check_design_plant(d, params, args.design, opt, drop=opt.split()[0])
    return params


def check_design_plant(
    d: Any, params: AcrobotParams, path: Any, what: str, drop: str | None = None
) -> None:
    """Refuse design ``d`` (file ``path``) on a plant ``params`` other than its own (``what``
    names where that plant came from, ``drop`` the option to drop): a design's controller
    holds its plant's model, so it runs on that plant only."""
    if d.params != params:
        diff = [k for k, v in params.to_dict().items() if d.params.to_dict().get(k) != v]
        raise ValueError(
            f"{path} was designed for another plant than {what} (they differ in "
            f"{', '.join(diff)}): a design runs on its own plant"
            + (f" (drop {drop})" if drop else "")
        )


def plant_label(args: argparse.Namespace) -> str:
    """Where the plant came from, for the printed header: the TOML path, the preset name or
    the design file."""
    if args.params is not None:
        return str(args.params)
    if args.preset is None and getattr(args, "design", None) is not None:
        return f"{args.design} (design)"
    return args._default_preset if args.preset is None else args.preset


# ------------------------------------------------------------------------ the controller
def _assignments(text: str) -> dict[str, float]:
    """Argument type of ``--param``: ``NAME=VALUE[,NAME=VALUE...]``."""
    out: dict[str, float] = {}
    for item in text.split(","):
        name, sep, value = item.partition("=")
        name = name.strip()
        if not sep or not name.isidentifier():
            raise argparse.ArgumentTypeError(
                f"expected NAME=VALUE pairs separated by commas, got {item.strip()!r} in {text!r}"
            )
        (out[name],) = number_list(1, name)(value)
    return out


def add_controller(
    parser: argparse.ArgumentParser,
    default: str | tuple[str, ...] = "comsip",
    choices: tuple[str, ...] | None = None,
    *,
    many: bool = False,
    default_gains: tuple[float, float, float, float] = PAPER_GAINS,
    design: bool = True,
    title: str = "controller",
) -> argparse._ArgumentGroup:
    """Add the controller options; :func:`controller_from_args` (or, with ``many``,
    :func:`controllers_from_args`) reads them.

    ``--controller NAME`` (``many``: ``--controllers NAME,...``; absent if ``choices`` has one
    name), ``--param NAME=VALUE[,...]`` (repeatable; any parameter of the family, see
    ``acrobot.controllers.FAMILIES``), the shorthands ``--gains KPT,KDT,KPR,KDR`` (the
    CoM-SIP gains), ``--lqr-threshold COST`` (``threshold=``) and ``--variant`` (the option
    of the families that have one), and ``--design FILE`` (a saved design: its controller, and
    its plant and torque limit unless given).

    Parameters
    ----------
    parser : argparse.ArgumentParser
    default : str or tuple of str
        Default controller name (``many``: names).
    choices : tuple of str, optional
        Family names the command accepts (default: every registered family).
    many : bool
        Several controllers (``--controllers``): ``--param`` then applies to each that has
        the parameter.
    default_gains : (float, float, float, float)
        CoM-SIP gains when neither ``--gains`` nor ``--param Kpt=...`` gives them.
    design : bool
        Whether ``--design`` is offered.
    title : str

    Returns
    -------
    The option group, to which a command may add its own controller options.
    """
    choices = CONTROLLER_NAMES if choices is None else tuple(choices)
    defaults = (default,) if isinstance(default, str) else tuple(default)
    unknown = [c for c in (*choices, *defaults) if c not in FAMILIES]
    if unknown or not set(defaults) <= set(choices):
        raise ValueError(f"unknown controller choices {unknown} or default {default!r}")
    group = parser.add_argument_group(title, description=CONTROLLER_RULE)
    parser.set_defaults(_default_gains=tuple(default_gains), _choices=choices, _many=many)
    if many:
        group.add_argument(
            "--controllers", type=_name_list(choices), default=defaults, metavar="NAME,...",
            help=f"controllers, any of {','.join(choices)} (default: {','.join(defaults)})",
        )  # fmt: skip
    elif len(choices) > 1:
        group.add_argument(
            "--controller", type=controller_choice(choices), default=default,
            metavar="NAME|MODULE:FUNCTION",
            help=f"controller family: {', '.join(choices)} (default: {default}); lqr: Q = "
            "diag(10,10,1,1), R = 1; or module:function, your own @numba.njit controller",
        )  # fmt: skip
        add_controller_data(group)
    if not many:
        parser.set_defaults(controller=defaults[0])
    group.add_argument(
        "--param", type=_assignments, action="append", metavar="NAME=VALUE,...",
        help="any parameter of the controller family (e.g. k_p=30,k_d=8); repeatable",
    )  # fmt: skip
    with_gains = [c for c in choices if set(_GAIN_NAMES) <= set(FAMILIES[c].names)]
    if with_gains:
        group.add_argument(
            "--gains", type=number_list(4, "KPT,KDT,KPR,KDR"), metavar="KPT,KDT,KPR,KDR",
            help=f"{'/'.join(with_gains)} gains Kpθ,Kdθ,Kpr,Kdr, short for --param "
            f"Kpt=..,Kdt=..,Kpr=..,Kdr=.. (default: {','.join(f'{v:g}' for v in default_gains)})",
        )  # fmt: skip
    add_variant(group, choices)
    with_threshold = [c for c in choices if "threshold" in FAMILIES[c].names]
    if with_threshold and not (choices == ("comsip",)):
        group.add_argument(
            "--lqr-threshold", type=positive_float, metavar="COST",
            help=f"{'/'.join(with_threshold)}: LQR takes over when x̃ᵀ S x̃ < COST, short for "
            "--param threshold=COST",
        )  # fmt: skip
    if design:
        group.add_argument(
            "--design", metavar="FILE",
            help="a saved controller design (acrobot.design.load): its controller, plant and "
            "torque limit (an explicit --torque-limit replaces the limit); not with the "
            "family options above",
        )  # fmt: skip
    return group


def add_variant(group: Any, choices: tuple[str, ...] = ("comsip",), default: str | None = None):
    """Add ``--variant`` (the option of the families among ``choices`` that have one, e.g. the
    CoM-SIP reading of E and G); None when not given, so a command can tell."""
    variants = sorted({v for c in choices for v in FAMILIES[c].options.get("variant", ())})
    if variants:
        group.add_argument("--variant", choices=variants, default=default,
                           help="comsip reading of E and G (default: literal)")  # fmt: skip


def _name_list(choices: tuple[str, ...]):
    def parse(text: str) -> tuple[str, ...]:
        names = tuple(s.strip() for s in text.split(","))
        unknown = [s for s in names if s not in choices]
        if unknown:
            raise argparse.ArgumentTypeError(
                f"unknown controller name(s) {', '.join(repr(s) for s in unknown)} "
                f"(choose from {','.join(choices)})"
            )
        if len(set(names)) != len(names):
            raise argparse.ArgumentTypeError(f"a controller is named twice in {text!r}")
        return names

    parse.__name__ = "controller names"
    return parse


def _values_given(args: argparse.Namespace) -> tuple[dict[str, float], dict[str, str]]:
    """``{parameter: value}`` and ``{parameter: option that gave it}`` from ``--param``,
    ``--gains`` and ``--lqr-threshold``."""
    values: dict[str, float] = {}
    source: dict[str, str] = {}
    for d in getattr(args, "param", None) or ():
        for k, v in d.items():
            values[k], source[k] = v, "--param"
    gains = getattr(args, "gains", None)
    if gains is not None:
        for k, v in zip(_GAIN_NAMES, gains, strict=True):
            values[k], source[k] = v, "--gains"
    threshold = getattr(args, "lqr_threshold", None)
    if threshold is not None:
        values["threshold"], source["threshold"] = threshold, "--lqr-threshold"
    return values, source


def _build(name: str, args, params: AcrobotParams, values, *, strict: bool) -> Any:
    """Family ``name`` with the given values it has (``strict``: every one must be its)."""
    fam = family(name)
    mine = {k: v for k, v in values.items() if k in fam.names}
    if strict:
        _, source = _values_given(args)
        foreign = [k for k in values if k not in mine]
        if foreign:
            opts = sorted({source[k] for k in foreign})
            raise ValueError(
                f"{'/'.join(opts)}: {name} has no parameter {', '.join(foreign)} "
                f"(it has {', '.join(fam.names) or 'none'}; see --help)"
            )
    if set(_GAIN_NAMES) <= set(fam.names):
        for k, v in zip(_GAIN_NAMES, args._default_gains, strict=True):
            mine.setdefault(k, float(v))
    variant = getattr(args, "variant", None)
    if variant is not None and "variant" not in fam.options:
        if strict:
            raise ValueError(f"--variant applies to controllers with a variant, not {name}")
        variant = None
    return make_controller(
        name,
        params,
        variant=variant or "literal",
        values=mine,
        torque_limit=torque_limit_from_args(args),
    )


def controller_from_args(args: argparse.Namespace, params: AcrobotParams) -> Any:
    """The controller of :func:`add_controller` (one controller), on the model ``params``.

    Raises
    ------
    ValueError
        A parameter (``--param``, ``--gains``, ``--lqr-threshold``) or ``--variant`` the
        family does not have; controller options together with ``--design``.
    """
    check_controller_options(args)  # the one rule (acrobot.cli.validate.CONTROLLER_RULE)
    d = _design(args)
    if d is not None:
        return d.controller_under(torque_limit_from_args(args))  # the run clips to it
    user = user_controller(args) if "controller_data" in args else None  # module:function
    if user is not None:
        return user
    values, _ = _values_given(args)
    return _build(args.controller, args, params, values, strict=True)


def controllers_from_args(args: argparse.Namespace, params: AcrobotParams) -> dict[str, Any]:
    """The controllers of :func:`add_controller` with ``many=True``, by name, each on the
    model ``params``; a ``--design`` file's controller is added under the name ``design``.

    Raises
    ------
    ValueError
        A parameter or ``--variant`` that none of the named controllers has.
    """
    check_controller_options(args)
    values, source = _values_given(args)
    names = args.controllers
    have = {k for n in names for k in family(n).names}
    foreign = [k for k in values if k not in have]
    if foreign:
        opts = sorted({source[k] for k in foreign})
        raise ValueError(
            f"{'/'.join(opts)}: none of {','.join(names)} has parameter {', '.join(foreign)}"
        )
    if getattr(args, "variant", None) is not None and not any(
        "variant" in family(n).options for n in names
    ):
        raise ValueError(f"--variant applies to controllers with a variant, not {','.join(names)}")
    out = {n: _build(n, args, params, values, strict=False) for n in names}
    d = _design(args)
    if d is not None:
        out["design"] = d.controller_under(torque_limit_from_args(args))  # the run clips
    return out


def controller_label(ctrl: Any) -> str:
    """One line naming a controller and its settings (its family's ``describe``)."""
    return describe_controller(ctrl)


# ------------------------------------------------------------------------------ the run
def add_run(
    parser: argparse.ArgumentParser,
    *,
    t_final: float | None,
    dt: float | None = 1e-3,
    torque_limit: bool = True,
    workers: str | None = "numba threads of a local run (default: all)",
    seed: str | None = None,
    max_memory: bool = True,
    title: str = "run",
) -> argparse._ArgumentGroup:
    """Add the run options to a new group ``title`` and return it.

    Parameters
    ----------
    t_final, dt : float or None
        Defaults of ``--t-final`` and ``--dt`` [s]; None: the command's configuration decides
        (the option then parses to None when not given).
    torque_limit : bool
        Add ``--torque-limit NM`` (default None: no clip, or the ``--design`` file's).
    workers : str or None
        Help text of ``--workers N`` (None: no such option).
    seed : str or None
        Help text of ``--seed N`` (an integer >= 0, default 0; None: no such option).
    max_memory : bool
        Add ``--max-memory SIZE`` (:data:`DEFAULT_MAX_MEMORY`).
    """
    g = parser.add_argument_group(title)
    dflt = "(default: from the configuration)"
    g.add_argument(
        "--t-final", type=positive_float, default=t_final, metavar="S",
        help=f"duration [s] {dflt if t_final is None else f'(default: {t_final:g})'}",
    )  # fmt: skip
    if dt is not False:
        g.add_argument(
            "--dt", type=positive_float, default=dt, metavar="S",
            help=f"RK4 step, the torque held over it [s] "
            f"{dflt if dt is None else f'(default: {dt:g})'}",
        )  # fmt: skip
    if torque_limit:
        g.add_argument("--torque-limit", type=positive_float, metavar="NM",
                       help="clip the elbow torque to ±NM [N m]")  # fmt: skip
    if workers is not None:
        g.add_argument("--workers", type=positive_int, metavar="N", help=workers)
    if seed is not None:
        g.add_argument("--seed", type=nonnegative_int, default=0, metavar="N", help=seed)
    if max_memory:
        g.add_argument(
            "--max-memory", type=byte_size, default=DEFAULT_MAX_MEMORY, metavar="SIZE",
            help="refuse requests whose estimated memory is above SIZE, before any work "
            f"(default: {DEFAULT_MAX_MEMORY / 2**30:.3g}G)",
        )  # fmt: skip
    return g


def add_precision(group: Any, note: str = "") -> None:
    """Add ``--fast`` to ``group`` (a parser or an option group): run on the SIMD batch
    kernel (``precision="fast"`` of :func:`acrobot.batch.simulate_many`) instead of the
    bit-exact scalar one. ``note``: what the command does differently with it."""
    group.add_argument(
        "--fast", action="store_true",
        help="run on the SIMD kernel (precision='fast': several times faster, states equal "
        "to rounding, so a chaotic run's outcome may differ; default: the exact kernel)"
        + (f"; {note}" if note else ""),
    )  # fmt: skip


def precision_from_args(args: argparse.Namespace) -> str:
    """``"fast"`` with ``--fast`` (:func:`add_precision`), else ``"exact"``."""
    return "fast" if getattr(args, "fast", False) else "exact"


def precision_label(precision: str) -> str:
    """The kernel, for the printed headers: ``exact kernel`` or ``fast SIMD kernel``."""
    return "fast SIMD kernel" if precision == "fast" else "exact kernel"


def torque_limit_from_args(args: argparse.Namespace) -> float | None:
    """``--torque-limit``, else the ``--design`` file's torque limit, else None."""
    if getattr(args, "torque_limit", None) is not None:
        return args.torque_limit
    d = _design(args)
    return None if d is None else d.torque_limit


# ------------------------------------------------------------------------- the criterion
def add_criterion(
    parser: argparse.ArgumentParser | argparse._ArgumentGroup,
    *,
    title: str = "convergence criterion",
) -> argparse._ArgumentGroup:
    """Add ``--angle-tol-deg`` (alias ``--angle-tol``), ``--rate-tol`` [deg/s] and ``--hold``.

    Defaults are those of :class:`~acrobot.criteria.ConvergenceCriterion`.

    Parameters
    ----------
    parser : argparse.ArgumentParser or argument group
        A parser gets a new group called ``title``; a group gets the options itself.
    """
    d = ConvergenceCriterion()
    group = (
        parser.add_argument_group(title) if isinstance(parser, argparse.ArgumentParser) else parser
    )
    group.add_argument(
        "--angle-tol-deg", "--angle-tol", dest="angle_tol_deg", type=positive_float,
        default=d.angle_tol_deg, metavar="DEG",
        help=f"converged: |θp|, |θa| below this [deg] (default: {d.angle_tol_deg:g})",
    )  # fmt: skip
    group.add_argument(
        "--rate-tol", type=positive_float, default=None, metavar="DEG_S",
        help="converged: |θ̇p|, |θ̇a| below this [deg/s] "
        f"(default: {math.degrees(d.rate_tol):.4g}, i.e. {d.rate_tol:g} rad/s)",
    )  # fmt: skip
    group.add_argument(
        "--hold", type=positive_float, default=d.hold, metavar="S",
        help=f"converged: inside the box over the last S seconds (default: {d.hold:g})",
    )  # fmt: skip
    return group


def criterion_from_args(args: argparse.Namespace) -> ConvergenceCriterion:
    """The :class:`~acrobot.criteria.ConvergenceCriterion` of :func:`add_criterion`."""
    rate = ConvergenceCriterion().rate_tol if args.rate_tol is None else math.radians(args.rate_tol)
    return ConvergenceCriterion(args.angle_tol_deg, rate, args.hold)


# --------------------------------------------------------------------------- the outputs
def add_output(group: Any, flag: str, kind: str, help: str, *, metavar: str | None = None) -> None:
    """Add an output-file option ``flag`` of ``kind`` (:data:`OUTPUT_KINDS`) to ``group``:
    checked at parse time (not empty, not a directory, known suffix, writable directory) and
    written atomically by :class:`acrobot.cli.validate.Outputs`."""
    suffixes = OUTPUT_KINDS[kind]
    group.add_argument(
        flag, type=output_path(suffixes), metavar=metavar or f"OUT{suffixes[0]}",
        help=f"{help} ({', '.join(suffixes)})",
    )  # fmt: skip


# ------------------------------------------------------------------------------ the grid
def add_grid_axis(
    group: Any, flag: str, default: tuple, what: str, unit: str = "deg", *,
    count_optional: bool = False,
) -> None:  # fmt: skip
    """Add a grid-axis option ``flag`` (``LO,HI,N``, :data:`~acrobot.cli._common.GRID_RULE`)."""
    lo, hi, n = default
    shown = f"{lo:g},{hi:g}" + ("" if n is None else f",{n}")
    group.add_argument(
        flag, type=grid_axis(count_optional=count_optional), default=default,
        metavar="LO,HI[,N]" if count_optional else "LO,HI,N",
        help=f"{what}: N points from LO to HI, ends included [{unit}] (default: {shown})",
    )  # fmt: skip


def grid_epilog(example: str) -> str:
    """The epilog of a command with a grid: the grid rule and an example."""
    return f"{GRID_RULE} Example: {example}"
