"""Mutation testing of the package's core modules: do their tests catch a planted mistake?

Usage::

    nice -n 19 python bench/mutation.py [MODULE ...] [--list] [--jit] [--no-write]

``MODULE`` is a key of :data:`TARGETS` (``criteria``, ``design``, ...); none means all. The
results go to ``docs/mutation/results.json`` (merged per module, so one module can be rerun
alone) and the table ``docs/mutation/README.md``.

Why a small mutator of its own rather than ``mutmut`` or ``cosmic-ray``: mutmut 3 rewrites
every function into a trampoline that dispatches through Python globals, which numba's
``@jit`` functions (the model, the CoM kinematics, the controllers) cannot compile or call;
cosmic-ray mutates the files of the work tree in place, and a run that is killed midway
leaves a mutant in an engine module (which changes the engine digest of every report). Both
also offer more operators than the questions asked here (issue 19: operators, comparisons,
constants, ``and``/``or``, a skipped ``raise``), so the runs would be several times longer.

How a module is tested
    1. ``src/acrobot`` is copied to a temporary directory; the work tree is never written.
    2. Each mutant is one textual change of one AST node of the module's copy (the rest of
       the file stays byte for byte), kept only if it parses to a different AST:

       - binary and augmented operators: ``+ ↔ -``, ``* ↔ /``, ``// → *``, ``% → //``,
         ``** → *``, ``& ↔ |``;
       - comparisons at their boundary: ``< ↔ <=``, ``> ↔ >=``, ``== ↔ !=``, ``in ↔ not in``,
         ``is ↔ is not``;
       - numbers: ``n → n + 1`` (so ``x[..., 2:]`` becomes ``x[..., 3:]``), ``True ↔ False``;
       - ``and ↔ or``; ``not x → x``; ``-x → x``;
       - ``raise ...`` → ``pass``.

       Not mutated: docstrings and strings, f-strings (messages), annotations, decorators
       (compile options), ``__all__``, ``if TYPE_CHECKING:`` blocks, and the names a target
       lists in ``skip`` (data tables and code that another target covers).
    3. The target's test files run on the copy (``python -m pytest -x``, ``PYTHONPATH`` the
       copy, ``NUMBA_DISABLE_JIT=1`` so that the kernels run as plain Python: no
       recompilation per mutant, and the same semantics; ``--jit`` compiles instead). A
       mutant is *killed* when they fail (or exceed the time limit, ``timeout``: five
       times the unmutated run's plus a minute, then, since a loaded machine slows a run
       down too, once more with twenty times plus ten minutes),
       *survived* when they pass. The copy's file is restored after each mutant
       (``try/finally``), and at the end the tool checks that the work tree's copy of every
       mutated module is unchanged (``git diff --quiet``).
    4. A surviving mutant listed in :data:`EQUIVALENT` (with why it cannot change any
       result) counts as *equivalent*; the score is ``killed / (mutants − equivalent)``.

A mutant is named by ``(function, original text, mutated text, occurrence)``, which does not
move when unrelated lines do; that name is the key of :data:`EQUIVALENT`.
"""

from __future__ import annotations

import argparse
import ast
import hashlib
import io
import json
import math
import os
import resource
import select
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import tokenize
from collections.abc import Collection, Iterator, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
OUT_DIR = ROOT / "docs" / "mutation"


@dataclass(frozen=True)
class Target:
    """One module under mutation.

    Attributes
    ----------
    path : str
        Module file, relative to ``src/acrobot``.
    tests : tuple of str
        pytest arguments (files or node ids, ``-k`` expressions) that are the module's own
        fast tests (seconds per run, not minutes).
    skip : tuple of str
        Qualified names (``Class.method``, ``function`` or a module-level assignment's
        target) whose bodies are not mutated.
    only : tuple of str
        If given, only these qualified names are mutated.
    warm : tuple of str
        ``module:function`` of test helpers that import nothing of the package (checked),
        called once in the forking process so that each run inherits their cached result
        (the SymPy derivation of ``tests/_lagrangian.py``, ~1 s a run).
    """

    path: str
    tests: tuple[str, ...]
    skip: tuple[str, ...] = ()
    only: tuple[str, ...] = ()
    warm: tuple[str, ...] = ()


