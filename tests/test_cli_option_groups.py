"""The option groups of :mod:`acrobot.cli.options` on parsers of their own, in process: what
each ``add_*`` adds (and only when asked), its defaults, and what each ``*_from_args`` builds
or refuses (tests/test_cli_common.py has the common paths, tests/test_cli_options.py the
commands).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import pytest

from acrobot.cli._common import Parser
from acrobot.cli.options import (
    DEFAULT_MAX_MEMORY,
    _name_list,
    add_controller,
    add_grid_axis,
    add_output,
    add_plant,
    add_precision,
    add_run,
    check_design_plant,
    controller_from_args,
    controllers_from_args,
    plant_label,
    precision_from_args,
    precision_label,
)
from acrobot.controllers import PAPER_GAINS, ComSip, NonCollocatedPFL, SpongSwingUp

ROOT = Path(__file__).resolve().parents[1]


def _options(p: argparse.ArgumentParser) -> set[str]:
    return {o for a in p._actions for o in a.option_strings}


def _many(**kw) -> Parser:
    p = Parser(prog="acrobot test")
    add_plant(p)
    add_controller(p, default=("comsip", "lqr"), many=True, **kw)
    return p


# ------------------------------------------------------------------------------ the run
def test_the_memory_default_is_the_documented_one(capsys):
    """1500 MiB: docs/usage.md and ``--help`` say 1.46 GB."""
    assert DEFAULT_MAX_MEMORY == 1500 * 1024 * 1024
    assert (
        "refusing above `--max-memory` (default 1.46 GB of estimated"
        in (ROOT / "docs" / "usage.md").read_text()
    )
    p = Parser(prog="acrobot test")
    add_run(p, t_final=5.0)
    assert p.parse_args([]).max_memory == DEFAULT_MAX_MEMORY
    p.print_help()
    assert "(default: 1.46G)" in " ".join(capsys.readouterr().out.split())


def test_add_run_adds_what_is_asked_with_its_defaults():
    p = Parser(prog="acrobot test")
    add_run(p, t_final=5.0, seed="seed of the draw")
    assert _options(p) >= {"--t-final", "--dt", "--torque-limit", "--workers", "--seed",
                           "--max-memory"}  # fmt: skip
    args = p.parse_args([])
    assert (args.t_final, args.dt, args.torque_limit, args.seed, args.workers) == (
        5.0, 1e-3, None, 0, None,
    )  # fmt: skip
    bare = Parser(prog="acrobot test")
    add_run(bare, t_final=None, dt=False, torque_limit=False, workers=None, max_memory=False)
    assert _options(bare) == {"-h", "--help", "--t-final"}
    assert bare.parse_args([]).t_final is None


def test_precision_is_exact_unless_fast():
    p = Parser(prog="acrobot test")
    add_precision(p, note="and says so")
    assert precision_from_args(p.parse_args([])) == "exact"
    assert precision_from_args(p.parse_args(["--fast"])) == "fast"
    assert precision_from_args(argparse.Namespace()) == "exact"  # a command without --fast
    assert (precision_label("fast"), precision_label("exact")) == ("fast SIMD kernel",
                                                                   "exact kernel")  # fmt: skip
    assert "; and says so" in " ".join(p.format_help().split())


# ------------------------------------------------------------------- outputs and grids
def test_output_metavar_is_the_first_suffix_unless_given():
    p = Parser(prog="acrobot test")
    add_output(p, "--plot", "plot", "the map")
    add_output(p, "--csv", "csv", "the table", metavar="TABLE.csv")
    meta = {a.dest: a.metavar for a in p._actions}
    assert meta["plot"] == "OUT.png" and meta["csv"] == "TABLE.csv"


def test_grid_axis_needs_its_count_unless_optional(capsys):
    p = Parser(prog="acrobot test")
    add_grid_axis(p, "--thp", (-180.0, 180.0, 5), "θp")
    add_grid_axis(p, "--tha", (0.0, 90.0, None), "θa", count_optional=True)
    help_text = " ".join(p.format_help().split())
    assert "(default: -180,180,5)" in help_text and "(default: 0,90)" in help_text
    assert p.parse_args(["--tha", "0,45"]).tha[:2] == (0.0, 45.0)
    with pytest.raises(SystemExit):
        p.parse_args(["--thp", "0,45"])
    capsys.readouterr()


# ----------------------------------------------------------------------------- the plant
def test_plant_label_says_where_the_plant_came_from():
    ns = argparse.Namespace
    assert plant_label(ns(params=None, preset=None, _default_preset="spong")) == "spong"
    assert plant_label(ns(params=None, preset="paper", _default_preset="spong")) == "paper"
    assert plant_label(ns(params="p.toml", preset=None, design="d.json")) == "p.toml"
    assert plant_label(ns(params=None, preset=None, design="d.json")) == "d.json (design)"
    assert plant_label(ns(params=None, preset="spong", design="d.json")) == "spong"
    assert plant_label(ns(params=None, preset=None, _default_preset="paper")) == "paper"


def test_a_design_for_another_plant_names_the_fields_that_differ(paper):
    import dataclasses
    import types

    heavier = dataclasses.replace(paper, ma=paper.ma + 1.0, g=9.7)
    d = types.SimpleNamespace(params=paper)
    check_design_plant(d, paper, "d.json", "--preset paper")  # its own plant
    with pytest.raises(ValueError, match=r"^d\.json was designed for another plant than "
                       r"--params h\.toml \(they differ in ma, g\): a design runs on its own "
                       r"plant \(drop --params\)$"):  # fmt: skip
        check_design_plant(d, heavier, "d.json", "--params h.toml", drop="--params")
    with pytest.raises(
        ValueError, match=r"\(they differ in ma, g\): a design runs on its own plant$"
    ):
        check_design_plant(d, heavier, "d.json", "--params h.toml")


# ------------------------------------------------------------------------ the controller
def test_gains_and_threshold_options_exist_only_where_a_choice_has_them(paper):
    only = Parser(prog="acrobot test")
    add_controller(only, choices=("comsip",), default_gains=(1.0, 2.0, 3.0, 4.0))
    assert "--gains" in _options(only) and "--lqr-threshold" not in _options(only)
    args = only.parse_args(["--gains", "5,6,7,8"])
    assert controller_from_args(args, paper) == ComSip(paper, (5.0, 6.0, 7.0, 8.0), "literal")
    two = Parser(prog="acrobot test")
    add_controller(two, default="lqr", choices=("lqr", "ncpfl"))
    assert {"--controller", "--param", "--design"} <= _options(two)
    assert not {"--gains", "--lqr-threshold", "--variant", "--controllers"} & _options(two)
    assert isinstance(controller_from_args(two.parse_args(["--controller", "ncpfl"]), paper),
                      NonCollocatedPFL)  # fmt: skip
    nodesign = Parser(prog="acrobot test")
    add_controller(nodesign, design=False)
    assert "--design" not in _options(nodesign) and "--lqr-threshold" in _options(nodesign)


def test_gains_of_the_wrong_length_are_refused_not_padded(paper):
    """Three default gains (a command's) or three ``gains`` on the namespace: an error, never
    the family's fourth gain filled in."""
    three = Parser(prog="acrobot test")
    add_controller(three, choices=("comsip",), default_gains=(1.0, 2.0, 3.0))  # type: ignore[arg-type]
    with pytest.raises(ValueError):
        controller_from_args(three.parse_args([]), paper)
    p = Parser(prog="acrobot test")
    add_controller(p)
    args = p.parse_args([])
    args.gains = (1.0, 2.0, 3.0)
    with pytest.raises(ValueError):
        controller_from_args(args, paper)


def test_param_items_must_be_name_value_pairs(capsys):
    p = Parser(prog="acrobot test")
    add_controller(p)
    for bad in ("k_p", "1x=3", "k_p=1,k_d"):
        with pytest.raises(SystemExit):
            p.parse_args(["--param", bad])
        err = capsys.readouterr().err
        assert "expected NAME=VALUE pairs separated by commas" in err, err
    assert p.parse_args(["--param", "k_p=1, k_d=2"]).param == [{"k_p": 1.0, "k_d": 2.0}]


def test_a_plain_python_function_is_refused_as_a_user_controller(paper):
    """``--controller module:function`` goes to the user-function reader, never to the
    families (its message says what it needs)."""
    p = Parser(prog="acrobot test")
    add_controller(p)
    args = p.parse_args(["--controller", "math:cos"])
    with pytest.raises(ValueError, match=r"must be compiled with @numba\.njit"):
        controller_from_args(args, paper)


def test_controller_names_are_known_and_distinct():
    parse = _name_list(("lqr", "spong", "ncpfl"))
    assert parse("lqr, ncpfl") == ("lqr", "ncpfl")
    with pytest.raises(argparse.ArgumentTypeError, match=r"unknown controller name\(s\) 'pid'"):
        parse("lqr,pid")
    with pytest.raises(argparse.ArgumentTypeError, match="a controller is named twice"):
        parse("lqr,spong,lqr")


def test_several_controllers_take_the_parameters_each_has(paper):
    p = _many()
    args = p.parse_args(["--controllers", "spong,ncpfl", "--param", "k_e=3,k_p=30"])
    out = controllers_from_args(args, paper)
    assert list(out) == ["spong", "ncpfl"]
    assert isinstance(out["spong"], SpongSwingUp) and (out["spong"].k_e, out["spong"].k_p) == (
        3.0, 30.0,
    )  # fmt: skip
    alone = controllers_from_args(p.parse_args(["--controllers", "ncpfl"]), paper)["ncpfl"]
    assert out["ncpfl"] == NonCollocatedPFL(paper, 30.0, alone.k_d) and alone.k_p != 30.0
    both = controllers_from_args(p.parse_args(["--variant", "consistent"]), paper)
    assert both["comsip"] == ComSip(paper, PAPER_GAINS, "consistent")


@pytest.mark.parametrize(
    "argv, match",
    [
        (["--controllers", "lqr,ncpfl", "--param", "k_e=3"],
         r"^--param: none of lqr,ncpfl has parameter k_e$"),
        (["--controllers", "lqr,spong", "--variant", "consistent"],
         r"^--variant applies to controllers with a variant, not lqr,spong$"),
        (["--controllers", "lqr", "--param", "k_p=1", "--param", "k_p=2"], "k_p is set twice"),
    ],
)  # fmt: skip
def test_several_controllers_refuse_what_none_of_them_has(paper, argv, match):
    with pytest.raises(ValueError, match=match):
        controllers_from_args(_many().parse_args(argv), paper)


def test_a_design_is_added_beside_several_controllers(paper, monkeypatch):
    import sys
    import types

    designed = NonCollocatedPFL(paper, 40.0, 9.0)
    stub = types.SimpleNamespace(params=paper, torque_limit=12.0,
                                 controller_under=lambda lim: (designed, lim))  # fmt: skip
    monkeypatch.setitem(sys.modules, "acrobot.design", types.SimpleNamespace(load=lambda _: stub))
    monkeypatch.setattr("acrobot.design", sys.modules["acrobot.design"], raising=False)
    p = _many()
    p.add_argument("--torque-limit", type=float)
    out = controllers_from_args(p.parse_args(["--design", "d.json"]), paper)
    assert list(out) == ["comsip", "lqr", "design"] and out["design"] == (designed, 12.0)
    out = controllers_from_args(p.parse_args([]), paper)
    assert list(out) == ["comsip", "lqr"]
