"""The validation layer of the ``acrobot`` commands: checks that run before any work, the size
bound, and outputs written atomically.

- :func:`check_args` runs in :func:`acrobot.cli.main` on every parsed command line, before the
  command starts: ``--dt`` not longer than ``--t-final`` and dividing it, ``--hold`` shorter
  than the run, a ``--push`` that starts inside the run, no two outputs naming the same file,
  and the one rule of the controller options, :data:`CONTROLLER_RULE`
  (:func:`check_controller_options`). Single options are already checked by their argument
  types at parse time (:mod:`acrobot.cli._common`: finite numbers, positive durations,
  output paths not empty, not a directory, known suffix, writable directory).
- :func:`check_request` is called by each command once it knows the size of what it was
  asked (and before it allocates): the estimated working memory (states x bytes per state
  plus what does not scale) against ``--max-memory``, and the trajectory-steps against the
  command's time bound. It refuses in microseconds, before any array of that size exists.
- :class:`Outputs`: every file a command writes goes to a temporary name beside its target
  and is renamed into place (``os.replace``, atomic on one file system) only when all of them
  are written; a failing run leaves no partial file (nor a directory it created).
"""

from __future__ import annotations

import argparse
import math
import os
import shutil
from pathlib import Path
from types import TracebackType

__all__ = [
    "CONTROLLER_RULE",
    "check_args",
    "check_controller_options",
    "check_request",
    "fmt_bytes",
    "Outputs",
]

#: The one rule of the controller options of every command, as ``--help`` and docs/usage.md
#: state it; enforced by :func:`check_controller_options`.
CONTROLLER_RULE = (
    "A controller comes from one source: a family (--controller NAME with its parameters "
    "--param, --gains, --lqr-threshold, --variant), your own function (--controller "
    "MODULE:FUNCTION with --controller-data), or a saved design (--design FILE; in compare "
    "and robustness one more controller beside --controllers). Options of two sources are "
    "refused, and each parameter is set once (--gains with --param Kpt=... is refused). "
    "An explicit --torque-limit replaces a design's limit (the header prints the limit that "
    "applies); a design runs on its own plant (--preset or --params naming another is refused)."
)

#: The options of each controller source (dest, option), for the messages.
_FAMILY_OPTIONS = (("param", "--param"), ("gains", "--gains"),
                   ("lqr_threshold", "--lqr-threshold"), ("variant", "--variant"))  # fmt: skip


def _given(args: argparse.Namespace, dest: str) -> bool:
    from ._common import given

    return dest in vars(args) and given(args, dest)


def check_controller_options(args: argparse.Namespace) -> None:
    """:data:`CONTROLLER_RULE` on one command line (before any file is read).

    Raises
    ------
    ValueError
        Options of two controller sources, or a parameter set twice, naming the options.
    """
    if "controller" not in vars(args) and "controllers" not in vars(args):
        return
    family_opts = [o for d, o in _FAMILY_OPTIONS if _given(args, d)]
    many = bool(getattr(args, "_many", False))
    controller = getattr(args, "controller", None)
    user = isinstance(controller, str) and ":" in controller
    if _given(args, "design") and not many:
        others = (["--controller"] if _given(args, "controller") else []) + family_opts
        others += ["--controller-data"] if _given(args, "controller_data") else []
        if others:
            raise ValueError(
                f"--design and {', '.join(others)}: the controller comes from one source, "
                "here the design file (drop the others, or --design)"
            )
    if user and family_opts:
        raise ValueError(
            f"{', '.join(family_opts)}: apply to a controller family, not to --controller "
            f"{controller} (give its data with --controller-data)"
        )
    if _given(args, "controller_data") and not user:
        raise ValueError(
            f"--controller-data applies to --controller module:function, not {controller}"
        )
    seen: dict[str, str] = {}
    for d in getattr(args, "param", None) or ():
        for k in d:
            if k in seen:
                raise ValueError(f"--param: {k} is set twice")
            seen[k] = "--param"
    sets: list[tuple[str, tuple[str, ...]]] = []
    if getattr(args, "gains", None) is not None:
        sets.append(("--gains", ("Kpt", "Kdt", "Kpr", "Kdr")))
    if getattr(args, "lqr_threshold", None) is not None:
        sets.append(("--lqr-threshold", ("threshold",)))
    for opt, names in sets:
        for k in names:
            if k in seen:
                raise ValueError(f"{seen[k]} and {opt} both set {k}: set each parameter once")
            seen[k] = opt


def _dividing_dt(t_final: float, dt: float) -> float:
    """The longest short-written step below ``dt`` that divides ``t_final``, for messages."""
    k = math.ceil(t_final / dt)
    for m in range(k, 100 * k + 1):
        cand = t_final / m
        if abs(float(f"{cand:.2g}") - cand) <= 1e-12 * cand:
            return float(f"{cand:.2g}")
    return t_final / k


def fmt_bytes(n: float) -> str:
    """``n`` bytes in MB or GB, for messages."""
    return f"{n / 2**30:.3g} GB" if n >= 2**30 else f"{n / 2**20:.3g} MB"


