"""The package's shared small mechanisms: the step count, the Markdown table, the missing
optional dependency."""

from __future__ import annotations

import sys

import pytest

from acrobot.extras import MissingExtra, require
from acrobot.integrate import steps
from acrobot.tables import markdown_table


def test_steps_rounds_to_the_nearest_whole_step():
    assert steps(0.3, 0.1) == 3  # 0.3 / 0.1 = 2.9999999999999996 in floating point
    assert steps(1.0, 0.3) == 3  # not divisible: the nearest count, the run ends at 0.9 s
    assert steps(1.0, 0.4) == 2  # 2.5 steps: halves go to even, as Python's round
    assert steps(1.0, 0.6) == 2  # 1.67 steps
    assert steps(0.0004, 1e-3) == 0  # shorter than half a step: no step (callers refuse it)
    assert isinstance(steps(2.0, 0.002), int)


def test_markdown_table_escapes_cells_and_aligns_numbers():
    text = markdown_table(["name", "value"], [["a|b", 1.5], ["two\nlines", 2]])
    assert text.splitlines() == [
        "| name | value |",
        "|---|---|",
        "| a\\|b | 1.5 |",
        "| two lines | 2 |",
    ]
    assert markdown_table(["a", "b", "c"], [], numeric=True).splitlines()[1] == "|---|---:|---:|"


def test_a_missing_extra_names_the_pip_extra(monkeypatch):
    monkeypatch.setitem(sys.modules, "optuna", None)  # `import optuna` now fails
    with pytest.raises(MissingExtra) as err:
        require("optuna", "tune", "the gain search")
    assert str(err.value) == "the gain search needs optuna: pip install 'acrobot[tune]'"
    assert isinstance(err.value, ImportError) and err.value.extra == "tune"
    assert require("math", "none", "anything").sqrt(4.0) == 2.0


def _analysis_functions():
    import importlib
    import inspect
    import pkgutil

    import acrobot.analysis

    for info in pkgutil.walk_packages(acrobot.analysis.__path__, "acrobot.analysis."):
        if any(part.startswith("_") for part in info.name.split(".")):
            continue
        mod = importlib.import_module(info.name)
        for name, obj in vars(mod).items():
            if inspect.isfunction(obj) and obj.__module__ == mod.__name__ and name[0] != "_":
                yield f"{info.name}.{name}", obj


def test_no_public_analysis_function_returns_a_plain_dict():
    """Results are records (frozen dataclasses with ``to_dict``); a collection keyed by the
    caller's names (controllers, sets, criteria) is typed as a ``Mapping``."""
    import inspect

    found = dict(_analysis_functions())
    assert len(found) > 50  # the walk reached the subpackages
    bad = []
    for qual, f in found.items():
        ret = inspect.signature(f).return_annotation
        text = ret if isinstance(ret, str) else getattr(ret, "__name__", str(ret))
        if text == "dict" or text.startswith(("dict[", "Dict")) or ret is dict:
            bad.append(qual)
    assert bad == []


def test_records_give_their_fields_as_a_dict():
    from acrobot.analysis.robustness import RobustnessConfig, robustness_size
    from acrobot.params import AcrobotParams

    size = robustness_size(RobustnessConfig(n_starts=2), AcrobotParams.paper(), 3)
    d = size.to_dict()
    assert list(d) == ["cases", "runs", "steps", "bytes"]
    assert d["runs"] == size.cases * 3 * 2 and d["bytes"] == size.bytes
    with pytest.raises(AttributeError):
        size.runs = 0  # frozen


def test_no_module_over_600_lines():
    """Issue 18: a module a maintainer can read whole (split by what it does, not by size)."""
    from pathlib import Path

    import acrobot

    root = Path(acrobot.__file__).parent
    sizes = {p.relative_to(root).as_posix(): len(p.read_text().splitlines())
             for p in root.rglob("*.py")}  # fmt: skip
    assert len(sizes) > 100  # the walk reached the subpackages
    assert {k: n for k, n in sizes.items() if n > 600} == {}
