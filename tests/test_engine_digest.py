"""The engine digest covers every module whose compiled code decides a row's bits.

:func:`acrobot.analysis.basin.engine_digest` hashes the modules listed in ``_ENGINE_MODULES``
(and, for the SIMD kernel, ``_FAST_MODULES``). A compiled function the kernels call from a
module missing there could change a row's result without changing the digest (a stored
sweep would then be extended with other equations). The modules are derived from the code:
the numba functions reachable, through the names their Python sources use, from the kernels'
own compiled functions and from the compiled function of every controller family's default
controller (the kind table's torque, or a :class:`~acrobot.controllers.Compiled`'s
function, as the MPC's).
"""

from __future__ import annotations

import importlib
import pkgutil
import types

import pytest
from numba.core.dispatcher import Dispatcher
from numba.core.extending import _Intrinsic

from acrobot.analysis import basin
from acrobot.batch import controller_spec
from acrobot.controllers.compiled import KIND_COMPILED
from acrobot.controllers.registry import FAMILIES, make_controller
from acrobot.kernels import CONTROL_KINDS


def _compiled_in(module: types.ModuleType) -> list:
    """The numba functions (dispatchers, intrinsics) a module defines."""
    return [
        v
        for v in vars(module).values()
        if isinstance(v, Dispatcher | _Intrinsic) and _module_of(v) == module.__name__
    ]


def _module_of(fn) -> str:
    py = fn.py_func if isinstance(fn, Dispatcher) else fn._defn
    return py.__module__


def _names(code: types.CodeType) -> set[str]:
    """Every name a code object (and the functions nested in it) looks up."""
    out = set(code.co_names) | set(code.co_freevars)
    for c in code.co_consts:
        if isinstance(c, types.CodeType):
            out |= _names(c)
    return out


def _callees(fn) -> list:
    """The numba functions the Python source of ``fn`` refers to (globals, attributes of
    modules it names, closure cells)."""
    py = fn.py_func if isinstance(fn, Dispatcher) else fn._defn
    names = _names(py.__code__)
    g = py.__globals__
    found = []
    cells = [c.cell_contents for c in (py.__closure__ or ()) if c.cell_contents is not None]
    for v in [g[n] for n in names if n in g] + cells:
        if isinstance(v, Dispatcher | _Intrinsic):
            found.append(v)
        elif isinstance(v, types.ModuleType):
            found += [
                getattr(v, n)
                for n in names
                if isinstance(getattr(v, n, None), Dispatcher | _Intrinsic)
            ]
    return found


def _reachable(roots: list) -> set[str]:
    """Modules defining a numba function reachable from ``roots``."""
    seen: dict[int, object] = {}
    todo = list(roots)
    while todo:
        fn = todo.pop()
        if id(fn) in seen:
            continue
        seen[id(fn)] = fn
        todo += _callees(fn)
    return {_module_of(f) for f in seen.values()}


def _package_functions(name: str) -> list:
    pkg = importlib.import_module(name)
    mods = [pkg] + [
        importlib.import_module(f"{name}.{m.name}") for m in pkgutil.iter_modules(pkg.__path__)
    ]
    return [f for m in mods for f in _compiled_in(m)]


def _controller_functions(paper) -> list:
    """The compiled torque of each family's default controller and of each kind."""
    out = [f for _, f in CONTROL_KINDS.values()]
    for name in FAMILIES:
        spec = controller_spec(make_controller(name, paper))
        assert spec is not None, name
        if spec.kind == KIND_COMPILED:
            out.append(spec.controller.function)
    return out


def _covered(module: str, listed: tuple[str, ...]) -> bool:
    # engine_digest hashes a listed package's own files (not its subpackages')
    return module in listed or module.rpartition(".")[0] in listed


@pytest.mark.parametrize("precision", ["exact", "fast"])
def test_digest_lists_every_module_the_kernels_call(paper, precision):
    roots = _package_functions("acrobot.kernels") + _controller_functions(paper)
    listed = basin._ENGINE_MODULES
    if precision == "fast":
        roots += _package_functions("acrobot.batch.simd")
        listed = listed + basin._FAST_MODULES
    reach = _reachable(roots)
    # the walk finds what it must: the kind table's cores and the MPC's planning step
    assert {"acrobot.dynamics", "acrobot.controllers.com_sip", "acrobot.kernels.row"} <= reach
    assert "acrobot.derivatives" in reach
    if precision == "fast":
        assert "acrobot.batch.simd.block" in reach
    missing = sorted(m for m in reach if not _covered(m, listed))
    assert not missing, f"engine digest ({precision}) lacks {missing}"


def test_every_listed_module_exists():
    for name in basin._ENGINE_MODULES + basin._FAST_MODULES:
        importlib.import_module(name)
