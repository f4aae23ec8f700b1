"""The checks of :mod:`acrobot.cli.validate` called directly on namespaces, in process: each
rule at its boundary, on both sides (tests/test_validation.py runs the same rules through
the real entry point, in subprocesses).

A namespace not made by the ``acrobot`` parser counts an option as given when its value is
not None (:func:`acrobot.cli._common.given`).
"""

from __future__ import annotations

import argparse
import os

import pytest

from acrobot.cli.validate import (
    Outputs,
    _dividing_dt,
    check_args,
    check_controller_options,
    check_request,
    fmt_bytes,
)


def ns(**kw) -> argparse.Namespace:
    return argparse.Namespace(**kw)


def one(**kw) -> argparse.Namespace:
    """A one-controller command line: every controller option present, none given."""
    base = dict(controller="comsip", design=None, controller_data=None, param=None,
                gains=None, lqr_threshold=None, variant=None)  # fmt: skip
    return ns(**(base | kw))


# ------------------------------------------------------------------ the controller rule
@pytest.mark.parametrize(
    "kw",
    [
        {},
        {"param": [{"k_p": 1.0}]},
        {"param": [{"Kpt": 1.0}, {"Kdt": 2.0}]},  # no --gains: Kpt is set once
        {"param": [{"threshold": 3.0}]},  # no --lqr-threshold
        {"gains": (1.0, 2.0, 3.0, 4.0)},
        {"lqr_threshold": 5.0},
        {"gains": (1.0, 2.0, 3.0, 4.0), "lqr_threshold": 5.0, "param": [{"k_v": 1.0}]},
        {"design": "d.json", "_many": True, "param": [{"k_p": 1.0}]},  # compare's extra one
        {"controller": "mod:fn", "controller_data": "data.npy"},
        {"controller": "mod:fn"},
    ],
)
def test_one_source_is_accepted(kw):
    check_controller_options(one(**kw))


@pytest.mark.parametrize(
    "kw, match",
    [
        ({"design": "d.json"}, r"^--design and --controller: .* here the design file"),
        ({"design": "d.json", "controller": None, "param": [{"k_p": 1.0}]},
         r"^--design and --param: "),
        ({"design": "d.json", "controller": None, "controller_data": "x.npy"},
         r"^--design and --controller-data: "),
        ({"design": "d.json", "gains": (1, 2, 3, 4), "variant": "consistent"},
         r"^--design and --controller, --gains, --variant: "),
        ({"controller": "mod:fn", "param": [{"k": 1.0}]},
         r"^--param: apply to a controller family, not to --controller mod:fn"),
        ({"controller": "mod:fn", "lqr_threshold": 2.0, "gains": (1, 2, 3, 4)},
         r"^--gains, --lqr-threshold: apply to a controller family"),
        ({"controller_data": "x.npy"}, r"^--controller-data applies to .* not comsip"),
        ({"param": [{"k_p": 1.0}, {"k_p": 2.0}]}, r"^--param: k_p is set twice"),
        ({"param": [{"Kpr": 1.0}], "gains": (1, 2, 3, 4)},
         r"^--param and --gains both set Kpr: set each parameter once"),
        ({"param": [{"threshold": 1.0}], "lqr_threshold": 2.0},
         r"^--param and --lqr-threshold both set threshold"),
    ],
)  # fmt: skip
def test_two_sources_or_a_parameter_set_twice_are_refused(kw, match):
    with pytest.raises(ValueError, match=match):
        check_controller_options(one(**kw))


def test_the_rule_reads_only_the_options_a_command_has():
    """A command without controller options passes whatever else it has; one with
    ``--controllers`` only (compare) is checked too; an option the command lacks is never
    counted as given."""
    check_controller_options(ns(param=[{"k": 1.0}, {"k": 2.0}]))
    with pytest.raises(ValueError, match="k is set twice"):
        check_controller_options(ns(controllers=("lqr",), _many=True,
                                    param=[{"k": 1.0}, {"k": 2.0}]))  # fmt: skip
    with pytest.raises(ValueError, match="k is set twice"):
        check_controller_options(ns(controller="lqr", param=[{"k": 1.0}, {"k": 2.0}]))
    # recorded by the parser: present with a value but not typed on the command line
    given_none = ns(controller="comsip", design="d.json", _given=set(), param=None)
    check_controller_options(given_none)
    with pytest.raises(ValueError, match="--design and --controller"):
        check_controller_options(ns(controller="comsip", design="d.json",
                                    _given={"controller", "design"}, param=None))  # fmt: skip


