"""The option sets shared by the ``acrobot`` subcommands (:mod:`acrobot.cli.options`) and the
controller factory they call (:func:`acrobot.controllers.make_controller`)."""

from __future__ import annotations

import argparse
import math

import pytest

from acrobot import AcrobotParams
from acrobot.cli._common import Parser
from acrobot.cli.options import (
    CONTROLLER_NAMES,
    add_controller,
    add_criterion,
    add_plant,
    controller_from_args,
    controller_label,
    criterion_from_args,
    plant_from_args,
    plant_label,
)
from acrobot.controllers import (
    LQR,
    MPC,
    PAPER_GAINS,
    ComSip,
    ComSipThenLQR,
    EnergyLQR,
    NonCollocatedPFL,
    Saturated,
    SpongSwingUp,
    make_controller,
)
from acrobot.controllers.base import KIND_NAMES
from acrobot.criteria import ConvergenceCriterion

TYPES = {
    "comsip": ComSip,
    "lqr": LQR,
    "spong": SpongSwingUp,
    "ncpfl": NonCollocatedPFL,
    "comsip_then_lqr": ComSipThenLQR,
    "energy_lqr": EnergyLQR,
    "mpc": MPC,
}


def _parser(**controller_kwargs) -> Parser:
    p = Parser(prog="acrobot test")
    add_plant(p)
    add_controller(p, **controller_kwargs)
    add_criterion(p)
    return p


# --------------------------------------------------------------------------- the factory
@pytest.mark.parametrize("name", CONTROLLER_NAMES)
def test_make_controller_builds_each_name_with_its_kernel_kind(paper, name):
    ctrl = make_controller(name, paper, torque_limit=150.0)  # mpc plans inside the run's box
    assert type(ctrl) is TYPES[name]
    # the batch engine's name for it; mpc runs as a stateful compiled function
    assert KIND_NAMES[ctrl.kernel_spec().kind] == ("compiled" if name == "mpc" else name)


def test_make_controller_passes_gains_variant_threshold_and_refuses_the_rest(paper):
    c = make_controller("comsip", paper)
    assert c.gains == PAPER_GAINS and c.variant == "literal"
    c = make_controller("comsip", paper, (1.0, 2.0, 3.0, 4.0), "consistent")
    assert c.gains == (1.0, 2.0, 3.0, 4.0) and c.variant == "consistent"
    s = make_controller("comsip_then_lqr", paper, (1.0, 2.0, 3.0, 4.0), "consistent",
                        threshold=7.0)  # fmt: skip
    assert (s.comsip.gains, s.comsip.variant, s.threshold) == ((1.0, 2.0, 3.0, 4.0),
                                                               "consistent", 7.0)  # fmt: skip
    assert (
        make_controller("comsip_then_lqr", paper).threshold
        == ComSipThenLQR(ComSip(paper), LQR(paper)).threshold
    )  # the class default
    with pytest.raises(ValueError, match="unknown controller"):
        make_controller("pid", paper)
    with pytest.raises(ValueError, match="unknown variant"):
        make_controller("comsip", paper, variant="sideways")
    with pytest.raises(ValueError, match="comsip and comsip_then_lqr only"):
        make_controller("lqr", paper, gains=PAPER_GAINS)
    with pytest.raises(ValueError, match="comsip and comsip_then_lqr only"):
        make_controller("spong", paper, variant="consistent")
    with pytest.raises(ValueError, match="threshold"):
        make_controller("comsip", paper, threshold=5.0)


# ------------------------------------------------------------------------ the options
def test_defaults_are_the_paper_plant_comsip_and_the_default_criterion(paper):
    args = _parser().parse_args([])
    assert plant_from_args(args) == paper and plant_label(args) == "paper"
    ctrl = controller_from_args(args, paper)
    assert ctrl == ComSip(paper, PAPER_GAINS, "literal")
    assert criterion_from_args(args) == ConvergenceCriterion()


