"""Results that summarise themselves (issue 22, item 5): every public result class is a
:class:`acrobot.records.Record` (found here from the return annotations of the package's
public functions), and each has a ``repr`` under 500 characters however large its arrays, a
``summary()`` of a few lines, ``to_dict()`` and a ``table()`` that returns a ``str``."""

from __future__ import annotations

import dataclasses
import importlib
import inspect
import pkgutil
import typing

import numpy as np
import pytest

import acrobot
from acrobot.params import AcrobotParams
from acrobot.records import REPR_MAX, Record

PAPER = AcrobotParams.paper()

#: Dataclasses public functions return that are inputs, settings or controllers, not results.
NOT_RESULTS = {
    "acrobot.params.AcrobotParams",
    "acrobot.criteria.ConvergenceCriterion",
    "acrobot.simulate.Push",
    "acrobot.design.Design",
    "acrobot.controllers.base.KernelSpec",
    "acrobot.controllers.base.Layout",
    "acrobot.controllers.compiled.Compiled",
    "acrobot.controllers.lqr.LQR",
    "acrobot.controllers.planning.PlannedSwingUp",
    "acrobot.controllers.switching.ComSipThenLQR",
    "acrobot.controllers.family.Parameter",
    "acrobot.controllers.family.Family",
    "acrobot.batch.simd.stop.StopCertificate",
    "acrobot.analysis.robustness.config.RobustnessConfig",
    "acrobot.analysis.sweep.description.Sweep",
    "acrobot.analysis.sweep.description.Output",
    "acrobot.grids.Torus",
}
#: Layers above the library (the report and the command line): not searched.
ABOVE = ("acrobot.cli", "acrobot.paper", "acrobot.viz")


def _modules():
    for m in pkgutil.walk_packages(acrobot.__path__, "acrobot."):
        if m.name.startswith(ABOVE):
            continue
        try:
            yield importlib.import_module(m.name)
        except ImportError:  # an optional dependency that is not installed
            continue


def _returned_dataclasses() -> dict[type, str]:
    """Every dataclass of the package a public function or method is annotated to return,
    with one function that returns it."""
    found: dict[type, str] = {}
    for mod in _modules():
        for name, obj in vars(mod).items():
            if name.startswith("_") or getattr(obj, "__module__", None) != mod.__name__:
                continue
            funcs = [obj] if inspect.isfunction(obj) else []
            if inspect.isclass(obj):
                for k, f in vars(obj).items():
                    f = f.__func__ if isinstance(f, classmethod | staticmethod) else f
                    if inspect.isfunction(f) and not k.startswith("_"):
                        funcs.append(f)
            for f in funcs:
                try:
                    ret = typing.get_type_hints(f).get("return")
                except Exception:  # an annotation naming an optional dependency
                    continue
                for t in (ret, *typing.get_args(ret)):
                    if (inspect.isclass(t) and dataclasses.is_dataclass(t)
                            and t.__module__.startswith("acrobot.")):  # fmt: skip
                        found.setdefault(t, f"{mod.__name__}.{f.__qualname__}")
    return found


def _name(cls: type) -> str:
    return f"{cls.__module__}.{cls.__qualname__}"


def _all_records() -> list[type]:
    list(_modules())  # every result class defined
    out, todo = [], list(Record.__subclasses__())
    while todo:
        c = todo.pop()
        out.append(c)
        todo += c.__subclasses__()
    return sorted(set(out), key=_name)


def test_every_returned_result_is_a_record():
    found = _returned_dataclasses()
    assert len(found) > 20  # the search sees the package
    missing = [f"{_name(c)} (from {f})" for c, f in found.items()
               if not issubclass(c, Record) and _name(c) not in NOT_RESULTS]  # fmt: skip
    assert not missing, "results that are not Records: " + "; ".join(missing)


# ------------------------------------------------------------------------ the examples
def _x0s(n: int = 64) -> np.ndarray:
    rng = np.random.default_rng(0)
    return rng.uniform(-1, 1, (n, 4)) * np.array([0.05, 0.05, 0.1, 0.1])


def _trajectory():
    from acrobot import ComSip, simulate

    return simulate(PAPER, ComSip(PAPER), np.radians([10, -35, 0, 0]), 0.5)


def _batch():
    from acrobot import LQR
    from acrobot.batch import simulate_many

    return simulate_many(PAPER, LQR(PAPER), _x0s(5000), 0.3, record_every=50)


def _verification():
    from acrobot import LQR
    from acrobot.analysis.almost_global import verify_design

    return verify_design(PAPER, LQR(PAPER), n_torus=4, rates=[(0.0, 0.0)], n_slice=3,
                         n_random=5, t_final=2.5)  # fmt: skip


def _compare():
    from acrobot import LQR, ComSip
    from acrobot.analysis.compare import compare_controllers

    return compare_controllers(PAPER, {"lqr": LQR(PAPER), "comsip": ComSip(PAPER)}, _x0s(), 2.5)