def check_args(args: argparse.Namespace) -> None:
    """The checks that relate several options of one command line (see module docstring).

    Raises
    ------
    ValueError
        With a one-line message naming the options.
    """
    t_final = getattr(args, "t_final", None)
    dt = getattr(args, "dt", None)
    if t_final is not None and dt is not None and dt > t_final:
        raise ValueError(
            f"--dt ({dt:g} s) is longer than --t-final ({t_final:g} s): not even one step"
        )
    if t_final is not None and dt is not None:
        steps = t_final / dt
        if abs(steps - round(steps)) > 1e-9 * steps:
            good = _dividing_dt(t_final, dt)
            raise ValueError(
                f"--dt {dt:g} s does not divide --t-final {t_final:g} s ({steps:.6g} steps): "
                f"the run would not end at t_final; use e.g. --dt {good:g}, or --t-final "
                f"{math.floor(steps) * dt:.6g}"
            )
    push = getattr(args, "push", None)
    if push is not None and t_final is not None and not push[2] < t_final:
        raise ValueError(
            f"--push starts at {push[2]:g} s, not before the run ends (--t-final {t_final:g} s)"
        )
    check_controller_options(args)
    hold = getattr(args, "hold", None)
    if t_final is not None and hold is not None and not hold < t_final:
        raise ValueError(
            f"--hold ({hold:g} s) must be shorter than the run, --t-final ({t_final:g} s): "
            "no run could count as converged"
        )
    seen: dict[Path, str] = {}
    for action_dest, value in vars(args).items():
        if isinstance(value, Path):
            key = Path(os.path.abspath(value))
            if key in seen:
                raise ValueError(
                    f"--{seen[key].replace('_', '-')} and --{action_dest.replace('_', '-')} "
                    f"name the same file {str(value)!r}"
                )
            seen[key] = action_dest


def check_request(
    args: argparse.Namespace,
    *,
    states: float,
    bytes_per_state: float,
    steps_per_state: float,
    max_steps: float,
    fixed_bytes: float = 0.0,
    what: str = "runs",
) -> tuple[float, float]:
    """Refuse a request above the memory bound (``--max-memory``) or the step bound.

    Parameters
    ----------
    args : argparse.Namespace
        The command line (``max_memory`` [bytes]).
    states : float
        Number of runs (trajectories) asked for.
    bytes_per_state : float
        Estimated working memory per run [bytes].
    steps_per_state : float
        RK4 steps per run.
    max_steps : float
        The command's bound on trajectory-steps (time, about an hour or less).
    fixed_bytes : float
        Working memory that does not scale with the runs [bytes].
    what : str
        Name of the runs, for the message.

    Returns
    -------
    (memory, steps) : (float, float)
        The estimates [bytes], [steps].

    Raises
    ------
    ValueError
        Above either bound, naming the estimate and the bound.
    """
    memory = fixed_bytes + states * bytes_per_state
    bound = getattr(args, "max_memory", None)
    if bound is not None and memory > bound:
        raise ValueError(
            f"the request ({states:.4g} {what}) needs about {fmt_bytes(memory)} of memory, "
            f"more than --max-memory {fmt_bytes(bound)}: ask for less (or raise --max-memory)"
        )
    steps = states * steps_per_state
    if steps > max_steps:
        raise ValueError(
            f"the request ({states:.4g} {what} x {steps_per_state:.4g} steps = {steps:.3g} "
            f"trajectory-steps) is more than {max_steps:.0e}: ask for fewer {what}, a shorter "
            "--t-final or a larger --dt"
        )
    return memory, steps


class Outputs:
    """The files of one command, written atomically and all or none.

    Use as a context manager: :meth:`path` gives the temporary name to write for a target,
    :meth:`commit` renames every written temporary into place; leaving the block by an
    exception (or without commit) removes the temporaries and any directory
    :meth:`directory` created.
    """

    def __init__(self) -> None:
        self._pending: list[tuple[Path, Path]] = []
        self._created: list[Path] = []

    def __enter__(self) -> Outputs:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.discard()

    def directory(self, path: str | Path) -> Path:
        """Create directory ``path`` (and parents) if needed; removed again by
        :meth:`discard` if the command fails before committing."""
        path = Path(path)
        missing = []
        p = path
        while not p.exists():
            missing.append(p)
            p = p.parent
        path.mkdir(parents=True, exist_ok=True)
        self._created.extend(reversed(missing))
        return path

    def path(self, target: str | Path) -> Path:
        """The temporary file to write for ``target`` (same directory, same suffix)."""
        target = Path(target)
        tmp = target.with_name(f".{target.stem}.part-{os.getpid()}{target.suffix}")
        self._pending.append((tmp, target))
        return tmp

    def write_text(self, target: str | Path, text: str) -> None:
        """Write ``text`` (UTF-8) for ``target``."""
        self.path(target).write_text(text, encoding="utf-8")

    def commit(self) -> list[Path]:
        """Rename every temporary into place; returns the targets, in order."""
        done = []
        for tmp, target in self._pending:
            os.replace(tmp, target)
            done.append(target)
        self._pending.clear()
        self._created.clear()
        return done

    def discard(self) -> None:
        """Remove the temporaries not committed and the directories created for them."""
        for tmp, _ in self._pending:
            tmp.unlink(missing_ok=True)
        self._pending.clear()
        for d in reversed(self._created):
            if d.is_dir() and not any(d.iterdir()):
                shutil.rmtree(d, ignore_errors=True)
        self._created.clear()
