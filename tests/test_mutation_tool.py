"""bench/mutation.py plants the mistakes it says it plants, one at a time, as valid code.

Only the mutator is run here (it parses, it runs nothing); the runs themselves take minutes
and live in ``bench/`` (``docs/mutation/README.md`` has their results).
"""

from __future__ import annotations

import ast
import importlib.util
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def tool():
    spec = importlib.util.spec_from_file_location("_mutation_tool", ROOT / "bench" / "mutation.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod  # dataclasses look their module up
    spec.loader.exec_module(mod)
    yield mod
    del sys.modules[spec.name]


def _mutants(tool, key: str):
    target = tool.TARGETS[key]
    src = (ROOT / "src" / "acrobot" / target.path).read_bytes()
    return src, tool.mutants(src, target)


def test_the_two_survivors_of_issue_19_are_planted(tool) -> None:
    """``x[..., 2:]`` -> ``x[..., 3:]`` in the criterion's rate check, ``uptime / 60`` ->
    ``uptime * 60`` in the v3 score."""
    src, ms = _mutants(tool, "criteria")
    rate = [m for m in ms if m.scope == "ConvergenceCriterion.inside" and m.old == "2"
            and "x[..., 3:]" in tool.apply(src, m).decode()]  # fmt: skip
    assert len(rate) == 1
    src, ms = _mutants(tool, "realaigym_scoring")
    v3 = [m for m in ms if m.scope == "real_ai_score"
          and 'c.uptime * n["uptime"]' in tool.apply(src, m).decode()]  # fmt: skip
    assert len(v3) == 1


@pytest.mark.parametrize(
    "key", ["criteria", "design", "realaigym_scoring", "com_sip", "cli_common"]
)
def test_each_mutant_is_one_valid_change_and_names_are_unique(tool, key: str) -> None:
    src, ms = _mutants(tool, key)
    assert len(ms) > 20
    ref = ast.dump(ast.parse(src))
    for m in ms:
        text = tool.apply(src, m)
        assert ast.dump(ast.parse(text)) != ref
        assert text[: m.start] == src[: m.start] and text.endswith(src[m.end :])
    assert len({m.name for m in ms}) == len(ms)
    assert {"comparison", "constant", "raise"} <= {m.kind for m in ms}


def _spans(tool, src: bytes, nodes) -> list[tuple[int, int]]:
    at = tool._Offsets(src)
    return [(at(n.lineno, n.col_offset), at(n.end_lineno, n.end_col_offset)) for n in nodes]


@pytest.mark.parametrize("key", ["realaigym_scoring", "com_sip", "design"])
def test_docstrings_messages_and_decorators_are_left_alone(tool, key: str) -> None:
    src, ms = _mutants(tool, key)
    tree = ast.parse(src)
    untouched = [n for n in ast.walk(tree) if isinstance(n, ast.JoinedStr)]
    untouched += [d for n in ast.walk(tree) if isinstance(n, ast.FunctionDef | ast.ClassDef)
                  for d in n.decorator_list]  # fmt: skip
    untouched += [n.body[0] for n in ast.walk(tree)
                  if isinstance(n, ast.Module | ast.FunctionDef | ast.ClassDef)
                  and isinstance(n.body[0], ast.Expr)]  # fmt: skip
    spans = _spans(tool, src, untouched)
    assert spans
    for m in ms:
        if m.kind != "raise":  # a skipped raise takes its message with it
            assert not [s for s in spans if s[0] <= m.start and m.end <= s[1]], m.name
    skipped = tool.TARGETS[key].skip
    assert not [m for m in ms if m.scope.split(".")[0] in skipped]


def test_every_listed_equivalent_names_a_mutant(tool) -> None:
    for key, names in tool.EQUIVALENT.items():
        _, ms = _mutants(tool, key)
        assert set(names) <= {m.name for m in ms}, key
        assert all(len(why) > 40 for why in names.values())