# ----------------------------------------------------------------- --dt, --push, --hold
@pytest.mark.parametrize(
    "kw",
    [
        {"t_final": 1.0, "dt": 1.0},  # one step
        {"t_final": 1.0, "dt": 0.25},
        {"t_final": 0.3, "dt": 0.1},  # 2.9999999999999996 steps: rounding, not a remainder
        {"t_final": 30.0, "dt": 6e-4},  # 50000.00000000001 steps
        {"t_final": None, "dt": 0.3},
        {"t_final": 1.0, "dt": None},
        {"t_final": None, "dt": None, "push": (1.0, 0.0, 5.0, 6.0), "hold": 9.0},
        {"t_final": 1.0, "push": (1.0, 0.0, 0.999, 2.0)},
        {"t_final": 1.0, "hold": 0.999},
    ],
)
def test_run_options_inside_the_run_are_accepted(kw):
    check_args(ns(**kw))


@pytest.mark.parametrize(
    "kw, match",
    [
        ({"t_final": 3.0, "dt": 5.0}, r"^--dt \(5 s\) is longer than --t-final \(3 s\)"),
        ({"t_final": 1.0, "dt": 1.0000001}, r"^--dt \(1 s\) is longer"),
        ({"t_final": 1.0, "dt": 0.3},
         r"^--dt 0.3 s does not divide --t-final 1 s \(3.33333 steps\).* --dt 0.25, "
         r"or --t-final 0.9$"),
        ({"t_final": 1.0, "dt": 0.4999}, r"does not divide"),
        ({"t_final": 2.0, "push": (1.0, 0.0, 2.0, 3.0)},
         r"^--push starts at 2 s, not before the run ends \(--t-final 2 s\)"),
        ({"t_final": 2.0, "hold": 2.0}, r"^--hold \(2 s\) must be shorter than the run"),
        ({"t_final": 2.0, "hold": 5.0}, r"^--hold \(5 s\)"),
    ],
)  # fmt: skip
def test_run_options_outside_the_run_are_refused(kw, match):
    with pytest.raises(ValueError, match=match):
        check_args(ns(**kw))


def test_the_controller_rule_is_part_of_check_args():
    with pytest.raises(ValueError, match="k_p is set twice"):
        check_args(one(t_final=1.0, dt=0.5, param=[{"k_p": 1.0}, {"k_p": 1.0}]))


def test_two_outputs_naming_one_file_are_refused_by_their_options(tmp_path):
    a = tmp_path / "out.png"
    check_args(ns(plot=a, save=tmp_path / "out.npz", name="out.png"))  # a str is no output
    rel = os.path.relpath(a)
    with pytest.raises(ValueError, match=r"^--plot and --html-plot name the same file"):
        check_args(ns(plot=a, **{"html_plot": type(a)(rel)}))  # the same file, spelt apart
    with pytest.raises(ValueError, match=r"^--plot and --save-as name the same file"):
        check_args(ns(plot=a, save_as=a))


# --------------------------------------------------------------------- the suggested step
@pytest.mark.parametrize(
    "t_final, dt, good",
    [
        (1.0, 0.3, 0.25),
        (3.0, 0.7, 0.6),
        (1.99, 1.0, 0.01),  # 199 is prime: the first short step is t/199, 100 k - 1 steps
        (1.01, 2.0, 1.01),  # 101 steps would give 0.01: beyond 100 k, t / k is named
        (1.0000001e-3, 3e-4, 1.0000001e-3 / 4),  # no short step: t / k, which divides
    ],
)
def test_the_suggested_step_is_short_divides_the_run_and_is_not_longer(t_final, dt, good):
    got = _dividing_dt(t_final, dt)
    assert got == pytest.approx(good, rel=1e-15, abs=0)
    steps = t_final / got
    assert abs(steps - round(steps)) <= 1e-9 * steps  # check_args would accept it
    assert got <= dt