def test_options_reach_the_objects(tmp_path):
    toml = tmp_path / "p.toml"
    toml.write_text('preset = "paper"\nma = 6.0\n')
    argv = ["--params", str(toml), "--controller", "comsip_then_lqr", "--gains", "1,2,3,-4",
            "--variant", "consistent", "--lqr-threshold", "9", "--angle-tol-deg", "3",
            "--rate-tol", str(math.degrees(0.1)), "--hold", "1.5"]  # fmt: skip
    args = _parser().parse_args(argv)
    params = plant_from_args(args)
    assert params.ma == 6.0 and plant_label(args) == str(toml)
    ctrl = controller_from_args(args, params)
    assert ctrl == ComSipThenLQR.from_params(params, (1.0, 2.0, 3.0, -4.0), "consistent", 9.0)
    crit = criterion_from_args(args)  # --rate-tol in deg/s on the command line
    assert (crit.angle_tol_deg, crit.rate_tol, crit.hold) == (3.0, pytest.approx(0.1), 1.5)
    # the old spelling of tune's option is an alias
    old = _parser().parse_args(["--angle-tol", "3"])
    assert criterion_from_args(old) == ConvergenceCriterion(3.0)


@pytest.mark.parametrize(
    "argv, match",
    [
        (["--controller", "lqr", "--gains", "1,2,3,4"], "lqr has no parameter Kpt"),
        (["--controller", "ncpfl", "--variant", "literal"], "--variant applies to"),
        (["--controller", "comsip", "--lqr-threshold", "5"], "comsip has no parameter threshold"),
        (["--controller", "ncpfl", "--param", "k_e=3"], "ncpfl has no parameter k_e"),
    ],
)
def test_options_for_another_controller_are_refused(paper, argv, match):
    args = _parser().parse_args(argv)
    with pytest.raises(ValueError, match=match):
        controller_from_args(args, paper)


def test_usage_errors_exit_2(capsys):
    for argv in (["--preset", "paper", "--params", "x.toml"], ["--controller", "pid"],
                 ["--angle-tol-deg", "0"]):  # fmt: skip
        with pytest.raises(SystemExit) as e:
            _parser().parse_args(argv)
        assert e.value.code == 2
        assert len(capsys.readouterr().err.splitlines()) == 1


def test_single_choice_has_no_controller_option_and_its_own_default_gains(paper):
    p = _parser(choices=("comsip",), default_gains=(200.0, 100.0, 0.0, 100.0))
    with pytest.raises(SystemExit):
        p.parse_args(["--controller", "comsip"])
    args = p.parse_args(["--variant", "consistent"])
    assert controller_from_args(args, paper) == ComSip(paper, (200.0, 100.0, 0.0, 100.0),
                                                       "consistent")  # fmt: skip
    assert not any("--lqr-threshold" in a.option_strings for a in p._actions)
    with pytest.raises(ValueError, match="unknown controller"):
        add_controller(argparse.ArgumentParser(), choices=("pid",), default="pid")


def test_plant_options_parse_to_none_when_not_given(paper):
    p = Parser(prog="acrobot test")
    add_plant(p, default="spong")
    args = p.parse_args([])
    assert args.preset is None and args.params is None  # a command can tell
    assert plant_from_args(args) == AcrobotParams.spong() and plant_label(args) == "spong"
    assert plant_from_args(p.parse_args(["--preset", "paper"])) == paper
    with pytest.raises(ValueError, match="preset"):
        add_plant(Parser(prog="x"), default="moon")


@pytest.mark.parametrize("name", CONTROLLER_NAMES)
def test_labels_name_the_controller(paper, name):
    ctrl = make_controller(name, paper, torque_limit=150.0)
    assert controller_label(ctrl).startswith(name + " (")
    assert controller_label(Saturated(ctrl, 5.0)).endswith("|τa| <= 5 N m")


