"""Helpers shared by the ``acrobot`` subcommands.

- :class:`Parser`: an :class:`argparse.ArgumentParser` whose usage errors are ONE line on
  stderr (``acrobot <cmd>: error: ... (see 'acrobot <cmd> --help')``), exit code 2, and that
  accepts negative numbers and number lists as option values (``--x0 -10,-35,0,0``).
- Argument types that validate at parse time: :func:`number_list`, :func:`positive_float`,
  :func:`positive_int`, :func:`output_path`.
- :func:`one_line`: squeeze an error message onto one line.
- Option sets shared by the subcommands, each an ``add_*`` that adds the options and a
  ``*_from_args`` that builds the object: the plant (:func:`add_plant_arguments`,
  :func:`plant_from_args`, :func:`plant_label`), the controller
  (:func:`add_controller_arguments`, :func:`add_variant_argument`,
  :func:`controller_from_args`, :func:`controller_label`) and the convergence criterion
  (:func:`add_criterion_arguments`, :func:`criterion_from_args`).
- :data:`EXIT_ERROR` (2), :data:`EXIT_INTERRUPTED` (130), :data:`EXIT_BROKEN_PIPE` (141).
"""

from __future__ import annotations

import argparse
import math
import os
import re
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, NoReturn

from ..controllers import (
    COMSIP_NAMES,
    CONTROLLER_NAMES,
    LQR,
    PAPER_GAINS,
    VARIANTS,
    Compiled,
    ComSip,
    ComSipThenLQR,
    EnergyLQR,
    NonCollocatedPFL,
    Saturated,
    SpongSwingUp,
    make_controller,
)
from ..criteria import ConvergenceCriterion
from ..params import PRESETS, AcrobotParams
from ._user import add_controller_data, controller_choice, user_controller

__all__ = [
    "EXIT_ERROR",
    "EXIT_INTERRUPTED",
    "EXIT_BROKEN_PIPE",
    "Parser",
    "number_list",
    "positive_float",
    "positive_int",
    "output_path",
    "one_line",
    "print_error",
    "CONTROLLER_NAMES",
    "add_plant_arguments",
    "plant_from_args",
    "plant_label",
    "add_variant_argument",
    "add_controller_arguments",
    "controller_from_args",
    "controller_label",
    "add_criterion_arguments",
    "criterion_from_args",
]

#: Exit code for bad input, a failed run or an unwritable output (argparse's own code).
EXIT_ERROR = 2
#: Exit code after Ctrl-C (128 + SIGINT).
EXIT_INTERRUPTED = 130
#: Exit code when stdout is closed by its reader (128 + SIGPIPE, as a shell reports it).
EXIT_BROKEN_PIPE = 141

# An option value that starts with "-" followed by a digit or ".digit" is a value, not an
# option: "-10,-35,0,0", "-1e-3", "-.5" (argparse's own pattern only knows "-3" and "-3.5").
_NEGATIVE_VALUE = re.compile(r"^-\.?\d")


class Parser(argparse.ArgumentParser):
    """ArgumentParser with one-line usage errors (exit 2) and negative-list values.

    Subparsers made from it with ``add_subparsers`` are of this class too.
    """

    def __init__(self, *args, **kwargs) -> None:
        kwargs.setdefault("allow_abbrev", False)
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = _NEGATIVE_VALUE

    def error(self, message: str) -> NoReturn:
        """Print one line ``<prog>: error: <message>`` on stderr and exit with code 2."""
        self.exit(EXIT_ERROR, f"{self.prog}: error: {one_line(message)} (see '{self.prog} -h')\n")


def one_line(message: object) -> str:
    """``str(message)`` with every run of whitespace (newlines included) made one space."""
    text = " ".join(str(message).split())
    return text or type(message).__name__


def _floats(text: str, n: int, what: str) -> tuple[float, ...]:
    parts = [s.strip() for s in text.split(",")]
    if len(parts) != n:
        raise argparse.ArgumentTypeError(
            f"expected {n} comma-separated numbers ({what}), got {len(parts)} in {text!r}"
        )
    vals = []
    for s in parts:
        try:
            v = float(s)
        except ValueError:
            raise argparse.ArgumentTypeError(f"not a number: {s!r} in {text!r}") from None
        if not math.isfinite(v):
            raise argparse.ArgumentTypeError(f"must be finite, got {s!r} in {text!r}")
        vals.append(v)
    return tuple(vals)