def test_fmt_bytes_switches_to_gb_at_one_gib():
    assert fmt_bytes(2**20) == "1 MB"
    assert fmt_bytes(2**30 - 2**20) == "1.02e+03 MB"
    assert fmt_bytes(2**30) == "1 GB"
    assert fmt_bytes(3 * 2**30) == "3 GB"


# ---------------------------------------------------------------------- the size bounds
def test_request_estimates_are_returned_and_bounds_are_inclusive():
    args = ns(max_memory=1000.0)
    assert check_request(args, states=10, bytes_per_state=80.0, steps_per_state=3.0,
                         max_steps=30.0, fixed_bytes=200.0) == (1000.0, 30.0)  # fmt: skip
    # no --max-memory, no fixed part
    assert check_request(ns(), states=4, bytes_per_state=2.5, steps_per_state=0.5,
                         max_steps=2.0) == (10.0, 2.0)  # fmt: skip
    memory = r"^the request \(10 runs\) needs about .* more than --max-memory"
    with pytest.raises(ValueError, match=memory):
        check_request(args, states=10, bytes_per_state=80.0, steps_per_state=3.0,
                      max_steps=30.0, fixed_bytes=200.5)  # fmt: skip
    steps = r"^the request \(10 states x 3 steps = 30 trajectory-steps\) is more than 3e\+01: "
    with pytest.raises(ValueError, match=steps + "ask for fewer states"):
        check_request(args, states=10, bytes_per_state=1.0, steps_per_state=3.0,
                      max_steps=29.9, what="states")  # fmt: skip


# ----------------------------------------------------------------------------- Outputs
def test_outputs_discard_removes_what_it_created_and_only_that(tmp_path):
    (tmp_path / "keep").mkdir()
    with pytest.raises(RuntimeError), Outputs() as out:
        d = out.directory(tmp_path / "keep" / "new" / "deeper")
        out.write_text(d / "x.md", "x")
        out.path(d / "never.md")  # a temporary never written: discarding it is no error
        raise RuntimeError("the command failed")
    assert [p.name for p in tmp_path.iterdir()] == ["keep"]
    assert list((tmp_path / "keep").iterdir()) == []
    # a directory it created that holds another file is left, with the file
    with Outputs() as out:
        d = out.directory(tmp_path / "c")
        (d / "theirs.txt").write_text("t")
    assert (tmp_path / "c" / "theirs.txt").read_text() == "t"


def test_outputs_commit_renames_every_temporary_into_place(tmp_path):
    with Outputs() as out:
        d = out.directory(tmp_path / "a" / "b")
        out.write_text(d / "x.md", "x")
        tmp = out.path(d / "y.csv")
        assert tmp.parent == d and tmp.suffix == ".csv" and tmp.name.startswith(".y.part-")
        tmp.write_text("y")
        assert out.commit() == [d / "x.md", d / "y.csv"]
    assert sorted(p.name for p in d.iterdir()) == ["x.md", "y.csv"]
    with Outputs() as out:  # the directory exists now: no error, and it is not removed
        assert out.directory(d) == d
        out.path(d / "z.md")  # never written
    assert sorted(p.name for p in d.iterdir()) == ["x.md", "y.csv"]


def test_outputs_discard_never_raises_while_cleaning_up(tmp_path):
    """discard runs while an exception propagates: a directory it cannot remove (here one
    replaced by a symbolic link, which rmtree refuses) is left, not raised over."""
    (tmp_path / "elsewhere").mkdir()
    out = Outputs()
    d = out.directory(tmp_path / "made")
    d.rmdir()
    d.symlink_to(tmp_path / "elsewhere", target_is_directory=True)
    out.discard()
    assert d.is_symlink()