def test_param_reaches_any_family_parameter_and_overrides_the_shorthands(paper):
    p = _parser()
    args = p.parse_args(["--controller", "ncpfl", "--param", "k_p=30, k_d=8"])
    assert controller_from_args(args, paper) == NonCollocatedPFL(paper, 30.0, 8.0)
    args = p.parse_args(["--controller", "spong", "--param", "k_e=3", "--param", "threshold=99"])
    ctrl = controller_from_args(args, paper)
    assert (ctrl.k_e, ctrl.threshold) == (3.0, 99.0)
    for both in (["--gains", "1,2,3,4", "--param", "Kdr=-7"],
                 ["--param", "Kdr=-7", "--gains", "1,2,3,4"]):  # fmt: skip
        with pytest.raises(ValueError, match="both set Kdr: set each parameter once"):
            controller_from_args(p.parse_args(both), paper)  # never one silently dropped
    for bad in (["--param", "k_p"], ["--param", "=3"], ["--param", "k_p=x"]):
        with pytest.raises(SystemExit):
            p.parse_args(bad)


def test_design_file_gives_controller_plant_and_torque_limit(
    spong_plant, paper, tmp_path, monkeypatch
):
    """``--design FILE`` through ``acrobot.design.load`` (a stub here: the object it
    returns has ``.controller``, ``.controller_under``, ``.params`` and ``.torque_limit``)."""
    import sys
    import types

    from acrobot.cli.options import torque_limit_from_args

    designed = NonCollocatedPFL(spong_plant, 40.0, 9.0)
    seen = []

    def load(path):
        seen.append(path)
        return types.SimpleNamespace(controller=designed, unclipped=designed, params=spong_plant,
                                     torque_limit=12.0,
                                     controller_under=lambda lim: designed)  # fmt: skip

    monkeypatch.setitem(sys.modules, "acrobot.design", types.SimpleNamespace(load=load))
    monkeypatch.setattr("acrobot.design", sys.modules["acrobot.design"], raising=False)
    p = _parser()
    p.add_argument("--torque-limit", type=float)
    args = p.parse_args(["--design", "d.toml"])
    assert plant_from_args(args) == spong_plant and "d.toml" in plant_label(args)
    assert controller_from_args(args, spong_plant) is designed
    assert torque_limit_from_args(args) == 12.0 and seen == ["d.toml"]  # loaded once
    args = p.parse_args(["--design", "d.toml", "--preset", "spong", "--torque-limit", "3"])
    assert plant_from_args(args) == spong_plant and torque_limit_from_args(args) == 3.0
    with pytest.raises(ValueError, match="designed for another plant than --preset paper"):
        plant_from_args(p.parse_args(["--design", "d.toml", "--preset", "paper"]))
    with pytest.raises(ValueError, match="comes from one source, here the design file"):
        controller_from_args(p.parse_args(["--design", "d.toml", "--gains", "1,2,3,4"]), paper)


def test_every_registered_family_has_a_label_hook():
    from acrobot.controllers import FAMILIES

    assert all(f.describe is not None for f in FAMILIES.values())


def test_design_file_on_the_command_line(tmp_path, capsys):
    """A real design file (acrobot.design.save): its controller, plant and torque limit."""
    from acrobot import design
    from acrobot.cli import main

    path = design.save(design.Design("ncpfl", {"k_p": 40.0, "k_d": 9.0}, AcrobotParams.spong(),
                                     torque_limit=12.0), tmp_path / "d.json")  # fmt: skip
    assert main(["simulate", "--design", str(path), "--t-final", "0.1"]) == 0
    head = capsys.readouterr().out.splitlines()[:2]
    assert head[0] == f"acrobot simulate: params {path} (design), ncpfl (k_p = 40, k_d = 9)"
    assert head[1].endswith("|τa| <= 12 N m")  # the limit that applies, printed once
    assert main(["simulate", "--design", str(path), "--gains", "1,2,3,4"]) == 2
    assert "comes from one source, here the design file" in capsys.readouterr().err