def number_list(n: int, what: str) -> Callable[[str], tuple[float, ...]]:
    """Argument type: exactly ``n`` finite comma-separated numbers.

    Parameters
    ----------
    n : int
        Number of entries.
    what : str
        Their names, for the error message (e.g. ``"THP,THA,DTHP,DTHA"``).

    Returns
    -------
    callable ``str -> tuple[float, ...]`` of length ``n``, raising
    :class:`argparse.ArgumentTypeError` on a malformed, missing or non-finite entry.
    """

    def parse(text: str) -> tuple[float, ...]:
        return _floats(text, n, what)

    parse.__name__ = f"{n} numbers"
    return parse


def positive_float(text: str) -> float:
    """Argument type: a finite number > 0."""
    (v,) = _floats(text, 1, "a positive number")
    if not v > 0:
        raise argparse.ArgumentTypeError(f"must be positive, got {text!r}")
    return v


def positive_int(text: str) -> int:
    """Argument type: an integer > 0."""
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
    if v <= 0:
        raise argparse.ArgumentTypeError(f"must be positive, got {text!r}")
    return v


def output_path(suffixes: Sequence[str]) -> Callable[[str], Path]:
    """Argument type: a file to write, checked before any work is done.

    The suffix must be one of ``suffixes`` (lower case, with the dot); the parent directory
    must exist and be writable; the path must not be a directory.

    Returns
    -------
    callable ``str -> Path``, raising :class:`argparse.ArgumentTypeError`.
    """
    allowed = tuple(suffixes)

    def parse(text: str) -> Path:
        path = Path(text)
        if path.is_dir():
            raise argparse.ArgumentTypeError(f"{text!r} is a directory")
        if path.suffix not in allowed:
            raise argparse.ArgumentTypeError(
                f"unknown output suffix {path.suffix or '(none)'!r} in {text!r} "
                f"(use {', '.join(allowed)})"
            )
        parent = path.parent
        if not parent.is_dir():
            raise argparse.ArgumentTypeError(f"cannot write {text!r}: no directory {str(parent)!r}")
        if not os.access(parent, os.W_OK) or (path.exists() and not os.access(path, os.W_OK)):
            raise argparse.ArgumentTypeError(f"cannot write {text!r}: permission denied")
        return path

    parse.__name__ = "output path"
    return parse


def print_error(prog: str, message: object) -> None:
    """Print ``<prog>: error: <message>`` as one line on stderr."""
    print(f"{prog}: error: {one_line(message)}", file=sys.stderr)