TARGETS: dict[str, Target] = {
    "criteria": Target("criteria.py", ("tests/test_criteria.py",)),
    "design": Target("design.py", ("tests/test_design_files.py", "tests/test_design_schema.py")),
    "realaigym_scoring": Target(
        "analysis/realaigym/scoring.py",
        ("tests/test_realaigym_scoring.py", "tests/test_realaigym.py", "-k", "not replay"),
        skip=("PUBLISHED", "replay", "Replay", "read_leaderboard"),
    ),
    "com_sip": Target("controllers/com_sip.py", ("tests/test_com_sip_law.py",)),
    "dynamics": Target(
        "dynamics.py",
        ("tests/test_dynamics.py", "tests/test_derivatives.py"),
        warm=("tests._lagrangian:lagrangian_model",),
    ),
    "com": Target("com.py", ("tests/test_com.py",), warm=("tests._lagrangian:lagrangian_model",)),
    "integrate": Target("integrate.py", ("tests/test_simulate.py", "tests/test_derivatives.py")),
    "lqr": Target(
        "controllers/lqr.py",
        ("tests/test_lqr_law.py", "tests/test_controllers.py", "-k", "lqr or saturated"),
    ),
    "spong": Target("controllers/spong.py", ("tests/test_spong_law.py",)),
    "pfl": Target("controllers/pfl.py", ("tests/test_pfl_law.py",)),
    "switching": Target("controllers/switching.py", ("tests/test_switching_law.py",)),
    "cli_common": Target(
        "cli/_common.py",
        (
            "tests/test_cli_types.py",
            "tests/test_fuzz_cli.py",
            "-k",
            "test_cli_types or number_parser or grid_axis or byte_size",
        ),
    ),  # fmt: skip
    "energy": Target(
        "controllers/energy.py",
        ("tests/test_energy_law.py", "tests/test_design.py", "-k", "energy_law or kick"),
    ),
    # in-process tests only: the subprocess and memory-measuring ones take minutes per run
    # (without the JIT), the user-function and mpc ones need the JIT, and the energy_lqr cases
    # of the factory test build its gain bounds in plain Python (~10 s) to test make_controller
    "cli_options": Target(
        "cli/options.py",
        (
            "tests/test_cli_option_groups.py",
            "tests/test_cli_common.py",
            "tests/test_cli_options.py",
            "-k",
            "not kapitza and not user_function and not interrupted and not energy_lqr and not mpc",
        ),
    ),
    "cli_validate": Target(
        "cli/validate.py",
        (
            "tests/test_cli_validate.py",
            "tests/test_validation.py",
            "tests/test_cli_options.py",
            "-k",
            "cli_validate or partial_file or same_file or estimate_not or toml_preset "
            "or conflicting or dt_that or push_after or design_for_another "
            "or design_file_missing",
        ),
    ),
}

#: Surviving mutants that cannot change any result, per target: name -> why.
EQUIVALENT: dict[str, dict[str, str]] = {
    "criteria": {
        "ConvergenceCriterion.inside: - -> + #1": (
            "`π - mod(π + x, 2π)` is the wrap of −x instead of x; only its absolute value is "
            "compared with the bound, and round-to-nearest on the uniform grid around π is "
            "symmetric, so |wrap(−x)| = |wrap(x)|"
        ),
    },
    "design": {
        "save: 0 -> 1 #0": (
            "`os.umask(0)` only reads the process's umask (and sets a temporary one, which "
            "the next line replaces by the value read); `os.umask(1)` returns the same value"
        ),
        '_check_schema: err.validator == "const" and where == "format" -> '
        'err.validator == "const" or where == "format" #0': (
            "the schema has one `const`, the format tag's, and `format` has nothing but that "
            "`const`: an error is a `const` error exactly when it is at `format`"
        ),
        "save: True -> False #0": (
            "`unlink(missing_ok=...)` of the temporary file after a failure: the file always "
            "exists there (mkstemp made it, and only the `os.replace` that ends the `try` "
            "removes it), so `missing_ok` is never consulted"
        ),
    },
    "dynamics": {
        "_accel_tq: 9 -> 10 #0": (
            "`p` is `as_array()` (9 entries) or `plant_array()` (13): `p.shape[0] > 10` "
            "holds for exactly the arrays for which `> 9` does"
        ),
        "mass_matrix: 0 -> 1 #0": (
            "the mass matrix of eq. (1) depends on θa alone (`_mass` never reads its θp "
            "argument), so passing θa in θp's place changes nothing"
        ),
        "linearize_upright: 2 -> 3 #0": (
            "`mass_matrix(params, np.zeros(3))` reads only `q[0]` and `q[1]`, zero in either array"
        ),
    },
    "cli_common": {
        "Parser.parse_known_args: 1 -> 2 #1": (
            '`token.split("=", 2)[0]` and `token.split("=", 1)[0]` are both the text '
            "before the first `=`: the option's name"
        ),
    },
    "cli_validate": {
        "_dividing_dt: <= -> < #0": (
            "a tolerance's boundary: `|short − cand| < 1e-12 cand` and `<=` differ only at a "
            "distance of exactly 1e-12 cand, one float per candidate; a candidate that is a "
            "two-digit number is one to rounding (0 or a few ulps)"
        ),
        "check_args: > -> >= #1": (
            "a tolerance's boundary: `|steps − round(steps)| >= 1e-9 steps` and `>` differ only "
            "at a remainder of exactly 1e-9 steps, one float per (t_final, dt); a dividing step "
            "leaves 0 or a few ulps"
        ),
    },
    "com_sip": {
        "_comsip: + -> - #4": (
            "the P term of CAP is zero: `cpxs - cpyc = -(xc Jx[p] + yc Jy[p]) / (rs Mpp)` is "
            "`-(∂rs/∂θp) / Mpp`, and turning the whole body about the base does not move the "
            "CoM's distance from it (∂rs/∂θp ≡ 0), so ± that term differ by rounding only"
        ),
        "_comsip: * -> / #36": (
            "`P = ∂θs/∂θp ≡ 1` (turning the whole body about the base turns the CoM by the "
            "same angle), so `Mp * P` and `Mp / P` differ by rounding only"
        ),
    },
    "spong": {
        "_spong: > -> >= #0": (
            "`u >= limit` differs from `u > limit` only at `u == limit`, where both return "
            "the same value"
        ),
        "_spong: < -> <= #1": (
            "`u <= -limit` differs from `u < -limit` only at `u == -limit`, where both "
            "return the same value"
        ),
    },
    "energy": {
        "gain_bounds: 1 -> 2 #0": (
            "`[2:-1]` drops the grid's first point −π + 2π/(n−1); Δ/Mpp and the curve's "
            "`(E_r − V) ba / θa` are even in θa (the mirror image θ → −θ of the Acrobot), so "
            "its mirror image π − 2π/(n−1) stays and the maxima change by rounding only"
        ),
        "gain_bounds: 1 -> 2 #1": (
            "`[1:-2]` drops the grid's last point π − 2π/(n−1): its mirror image −π + 2π/(n−1) "
            "stays, and both maxima are of functions even in θa (as for `[2:-1]`)"
        ),
        "gain_bounds: 0.0 -> 1.0 #0": (
            "the mass matrix depends on θa alone (`_mass` never reads its θp argument), so "
            "`mass_jit(p, 1.0, a)` is `mass_jit(p, 0.0, a)`"
        ),
        "gain_bounds: < -> <= #0": (
            "`abs(a) <= 1e-9` differs from `< 1e-9` only at |θa| = 1e-9 exactly; the grid has "
            "θa = 0 exactly (n odd) and its other points are 2π/(n−1) apart"
        ),
        "gain_bounds: 0.0 -> 1.0 #2": (
            "only the potential energy V of `energy_jit` is used, and V does not depend on the "
            "rates: θ̇p = 1 changes T alone"
        ),
        "gain_bounds: 0.0 -> 1.0 #3": (
            "only V of `energy_jit` is used, and V does not depend on the rates: θ̇a = 1 "
            "changes T alone"
        ),
        "gain_bounds: 0.0 -> 1.0 #5": (
            "only ba of `bias_jit` is used, and `ba = h θ̇p² − ma lca g sin(θp + θa)` has no θ̇a "
            "term (only bp has)"
        ),
        "EnergyLQR.lyapunov: 0.0 -> 1.0 #0": (
            "after `__post_init__` k_p is a float above k_P_min ≥ 0, never 0 or None: "
            "`self.k_p or 1.0` is `self.k_p`"
        ),
        "EnergyLQR.lyapunov: 0.0 -> 1.0 #1": (
            "after `__post_init__` k_d is a float above k_D_min > 0: `self.k_d or 1.0` is "
            "`self.k_d`"
        ),
    },
    "com": {
        "com_jdot_qdot: 8 -> 9 #0": (
            "`_com` returns 8 values, so the slice `[6:9]` of its tuple is `[6:8]`, the same "
            "(hx, hy)"
        ),
    },
}