def _tune():
    from acrobot.analysis.tune import tune_design

    return tune_design("ncpfl", PAPER, _x0s(3), 2, t_final=2.5, n_startup=1)


def _robustness():
    from acrobot import LQR
    from acrobot.analysis.robustness import RobustnessConfig, robustness_benchmark

    cfg = RobustnessConfig.quick(n_starts=2, t_final=1.5)
    return robustness_benchmark(PAPER, {"lqr": LQR(PAPER)}, cfg, 0, progress=False)


def _their_trajectory():
    from acrobot.analysis.realaigym import scoring as rg

    t = np.arange(_BIG) * 0.002
    return rg.Trajectory(t=t, x=np.zeros((_BIG, 4)), u=np.zeros((_BIG, 2)))


#: Real results, from small runs, for the classes whose summary reads their data closely;
#: the other classes are filled with synthetic values of their annotated types.
REAL = {
    "acrobot.simulate.Trajectory": _trajectory,
    "acrobot.batch.engine.BatchResult": _batch,
    "acrobot.analysis.almost_global.Verification": _verification,
    "acrobot.analysis.almost_global.SetResult": lambda: _verification().sets[0],
    "acrobot.analysis.compare.CompareResult": _compare,
    "acrobot.analysis.tune.result.TuneResult": _tune,
    "acrobot.analysis.realaigym.trajectory.Trajectory": _their_trajectory,
    "acrobot.analysis.robustness.result.RobustnessResult": _robustness,
}

_BIG = 10_000  # synthetic arrays are large: the repr must not grow with them


def _synthetic_value(tp: typing.Any, depth: int = 0) -> typing.Any:
    origin = typing.get_origin(tp)
    args = typing.get_args(tp)
    if tp is type(None):
        return None
    if origin in (typing.Union, getattr(__import__("types"), "UnionType", None)):
        options = [a for a in args if a is not type(None)]
        if len(options) < len(args):  # optional: the field may be None
            return None
        return _synthetic_value(options[0], depth)
    if tp is np.ndarray or origin is np.ndarray or "NDArray" in repr(tp):
        return np.zeros(_BIG)
    if tp in (float,):
        return 1.5
    if tp in (int,):
        return 3
    if tp is bool:
        return True
    if tp is str:
        return "name"
    if origin in (dict, typing.Mapping) or tp is dict:
        return {f"k{i}": 1.0 for i in range(50)}
    if origin in (list, tuple) or tp in (list, tuple):
        return [1.0] * 100 if origin is list or tp is list else (1.0, 2.0)
    if tp is AcrobotParams:
        return PAPER
    if inspect.isclass(tp) and dataclasses.is_dataclass(tp) and depth < 3:
        return _synthetic(tp, depth + 1)
    return "any"


def _synthetic(cls: type, depth: int = 0) -> typing.Any:
    if _name(cls) in REAL:
        return REAL[_name(cls)]()
    if not issubclass(cls, Record):
        try:
            return cls()
        except (TypeError, ValueError):
            pass
    hints = typing.get_type_hints(cls)
    kw = {}
    for f in dataclasses.fields(cls):
        if not f.init:
            continue
        kw[f.name] = _synthetic_value(hints[f.name], depth)
    return cls(**kw)


@pytest.fixture(scope="module")
def examples() -> dict[str, Record]:
    out = {}
    for cls in _all_records():
        name = _name(cls)
        out[name] = _synthetic(cls)
    return out


def test_every_result_has_a_short_repr_a_summary_a_dict_and_a_text_table(examples):
    assert len(examples) >= 25
    for name, res in examples.items():
        r = repr(res)
        assert len(r) <= REPR_MAX and r.startswith(type(res).__name__ + "("), name
        s = res.summary()
        lines = s.splitlines()
        assert isinstance(s, str) and 2 <= len(lines) <= 10, (name, s)
        assert lines[0] == type(res).__name__ + ":" and all(len(x) < 200 for x in lines), name
        d = res.to_dict()
        assert list(d) == [f.name for f in dataclasses.fields(res)], name
        t = res.table()
        assert isinstance(t, str) and t.count("\n") >= 1, name


def test_summaries_give_the_headline_numbers(examples):
    b = examples["acrobot.batch.engine.BatchResult"]
    assert len(repr(b)) <= REPR_MAX and b.x is not None and b.x.size > 100_000
    assert f"converged {int(b.converged.sum())}/{len(b)}" in b.summary()
    v = examples["acrobot.analysis.almost_global.Verification"]
    assert all(s.name in v.summary() for s in v.sets)
    assert [r["set"] for r in v.rows()] == [s.name for s in v.sets]  # the rows behind table()
    c = examples["acrobot.analysis.compare.CompareResult"]
    assert all(f"{n}: converged" in c.summary() for n in c.names)
    tr = examples["acrobot.simulate.Trajectory"]
    assert f"{tr.t.size} samples" in tr.summary()
    tu = examples["acrobot.analysis.tune.result.TuneResult"]
    assert f"best trial {tu.trial} of {tu.n_trials}" in tu.summary()