# ----------------------------------------------------------------------------- the plant
def add_plant_arguments(
    parser: argparse.ArgumentParser, *, default: str = "paper", title: str = "plant"
) -> argparse._MutuallyExclusiveGroup:
    """Add ``--preset NAME`` and ``--params FILE.toml`` (mutually exclusive) to ``parser``.

    Both options parse to ``None`` when not given, so a command can tell whether either was
    (``acrobot kapitza --from`` refuses them), and so argparse sees ``--preset paper
    --params F`` as a conflict also in-process (it skips values identical to the default).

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
    group.add_argument(
        "--preset",
        choices=sorted(PRESETS),
        help=f"parameter preset (default: {default})",
    )
    group.add_argument(
        "--params",
        metavar="FILE.toml",
        help="parameters from a TOML file (AcrobotParams.from_toml)",
    )
    return group


def plant_from_args(args: argparse.Namespace) -> AcrobotParams:
    """The plant of :func:`add_plant_arguments`: ``--params`` file, else ``--preset``."""
    if args.params is not None:
        return AcrobotParams.from_toml(args.params)
    return AcrobotParams.preset(plant_label(args))


def plant_label(args: argparse.Namespace) -> str:
    """Where the plant came from, for the printed header: the TOML path or the preset name."""
    if args.params is not None:
        return str(args.params)
    return args._default_preset if args.preset is None else args.preset


# ------------------------------------------------------------------------ the controller
def add_variant_argument(parser: Any, *, default: str | None = None) -> None:
    """Add ``--variant literal|consistent`` (the CoM-SIP reading of E and G) to ``parser``.

    ``default=None`` lets :func:`controller_from_args` see whether it was given (it is
    refused for controllers without E and G); ``None`` means ``literal``.
    """
    parser.add_argument(
        "--variant",
        choices=sorted(VARIANTS),
        default=default,
        help="comsip reading of E and G (default: literal)",
    )


def add_controller_arguments(
    parser: argparse.ArgumentParser,
    default: str = "comsip",
    choices: tuple[str, ...] = CONTROLLER_NAMES,
    *,
    default_gains: tuple[float, float, float, float] = PAPER_GAINS,
    title: str = "controller",
) -> argparse._ArgumentGroup:
    """Add the controller options to ``parser``; :func:`controller_from_args` reads them.

    ``--controller NAME`` (only if ``choices`` has more than one name; otherwise the
    controller is ``choices[0]``), ``--gains KPT,KDT,KPR,KDR`` and ``--variant`` (for
    ``comsip`` and ``comsip_then_lqr``), and ``--lqr-threshold`` if ``comsip_then_lqr`` is a
    choice. Gains and variant default to ``None`` (given or not); the built controller uses
    ``default_gains`` and ``literal``.

    Parameters
    ----------
    parser : argparse.ArgumentParser
    default : str
        Default controller name, one of ``choices``.
    choices : tuple of str
        Names of :func:`acrobot.controllers.make_controller` the command accepts.
    default_gains : (float, float, float, float)
        CoM-SIP gains ``(Kpθ, Kdθ, Kpr, Kdr)`` when ``--gains`` is not given.
    title : str
        Title of the option group in ``--help``.

    Returns
    -------
    The option group (dests ``controller``, ``gains``, ``variant``, ``lqr_threshold``), to
    which a command may add its own controller options (e.g. ``--torque-limit``).
    """
    unknown = [c for c in choices if c not in CONTROLLER_NAMES]
    if unknown or default not in choices:
        raise ValueError(f"unknown controller choices {unknown} or default {default!r}")
    group = parser.add_argument_group(title)
    if len(choices) > 1:
        group.add_argument(
            "--controller",
            type=controller_choice(choices),  # a registry name or module:function (._user)
            default=default,
            metavar="NAME|MODULE:FUNCTION",
            help=f"{', '.join(choices)} (default: {default}); lqr: Q = diag(10,10,1,1), R = 1; "
            "or module:function, your own @numba.njit controller",
        )
        add_controller_data(group)
    parser.set_defaults(controller=default, _default_gains=tuple(default_gains))
    gains_for = "/".join(c for c in COMSIP_NAMES if c in choices)
    group.add_argument(
        "--gains",
        type=number_list(4, "KPT,KDT,KPR,KDR"),
        metavar="KPT,KDT,KPR,KDR",
        help=f"{gains_for} gains Kpθ,Kdθ,Kpr,Kdr (default: "
        f"{','.join(f'{v:g}' for v in default_gains)})",
    )
    add_variant_argument(group)
    if "comsip_then_lqr" in choices:
        group.add_argument(
            "--lqr-threshold",
            type=positive_float,
            metavar="COST",
            help="comsip_then_lqr: LQR takes over when x̃ᵀ S x̃ < COST (default: 50)",
        )
    return group


def controller_from_args(args: argparse.Namespace, params: AcrobotParams) -> Any:
    """The controller of :func:`add_controller_arguments`, on the model ``params``.

    Raises
    ------
    ValueError
        ``--gains``/``--variant`` with a controller that has no CoM-SIP part, or
        ``--lqr-threshold`` with one other than ``comsip_then_lqr``.
    """
    user = user_controller(args)  # --controller module:function (._user)
    if user is not None:
        if args.gains is not None or args.variant is not None:
            raise ValueError("--gains and --variant do not apply to --controller module:function")
        return user
    name = args.controller
    if name not in COMSIP_NAMES and (args.gains is not None or args.variant is not None):
        raise ValueError(
            f"--gains and --variant apply to --controller {' or '.join(COMSIP_NAMES[::-1])} "
            f"only, not {name}"
        )
    threshold = getattr(args, "lqr_threshold", None)
    if threshold is not None and name != "comsip_then_lqr":
        raise ValueError(
            f"--lqr-threshold applies to --controller comsip_then_lqr only, not {name}"
        )
    if name not in COMSIP_NAMES:
        return make_controller(name, params)
    gains = args._default_gains if args.gains is None else args.gains
    variant = "literal" if args.variant is None else args.variant
    return make_controller(name, params, gains, variant, threshold=threshold)


def _gains(ctrl: ComSip) -> str:
    return ", ".join(f"{v:g}" for v in ctrl.gains)


def controller_label(ctrl: Any) -> str:
    """One line naming a controller and its settings, for the printed header."""
    if isinstance(ctrl, Compiled):
        return repr(ctrl)
    if isinstance(ctrl, Saturated):
        return f"{controller_label(ctrl.inner)}, |τa| <= {ctrl.limit:g} N m"
    if isinstance(ctrl, ComSip):
        return f"comsip ({ctrl.variant}, gains Kpθ,Kdθ,Kpr,Kdr = {_gains(ctrl)})"
    if isinstance(ctrl, LQR):
        return f"lqr (K = {', '.join(f'{v:.4g}' for v in ctrl.K)})"
    if isinstance(ctrl, ComSipThenLQR):
        c = ctrl.comsip
        return (
            f"comsip_then_lqr ({c.variant}, gains Kpθ,Kdθ,Kpr,Kdr = {_gains(c)}; "
            f"LQR when x̃ᵀ S x̃ < {ctrl.threshold:g})"
        )
    if isinstance(ctrl, SpongSwingUp):
        return (
            f"spong (k_e = {ctrl.k_e:g}, k_p = {ctrl.k_p:g}, k_d = {ctrl.k_d:g}; LQR when "
            f"x̃ᵀ S x̃ < {ctrl.threshold:g}; |τa| <= {ctrl.limit:g} N m)"
        )
    if isinstance(ctrl, NonCollocatedPFL):
        return f"ncpfl (k_p = {ctrl.k_p:g}, k_d = {ctrl.k_d:g})"
    if isinstance(ctrl, EnergyLQR):
        return (
            f"energy_lqr (k_p = {ctrl.k_p:.4g}, k_d = {ctrl.k_d:.4g}, k_v = {ctrl.k_v:.4g}, "
            f"kick = {ctrl.kick:g} N m; LQR when x̃ᵀ S x̃ < {ctrl.threshold:g})"
        )
    return repr(ctrl)


# ------------------------------------------------------------------------- the criterion
def add_criterion_arguments(
    parser: argparse.ArgumentParser | argparse._ArgumentGroup,
    *,
    title: str = "convergence criterion",
) -> argparse._ArgumentGroup:
    """Add ``--angle-tol-deg`` (alias ``--angle-tol``), ``--rate-tol`` and ``--hold``.

    Defaults are those of :class:`~acrobot.criteria.ConvergenceCriterion`.

    Parameters
    ----------
    parser : argparse.ArgumentParser or argument group
        A parser gets a new group called ``title``; a group gets the options itself.
    title : str

    Returns
    -------
    The option group (dests ``angle_tol_deg``, ``rate_tol``, ``hold``).
    """
    d = ConvergenceCriterion()
    if isinstance(parser, argparse.ArgumentParser):
        group = parser.add_argument_group(title)
    else:
        group = parser
    group.add_argument(
        "--angle-tol-deg",
        "--angle-tol",
        dest="angle_tol_deg",
        type=positive_float,
        default=d.angle_tol_deg,
        metavar="DEG",
        help=f"converged: |θp|, |θa| below this [deg] (default: {d.angle_tol_deg:g})",
    )
    group.add_argument(
        "--rate-tol",
        type=positive_float,
        default=d.rate_tol,
        metavar="RAD_S",
        help=f"converged: |θ̇p|, |θ̇a| below this [rad/s] (default: {d.rate_tol:g})",
    )
    group.add_argument(
        "--hold",
        type=positive_float,
        default=d.hold,
        metavar="S",
        help=f"converged: inside the box over the last S seconds (default: {d.hold:g})",
    )
    return group


def criterion_from_args(args: argparse.Namespace) -> ConvergenceCriterion:
    """The :class:`~acrobot.criteria.ConvergenceCriterion` of :func:`add_criterion_arguments`."""
    return ConvergenceCriterion(args.angle_tol_deg, args.rate_tol, args.hold)