# --------------------------------------------------------------------------- mutants
@dataclass(frozen=True)
class Mutant:
    """One planted change: bytes ``[start, end)`` of the module become ``new``."""

    scope: str
    line: int
    kind: str
    old: str
    new: str
    start: int
    end: int
    occurrence: int = 0

    @property
    def name(self) -> str:
        """Stable name: ``scope: old -> new #occurrence``."""
        return f"{self.scope}: {_short(self.old)} -> {_short(self.new)} #{self.occurrence}"


_BINOP = {
    ast.Add: ("+", "-"),
    ast.Sub: ("-", "+"),
    ast.Mult: ("*", "/"),
    ast.Div: ("/", "*"),
    ast.FloorDiv: ("//", "*"),
    ast.Mod: ("%", "//"),
    ast.Pow: ("**", "*"),
    ast.BitAnd: ("&", "|"),
    ast.BitOr: ("|", "&"),
}
_CMPOP = {
    ast.Lt: ("<", "<="),
    ast.LtE: ("<=", "<"),
    ast.Gt: (">", ">="),
    ast.GtE: (">=", ">"),
    ast.Eq: ("==", "!="),
    ast.NotEq: ("!=", "=="),
    ast.In: ("in", "not in"),
    ast.NotIn: ("not in", "in"),
    ast.Is: ("is", "is not"),
    ast.IsNot: ("is not", "is"),
}


class _Offsets:
    """(line, byte column) of the AST -> byte offset in the file."""

    def __init__(self, src: bytes) -> None:
        self.starts = [0]
        for i, b in enumerate(src):
            if b == 0x0A:
                self.starts.append(i + 1)

    def __call__(self, line: int, col: int) -> int:
        return self.starts[line - 1] + col


def _significant_span(src: bytes, lo: int, hi: int) -> tuple[int, int]:
    """The operator between two operands: bytes ``[lo, hi)`` less whitespace, parentheses,
    line continuations and comments."""
    text = src[lo:hi].decode()
    keep = []
    toks = tokenize.generate_tokens(io.StringIO(text).readline)
    try:
        for tok in toks:
            if tok.type in (tokenize.OP, tokenize.NAME) and tok.string not in "()":
                keep.append(tok)
    except (tokenize.TokenError, SyntaxError):
        pass
    if not keep:
        raise ValueError(f"no operator in {text!r}")
    lines = text.split("\n")

    def offset(row: int, col: int) -> int:
        return (
            lo
            + len("\n".join(lines[: row - 1]).encode())
            + (row > 1)
            + len(lines[row - 1][:col].encode())
        )

    return offset(*keep[0].start), offset(*keep[-1].end)


