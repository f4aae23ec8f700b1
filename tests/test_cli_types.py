"""The argument types and the parser of :mod:`acrobot.cli._common`, at their boundaries: each
refuses what its contract refuses, with one message, and accepts what it accepts."""

from __future__ import annotations

import argparse
import errno
import math
import os
import signal
import sys
import tempfile

import pytest

from acrobot.cli import _common as c

Refused = argparse.ArgumentTypeError


def _parser() -> c.Parser:
    p = c.Parser(prog="acrobot t")
    p.add_argument("--x0", type=c.number_list(4, "THP,THA,DTHP,DTHA"))
    p.add_argument("--dt", type=c.positive_float)
    p.add_argument("--seed", type=c.nonnegative_int, default=0)
    return p


def test_parser_takes_negative_lists_records_what_was_given_and_errs_in_one_line(
    capsys, monkeypatch
):
    p = _parser()
    a = p.parse_args(["--x0", "-10,-35,0,0", "--dt=1e-3"])
    assert a.x0 == (-10.0, -35.0, 0.0, 0.0) and a.dt == 1e-3 and a.seed == 0
    assert c.given(a, "x0") and c.given(a, "dt") and not c.given(a, "seed")
    after = p.parse_known_args(["--dt", "1", "--", "--seed", "3"])[0]
    assert c.given(after, "dt") and not c.given(after, "seed")  # nothing after "--" counts
    assert c.given(argparse.Namespace(v=0), "v") and not c.given(argparse.Namespace(v=None), "v")
    monkeypatch.setattr(sys, "argv", ["acrobot", "--dt", "2"])
    assert c.given(p.parse_args(), "dt")  # the command line itself, less the program
    for argv in (["--x0", "-inf,0,0,0"], ["--d", "1"]):  # refused by the type; no abbreviation
        with pytest.raises(SystemExit) as e:
            p.parse_args(argv)
        assert e.value.code == c.EXIT_ERROR == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and err.startswith("acrobot t: error: ")
        assert err.endswith("(see 'acrobot t -h')\n")


def test_exit_codes_are_the_shell_s():
    assert c.EXIT_INTERRUPTED == 128 + signal.SIGINT
    assert c.EXIT_BROKEN_PIPE == 128 + signal.SIGPIPE


def test_one_line_and_print_error(capsys):
    assert c.one_line("a\n  b\tc ") == "a b c"
    assert c.one_line(ValueError()) == "ValueError"
    c.print_error("acrobot x", "bad\nthing")
    assert capsys.readouterr().err == "acrobot x: error: bad thing\n"


def test_parse_numbers_counts_and_refuses_non_finite_entries_unless_asked():
    assert c.parse_numbers(" 1e-3, -.5 ,2") == (1e-3, -0.5, 2.0)
    assert c.parse_numbers("1,2", 2) == (1.0, 2.0)
    for text, n in (("1,2", 3), ("1,2,3", 2), ("1,x", None), ("1,inf", None), ("nan", 1)):
        with pytest.raises(Refused):
            c.parse_numbers(text, n)
    vals = c.parse_numbers("inf,-nan", finite=False)
    assert vals[0] == math.inf and math.isnan(vals[1])
    assert c.number_list(2, "A,B")("3,4") == (3.0, 4.0)
    assert c.float_list("7") == (7.0,)
    with pytest.raises(Refused):
        c.number_list(2, "A,B")("3")


def test_signed_number_and_integer_types_at_zero():
    assert c.positive_float("1e-300") == 1e-300
    assert c.nonnegative_float("0") == 0.0
    assert c.positive_int(" 1 ") == 1 and c.nonnegative_int("0") == 0
    for f, text in ((c.positive_float, "0"), (c.positive_float, "-1"), (c.positive_float, "1,2"),
                    (c.nonnegative_float, "-1e-300"), (c.positive_int, "0"),
                    (c.positive_int, "1.5"), (c.nonnegative_int, "-1"),
                    (c.nonnegative_int, "x")):  # fmt: skip
        with pytest.raises(Refused):
            f(text)