def _docstring_nodes(tree: ast.AST) -> set[int]:
    ids = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Module | ast.ClassDef | ast.FunctionDef | ast.AsyncFunctionDef):
            body = node.body
            if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant):
                ids.add(id(body[0].value))
    return ids


def mutants(src: bytes, target: Target) -> list[Mutant]:
    """Every mutant of a module's source (module docstring, step 2), in file order.

    Parameters
    ----------
    src : bytes
        The module's source.
    target : Target
        Which names to skip or keep.

    Returns
    -------
    list of Mutant
        Each parses, and to an AST different from the original's.
    """
    tree = ast.parse(src)
    at = _Offsets(src)
    docs = _docstring_nodes(tree)
    found: list[Mutant] = []

    def seg(node: ast.AST) -> tuple[int, int]:
        return at(node.lineno, node.col_offset), at(node.end_lineno, node.end_col_offset)

    def add(scope: str, node: ast.AST, kind: str, start: int, end: int, new: str) -> None:
        found.append(Mutant(scope, node.lineno, kind, src[start:end].decode(), new, start, end))

    def visit(node: ast.AST, scope: str) -> None:
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef | ast.ClassDef):
            scope = f"{scope}.{node.name}" if scope else node.name
            if _skipped(scope, target):
                return
            for child in node.body:  # not the decorators, annotations or bases
                visit(child, scope)
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                for d in [*node.args.defaults, *node.args.kw_defaults]:
                    if d is not None:
                        visit(d, scope)
            return
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            return
        if isinstance(node, ast.Assign | ast.AnnAssign) and not scope:
            names = [t.id for t in getattr(node, "targets", [getattr(node, "target", None)])
                     if isinstance(t, ast.Name)]  # fmt: skip
            if "__all__" in names or any(_skipped(n, target) for n in names):
                return
            if target.only and not any(n in target.only for n in names):
                return
        if isinstance(node, ast.AnnAssign):
            if node.value is not None:
                visit(node.value, scope)
            return
        if isinstance(node, ast.Expr | ast.Import | ast.ImportFrom) and not scope:
            if not isinstance(node, ast.Expr) or id(node.value) in docs:
                return
        if isinstance(node, ast.JoinedStr):
            return
        if target.only and scope and not any(_within(scope, o) for o in target.only):
            return
        if isinstance(node, ast.BinOp | ast.AugAssign) and type(node.op) in _BINOP:
            old, new = _BINOP[type(node.op)]
            left = node.left if isinstance(node, ast.BinOp) else node.target
            right = node.right if isinstance(node, ast.BinOp) else node.value
            lo, hi = _significant_span(src, seg(left)[1], seg(right)[0])
            add(scope, node, "operator", lo, hi, new + ("=" if isinstance(node, ast.AugAssign)
                                                         else ""))  # fmt: skip
        elif isinstance(node, ast.Compare):
            prev = node.left
            for op, right in zip(node.ops, node.comparators, strict=True):
                if type(op) in _CMPOP:
                    lo, hi = _significant_span(src, seg(prev)[1], seg(right)[0])
                    add(scope, node, "comparison", lo, hi, _CMPOP[type(op)][1])
                prev = right
        elif isinstance(node, ast.BoolOp):
            # one mutant that swaps every keyword of the chain: text from first to last
            lo, hi = seg(node)
            new = src[lo:hi].decode()
            kw, other = ("and", "or") if isinstance(node.op, ast.And) else ("or", "and")
            pieces = []
            cursor = lo
            for a, b in zip(node.values, node.values[1:], strict=False):
                s, e = _significant_span(src, seg(a)[1], seg(b)[0])
                pieces.append(src[cursor:s].decode() + other)
                cursor = e
            new = "".join(pieces) + src[cursor:hi].decode()
            add(scope, node, "and/or", lo, hi, new)
            del kw
        elif isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.Not | ast.USub):
            lo, _ = seg(node)
            op_lo, _ = seg(node.operand)
            add(scope, node, "unary", lo, op_lo, "")
        elif isinstance(node, ast.Constant) and id(node) not in docs:
            v = node.value
            lo, hi = seg(node)
            if isinstance(v, bool):
                add(scope, node, "constant", lo, hi, str(not v))
            elif isinstance(v, int | float) and not isinstance(v, complex):
                add(scope, node, "constant", lo, hi, repr(v + 1))
        elif isinstance(node, ast.Raise):
            lo, hi = seg(node)
            add(scope, node, "raise", lo, hi, "pass")
        for child in ast.iter_child_nodes(node):
            if isinstance(node, ast.Raise):
                break  # the raise is one mutant; its message is not mutated
            visit(child, scope)

    for child in tree.body:
        visit(child, "")
    ref = ast.dump(tree)
    kept: list[Mutant] = []
    seen: dict[tuple[str, str, str], int] = {}
    for m in found:
        text = src[: m.start] + m.new.encode() + src[m.end :]
        try:
            if ast.dump(ast.parse(text)) == ref:
                continue
        except SyntaxError:
            continue
        key = (m.scope, _short(m.old), _short(m.new))
        occ = seen.get(key, 0)
        seen[key] = occ + 1
        kept.append(Mutant(m.scope, m.line, m.kind, m.old, m.new, m.start, m.end, occ))
    return kept


def _short(text: str) -> str:
    """One line of ``text``, whitespace collapsed, at most 70 characters."""
    one = " ".join(text.split())
    return one if len(one) <= 70 else one[:67] + "..."