def test_grid_axis_is_lo_hi_n_with_n_one_the_single_point():
    axis, optional = c.grid_axis(), c.grid_axis(count_optional=True)
    assert axis("-10,10,5") == (-10.0, 10.0, 5) and type(axis("0,1,2")[2]) is int
    assert axis("3,3,1") == (3.0, 3.0, 1)
    assert optional("0,1") == (0.0, 1.0, None) and optional("1,1") == (1.0, 1.0, None)
    assert optional("0,1,3") == (0.0, 1.0, 3)
    for f, text in ((axis, "0,1"), (axis, "0,1,2.5"), (axis, "0,1,0"), (axis, "1,0,3"),
                    (axis, "0,1,1"), (axis, "1,1,2"), (axis, "1,1,3"), (optional, "1,0"),
                    (optional, "0,1,2,3")):  # fmt: skip
        with pytest.raises(Refused):
            f(text)


def test_byte_size_units_are_binary_and_at_least_one_byte():
    assert c.byte_size("1") == 1 and c.byte_size("1e3") == 1000
    assert c.byte_size("1.5G") == 3 * 2**29 and c.byte_size("800M") == 800 * 2**20
    assert c.byte_size(" 2GiB ") == 2**31 and c.byte_size("1k") == 1024
    assert c.byte_size("1T") == 2**40 and c.byte_size("3kb") == 3072
    for text in ("0.5", "0", "-1G", "1e400", "1.2.3", "G", "lots", ""):
        with pytest.raises(Refused):
            c.byte_size(text)


def test_output_path_needs_a_known_suffix_in_a_writable_directory(tmp_path, monkeypatch):
    out = c.output_path([".npz", ".csv"])
    assert out(str(tmp_path / "a.npz")) == tmp_path / "a.npz"
    (tmp_path / "old.csv").write_text("x")
    assert out(str(tmp_path / "old.csv")) == tmp_path / "old.csv"  # overwriting is allowed
    for text, why in (("", "must not be empty"), (" ", "must not be empty"),
                      (str(tmp_path), "is a directory"), (str(tmp_path / "a.NPZ"), "suffix"),
                      (str(tmp_path / "a"), "suffix"),
                      (str(tmp_path / "no" / "a.npz"), "no directory")):  # fmt: skip
        with pytest.raises(Refused, match=why):
            out(text)
    real_access = os.access
    monkeypatch.setattr(os, "access", lambda p, m: False if str(p).endswith("old.csv")
                        else real_access(p, m))  # fmt: skip
    with pytest.raises(Refused, match="permission denied"):
        out(str(tmp_path / "old.csv"))  # a file the user may not write


def test_writable_dir_is_probed_by_creating_a_file(tmp_path, monkeypatch):
    c.check_writable_dir(tmp_path, "x")
    with pytest.raises(Refused, match="no directory"):
        c.check_writable_dir(tmp_path / "missing", "x")

    def refuse(*args, **kwargs):
        raise OSError(errno.EROFS, "Read-only file system")

    monkeypatch.setattr(tempfile, "TemporaryFile", refuse)
    with pytest.raises(Refused, match="Read-only"):
        c.check_writable_dir(tmp_path, "x")


def test_output_dir_is_created_later_under_a_writable_ancestor(tmp_path):
    assert c.output_dir(str(tmp_path)) == tmp_path
    assert c.output_dir(str(tmp_path / "a" / "b")) == tmp_path / "a" / "b"
    (tmp_path / "f").write_text("x")
    for text, why in (("", "must not be empty"), (" ", "must not be empty"),
                      (str(tmp_path / "f"), "is not a directory"),
                      (str(tmp_path / "f" / "sub"), "is a file")):  # fmt: skip
        with pytest.raises(Refused, match=why):
            c.output_dir(text)