def _within(scope: str, name: str) -> bool:
    return scope == name or scope.startswith(name + ".")


def _skipped(scope: str, target: Target) -> bool:
    return any(_within(scope, s) for s in target.skip)


def apply(src: bytes, m: Mutant) -> bytes:
    """The module's source with mutant ``m`` planted."""
    return src[: m.start] + m.new.encode() + src[m.end :]


# --------------------------------------------------------------------------- runs
@dataclass
class Outcome:
    """What the tests said of one mutant."""

    name: str
    line: int
    kind: str
    old: str
    new: str
    status: str  # killed, timeout, survived, equivalent
    seconds: float
    reason: str = ""


@dataclass
class ModuleResult:
    """One target's run."""

    module: str
    path: str
    tests: list[str]
    mutants: int
    killed: int
    survived: int
    equivalent: int
    score: float
    seconds: float
    cpu_seconds: float
    baseline_seconds: float
    source_sha256: str
    scopes: list[str] = field(default_factory=list)
    outcomes: list[Outcome] = field(default_factory=list)


def _env(copy_src: Path, jit: bool) -> dict[str, str]:
    env = dict(os.environ)
    env["PYTHONPATH"] = str(copy_src)
    env["PYTHONDONTWRITEBYTECODE"] = "1"  # a mutant's .pyc must never outlive it
    if jit:
        env.pop("NUMBA_DISABLE_JIT", None)
        env["NUMBA_CACHE_DIR"] = str(copy_src.parent / "numba-cache")
    else:
        env["NUMBA_DISABLE_JIT"] = "1"
    return env


_ZYGOTE = r"""
import importlib, json, os, sys
for name in sys.argv[1].split(","):
    try:
        importlib.import_module(name)
    except Exception:
        pass
import pytest
for spec in filter(None, sys.argv[2].split(",")):
    mod, fn = spec.split(":")
    getattr(importlib.import_module(mod), fn)()
if any(m == "acrobot" or m.startswith("acrobot.") for m in sys.modules):
    raise SystemExit("a warmed helper imported the package: each run must import it afresh")
print("ready", flush=True)
for line in sys.stdin:
    args = json.loads(line)
    pid = os.fork()
    if pid == 0:
        null = os.open(os.devnull, os.O_WRONLY)
        os.dup2(null, 1)
        os.dup2(null, 2)
        os._exit(int(pytest.main(args)))
    print(pid, flush=True)
    _, status = os.waitpid(pid, 0)
    print(os.waitstatus_to_exitcode(status), flush=True)
"""


_PROBE = r"""
import contextlib, io, json, sys
import acrobot, numpy, pytest
with contextlib.redirect_stdout(io.StringIO()):
    pytest.main(["--collect-only", "-q", "-p", "no:cacheprovider", "-p", "no:xdist",
                 *json.loads(sys.argv[1])])
own = ("acrobot", "_", "tests", "conftest", "test_")
print(",".join(sorted({m.split(".")[0] for m in sys.modules if not m.startswith(own)})))
"""


class _Runner:
    """Runs pytest in a fresh process per mutant, forked from a process that has already
    imported the third-party modules the tests need (numpy, scipy, numba, pytest, ...) but
    not the package: each run imports the package afresh from the copy, and is ~1 s cheaper.

    Parameters
    ----------
    env : dict
        Environment of the runs (``PYTHONPATH`` the copy, ``NUMBA_DISABLE_JIT``).
    tests : sequence of str
        pytest arguments.
    """

    def __init__(self, env: dict[str, str], tests: Sequence[str], warm: Sequence[str] = ()) -> None:
        # the third-party modules of the package and of the test files (sympy, hypothesis):
        # what a collection of the tests imports, less the package and the tests themselves
        probe = subprocess.run(
            [sys.executable, "-c", _PROBE, json.dumps(list(tests))],
            env=env, cwd=ROOT, capture_output=True, text=True, check=True,
        )  # fmt: skip
        self.args = ["-x", "-q", "-p", "no:cacheprovider", "-p", "no:xdist", "-W", "ignore",
                     *tests]  # fmt: skip
        self.proc = subprocess.Popen(
            [sys.executable, "-c", _ZYGOTE, probe.stdout.strip(), ",".join(warm)], env=env,
            cwd=ROOT, stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True,
        )  # fmt: skip
        assert self.proc.stdout is not None and self.proc.stdin is not None
        if self.proc.stdout.readline().strip() != "ready":
            raise RuntimeError("the test runner did not start")

    def run(self, timeout: float) -> tuple[str, float]:
        """``("passed" | "failed" | "timeout" | "error N", seconds)`` of one pytest run."""
        assert self.proc.stdin is not None and self.proc.stdout is not None
        t0 = time.perf_counter()
        self.proc.stdin.write(json.dumps(self.args) + "\n")
        self.proc.stdin.flush()
        pid = int(self.proc.stdout.readline())
        timed_out = False
        ready, _, _ = select.select([self.proc.stdout], [], [], timeout)
        if not ready:
            timed_out = True
            os.kill(pid, signal.SIGKILL)
        code = int(self.proc.stdout.readline())
        dt = time.perf_counter() - t0
        if timed_out:
            return "timeout", dt
        return {0: "passed", 1: "failed"}.get(code, f"error {code}"), dt

    def close(self) -> None:
        """End the forking process (it exits when its input closes)."""
        if self.proc.stdin is not None:
            self.proc.stdin.close()
        self.proc.wait(timeout=60)


def _run_all(
    key: str,
    target: Target,
    runner: _Runner,
    copy_src: Path,
    original: bytes,
    log,
    scopes: Sequence[str] = (),
    names: Collection[str] = (),
) -> tuple[list[Outcome], float]:
    """The baseline run, then every mutant planted in the copy and reverted (``finally``)."""
    status, base = runner.run(timeout=1800)
    if status != "passed":
        raise RuntimeError(f"{key}: the tests fail on the unmutated module ({status})")
    equivalent = EQUIVALENT.get(key, {})
    module_file = copy_src / "acrobot" / target.path
    ms = mutants(original, target)
    stale = sorted(set(equivalent) - {m.name for m in ms})
    if stale:
        log(f"{key}: EQUIVALENT names no mutant any more: {stale}")
    if scopes:
        ms = [m for m in ms if any(_within(m.scope, s) for s in scopes)]
    if names:
        ms = [m for m in ms if m.name in names]
    log(f"{key}: {len(ms)} mutants, baseline {base:.1f} s")
    outcomes = []
    for i, m in enumerate(ms):
        try:
            module_file.write_bytes(apply(original, m))
            status, dt = runner.run(timeout=5 * base + 60)
            if status == "timeout":  # the machine's load, or the mutant? once more, longer
                status, dt = runner.run(timeout=20 * base + 600)
        finally:
            module_file.write_bytes(original)
        if status.startswith("error"):
            status = "killed"  # collection or import error: the tests noticed
        status = {"failed": "killed", "passed": "survived"}.get(status, status)
        reason = ""
        if status == "survived" and m.name in equivalent:
            status, reason = "equivalent", equivalent[m.name]
        outcomes.append(Outcome(m.name, m.line, m.kind, m.old, m.new, status, dt, reason))
        log(f"{key} [{i + 1}/{len(ms)}] line {m.line} {m.kind}: {_short(m.old)!r} -> "
            f"{_short(m.new)!r}: {status} ({dt:.1f} s)")  # fmt: skip
    return outcomes, base


def run_target(
    key: str,
    target: Target,
    jit: bool = False,
    log=print,
    scopes: Sequence[str] = (),
    names: Collection[str] = (),
) -> ModuleResult:
    """Mutate one target, one mutant at a time, on a copy of the package.

    Parameters
    ----------
    key : str
        Name of the target (:data:`TARGETS`).
    target : Target
        The module and its tests.
    jit : bool
        Compile the kernels with numba instead of ``NUMBA_DISABLE_JIT=1``.
    log : callable
        Progress lines.
    scopes : sequence of str
        If given, only the mutants of these functions or classes (and what they contain).
    names : collection of str
        If given, only the mutants of these names (``--survivors``); the result's scopes are
        then theirs, so that it merges into the earlier run.

    Returns
    -------
    ModuleResult
        Counts and every mutant's outcome.
    """
    pkg = ROOT / "src" / "acrobot"
    original = (pkg / target.path).read_bytes()
    t_start = time.perf_counter()
    cpu_start = _children_cpu()
    with tempfile.TemporaryDirectory(prefix="acrobot-mutation-") as tmp:
        copy_src = Path(tmp) / "src"
        shutil.copytree(pkg, copy_src / "acrobot", ignore=shutil.ignore_patterns("__pycache__"))
        env = _env(copy_src, jit)
        probe = subprocess.run([sys.executable, "-c", "import acrobot; print(acrobot.__file__)"],
                               env=env, capture_output=True, text=True, check=True)  # fmt: skip
        if not probe.stdout.strip().startswith(str(copy_src)):
            raise RuntimeError(f"the tests would not import the copy: {probe.stdout}")
        runner = _Runner(env, target.tests, target.warm)
        try:
            outcomes, base = _run_all(key, target, runner, copy_src, original, log, scopes,
                                      names)  # fmt: skip
        finally:
            runner.close()
    if names:
        scopes = sorted({n.split(":")[0] for n in names})
    _check_untouched([target.path])
    killed = sum(o.status in ("killed", "timeout") for o in outcomes)
    eq = sum(o.status == "equivalent" for o in outcomes)
    survived = sum(o.status == "survived" for o in outcomes)
    n = len(outcomes)
    return ModuleResult(
        module=key, path=f"src/acrobot/{target.path}", tests=list(target.tests), mutants=n,
        killed=killed, survived=survived, equivalent=eq,
        score=killed / (n - eq) if n > eq else 1.0,
        seconds=time.perf_counter() - t_start, cpu_seconds=_children_cpu() - cpu_start,
        baseline_seconds=base,
        source_sha256=hashlib.sha256(original).hexdigest()[:16], scopes=list(scopes),
        outcomes=outcomes,
    )  # fmt: skip


def _children_cpu() -> float:
    """CPU seconds (user + system) of this process's finished children so far."""
    ru = resource.getrusage(resource.RUSAGE_CHILDREN)
    return ru.ru_utime + ru.ru_stime


def _check_untouched(paths: Sequence[str]) -> None:
    """The work tree's module files are what they were (the tool writes only its copy)."""
    files = [str(Path("src") / "acrobot" / p) for p in paths]
    proc = subprocess.run(["git", "diff", "--quiet", "--", *files], cwd=ROOT)
    if proc.returncode != 0:
        raise SystemExit(f"the work tree's {files} differ from git: look before committing")


# --------------------------------------------------------------------------- report
#: The mutants issue 19 names as survivors: (target, mutant name, what it does).
NAMED = (
    ("criteria", "ConvergenceCriterion.inside: 2 -> 3 #2",
     "the rate check reads `x[..., 3:]` instead of `x[..., 2:]` (θ̇p unchecked)"),
    ("realaigym_scoring", "real_ai_score: / -> * #0", "the v3 score is `uptime * 60`"),
)  # fmt: skip


def _unrun(r: dict) -> list[Mutant]:
    """The mutants of a result's module outside the scopes it was run on (``--scope ""``
    names the module level); none when its runs together covered every function."""
    target = TARGETS[r["module"]]
    src = (ROOT / "src" / "acrobot" / target.path).read_bytes()
    return [m for m in mutants(src, target)
            if not any(_within(m.scope, s) for s in r["scopes"])]  # fmt: skip


def write_report(results: dict[str, dict]) -> None:
    """``docs/mutation/results.json`` and its table ``docs/mutation/README.md``."""
    OUT_DIR.mkdir(parents=True, exist_ok=True)
    (OUT_DIR / "results.json").write_text(json.dumps(results, indent=1, ensure_ascii=False)
                                          + "\n")  # fmt: skip
    lines = [
        "# Mutation testing of the core modules",
        "",
        "Written by `bench/mutation.py` (its docstring says how a mutant is made and run);",
        "rerun with `nice -n 19 python bench/mutation.py [MODULE ...]`. A mutant is one planted",
        "mistake (an operator, a comparison's boundary, a number + 1, `and`/`or`, a dropped",
        "`not` or minus sign, a skipped `raise`); *killed* means the module's own tests failed.",
        "Score = killed / (mutants − equivalent). The kernels run with `NUMBA_DISABLE_JIT=1`.",
        "",
        "| module | tests | mutants | killed | survived | equiv. | score | wall [s] | CPU [s] |",
        "| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |",
    ]
    notes: list[str] = []
    for r in results.values():
        lines.append(
            f"| `{r['path']}` | {', '.join(f'`{t}`' for t in r['tests'])} | {r['mutants']} | "
            f"{r['killed']} | {r['survived']} | {r['equivalent']} | {100 * r['score']:.1f} % | "
            f"{r['seconds']:.0f} | {r.get('cpu_seconds', math.nan):.0f} |"
        )
        if r.get("rerun"):
            notes.append(f"- `{r['path']}`: mutants of {', '.join(r['rerun'])} were run "
                         "again after new tests (`--scope`, or `--survivors`: those that had "
                         "survived); the table counts the last outcome of each mutant, and its "
                         "times add all runs.")  # fmt: skip
        first = r.get("first")
        if first and first["tests"] != r["tests"]:
            eq = sum(n in EQUIVALENT.get(r["module"], {}) for n in first["not_killed"])
            notes.append(f"- `{r['path']}` before the new tests: {first['killed']} of "
                         f"{first['mutants']} mutants killed ({eq} equivalent), "
                         f"{100 * first['killed'] / (first['mutants'] - eq):.1f} %, by "
                         f"{', '.join(f'`{t}`' for t in first['tests'])}.")  # fmt: skip
        if r.get("scopes") and _unrun(r):
            lines[-1] = lines[-1].replace(f"`{r['path']}`", f"`{r['path']}` (only "
                                          f"{', '.join(r['scopes'])})", 1)  # fmt: skip
        now = hashlib.sha256((ROOT / r["path"]).read_bytes()).hexdigest()[:16]
        if now != r["source_sha256"]:
            lines[-1] = lines[-1].replace(f"`{r['path']}`", f"`{r['path']}` (stale)", 1)
            notes.append(f"- `{r['path']}` (stale): run on an earlier version of the file "
                         f"(sha256 {r['source_sha256']}, now {now}); to be run again.")  # fmt: skip
    for key, target in TARGETS.items():
        r = results.get(key)
        if r is None:
            notes.append(f"- `src/acrobot/{target.path}`: not run yet.")
        elif r.get("scopes") and _unrun(r):
            rest = _unrun(r)
            notes.append(f"- `{r['path']}`: only the functions named were run; its other "
                         f"{len(rest)} mutants were not run yet.")  # fmt: skip
    lines += notes and ["", *notes]
    lines += ["", "Wall times are on the shared 2-core machine, under `nice -n 19` beside other "
              "work, so they measure the load more than the tool; CPU is that of the test "
              "runs (each module's source hash is in `results.json`)."]  # fmt: skip
    named = [(k, n, what) for k, n, what in NAMED if k in results]
    if named:
        lines += ["", "The survivors issue 19 names:", ""]
    for key, name, what in named:
        status = {o["name"]: o["status"] for o in results[key]["outcomes"]}.get(name, "absent")
        lines.append(f"- {what} (`{name}` in `{results[key]['path']}`): {status}")
    for r in results.values():
        eqs = [o for o in r["outcomes"] if o["status"] == "equivalent"]
        alive = [o for o in r["outcomes"] if o["status"] == "survived"]
        if eqs:
            lines += ["", f"## Equivalent mutants of `{r['path']}`", ""]
            lines += [f"- line {o['line']}, `{o['old']}` → `{o['new']}`: {o['reason']}"
                      for o in eqs]  # fmt: skip
        if alive:
            lines += ["", f"## Surviving mutants of `{r['path']}` (not killed yet)", ""]
            lines += [f"- line {o['line']}, {o['kind']}: `{o['old']}` → `{o['new']}`"
                      for o in alive]  # fmt: skip
    (OUT_DIR / "README.md").write_text("\n".join(lines) + "\n")


def _merge(old: dict, new: dict) -> dict:
    """An earlier run's result with the outcomes of a later run over some scopes replacing
    theirs (same module source): the counts and times are recounted; the scopes are the
    union (none: every mutant) of both runs'."""
    redone = {o["name"]: o for o in new["outcomes"]}
    seen = {o["name"] for o in old["outcomes"]}
    outcomes = [redone.get(o["name"], o) for o in old["outcomes"]]
    outcomes += [o for o in new["outcomes"] if o["name"] not in seen]
    n = len(outcomes)
    killed = sum(o["status"] in ("killed", "timeout") for o in outcomes)
    eq = sum(o["status"] == "equivalent" for o in outcomes)
    seen_scopes = {s for s in new["scopes"] if any(_within(o["name"].split(":")[0], s)
                                                   for o in old["outcomes"])}  # fmt: skip
    # the earlier run's figures (kept from the first merge on): which mutants it left alive,
    # so that the report counts those since listed as equivalent as such
    first = old.get("first") or {
        "tests": old["tests"], "mutants": old["mutants"], "killed": old["killed"],
        "not_killed": sorted(o["name"] for o in old["outcomes"]
                             if o["status"] in ("survived", "equivalent")),
    }  # fmt: skip
    return old | {
        "first": first,  # the kill rate before the new tests
        "tests": new["tests"],  # the later run's: the same files, or more
        "outcomes": outcomes, "mutants": n, "killed": killed, "equivalent": eq,
        "survived": sum(o["status"] == "survived" for o in outcomes),
        "score": killed / (n - eq) if n > eq else 1.0,
        "seconds": old["seconds"] + new["seconds"],
        "cpu_seconds": old["cpu_seconds"] + new["cpu_seconds"],
        "scopes": sorted(set(old["scopes"]) | set(new["scopes"])) if old.get("scopes") else [],
        "rerun": sorted(set(old.get("rerun", [])) | (set(new["scopes"]) & seen_scopes)),
    }  # fmt: skip


def survivors(result: dict | None, target: Target) -> set[str]:
    """Names of the mutants that survived a module's last run (none if its source changed
    since: then every mutant must run again)."""
    if result is None:
        return set()
    src = (ROOT / "src" / "acrobot" / target.path).read_bytes()
    if hashlib.sha256(src).hexdigest()[:16] != result["source_sha256"]:
        return set()
    return {o["name"] for o in result["outcomes"] if o["status"] == "survived"}


def _iter_targets(names: Sequence[str]) -> Iterator[tuple[str, Target]]:
    for name in names or TARGETS:
        if name not in TARGETS:
            raise SystemExit(f"mutation.py: error: unknown module {name!r} "
                             f"(choose from {', '.join(TARGETS)})")  # fmt: skip
        yield name, TARGETS[name]


def main(argv: Sequence[str] | None = None) -> None:
    """Command line (module docstring)."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("modules", nargs="*", help=f"targets (default all: {', '.join(TARGETS)})")
    ap.add_argument("--list", action="store_true", help="print the mutants, run nothing")
    ap.add_argument("--jit", action="store_true", help="compile the kernels (slow)")
    ap.add_argument("--no-write", action="store_true", help="do not update docs/mutation/")
    ap.add_argument("--scope", action="append", default=[], metavar="NAME",
                    help="only the mutants of this function or class (repeatable; \"\" is the "
                         "module level)")  # fmt: skip
    ap.add_argument("--survivors", action="store_true",
                    help="only the last run's survivors (after new tests)")  # fmt: skip
    args = ap.parse_args(argv)
    targets = list(_iter_targets(args.modules))
    if args.list:
        for key, target in targets:
            src = (ROOT / "src" / "acrobot" / target.path).read_bytes()
            for m in mutants(src, target):
                print(f"{key}: line {m.line} {m.kind}: {m.name}")
        return
    path = OUT_DIR / "results.json"
    results = json.loads(path.read_text()) if path.exists() else {}
    for key, target in targets:
        names = survivors(results.get(key), target) if args.survivors else ()
        if args.survivors and not names:
            continue
        r = run_target(key, target, jit=args.jit, scopes=args.scope, names=names)
        print(f"{key}: {r.mutants} mutants, {r.killed} killed, {r.survived} survived, "
              f"{r.equivalent} equivalent: {100 * r.score:.1f} % in {r.seconds:.0f} s")  # fmt: skip
        new = asdict(r)
        old = results.get(key)
        if r.scopes and old and old["source_sha256"] == r.source_sha256:
            new = _merge(old, new)
        results[key] = new
        results = {k: results[k] for k in TARGETS if k in results}
        if not args.no_write:
            write_report(results)


if __name__ == "__main__":
    main()
