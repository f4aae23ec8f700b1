"""Design files, read strictly and written atomically: every refusal names its cause.

Pins each check of :mod:`acrobot.design` (``bench/mutation.py design`` plants mistakes in
them): the torque limit (positive, ``inf`` meaning none, the family's own clip following
it), the strict reading (unknown keys, format, missing keys, lacking values, options or plant
fields, nulls) through :func:`~acrobot.design.load` (schema first) and through
:meth:`~acrobot.design.Design.from_dict` (its own checks), the JSON conversion of what a
design records, and :func:`~acrobot.design.save` (a committed design re-saves byte for byte,
mode from the umask, a temporary file beside the target and none left after a failure).
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from pathlib import Path

import numpy as np
import pytest

from acrobot.controllers.base import Saturated
from acrobot.design import FORMAT, Design, load, save
from acrobot.params import AcrobotParams

COMMITTED = sorted((Path(__file__).parents[1] / "designs").rglob("*.json"))
PAPER = AcrobotParams.paper()
GAINS = {"Kpt": 900.0, "Kdt": 900.0, "Kpr": 350.0, "Kdr": -900.0}


def _file(**changes) -> dict:
    data = Design("comsip", GAINS, PAPER, 50.0, {"variant": "consistent"}).to_dict()
    data.update(changes)
    return data


def _write(tmp_path: Path, data) -> Path:
    path = tmp_path / "d.json"
    path.write_text(json.dumps(data))
    return path


# ------------------------------------------------------------------------ the limit
def test_a_design_checks_its_params_and_torque_limit() -> None:
    with pytest.raises(ValueError, match="params must be AcrobotParams"):
        Design("comsip", GAINS, PAPER.to_dict())
    for bad in (0.0, -5.0, math.nan, -math.inf):
        with pytest.raises(ValueError, match="torque limit must be positive"):
            Design("comsip", GAINS, PAPER, bad)
    assert Design("comsip", GAINS, PAPER, 0.5).torque_limit == 0.5
    assert Design("comsip", GAINS, PAPER, math.inf).torque_limit is None
    assert Design("comsip", GAINS, PAPER).torque_limit is None


def test_the_controller_is_saturated_only_under_a_limit() -> None:
    x = np.array([1.0, -0.5, 2.0, 1.0])
    free = Design("comsip", GAINS, PAPER)
    assert not isinstance(free.controller, Saturated)
    assert free.controller(0.0, x) == free.unclipped(0.0, x)
    limited = Design("comsip", GAINS, PAPER, 5.0)
    assert isinstance(limited.controller, Saturated) and limited.controller.torque_limit == 5.0
    assert abs(free.controller(0.0, x)) > 5.0 and abs(limited.controller(0.0, x)) == 5.0


def test_the_family_clip_follows_the_design_limit_unless_given() -> None:
    """Spong's swing-up has its own ``limit``: the design's torque limit fills it when the
    values do not give it; a given value stays; without a limit it keeps its default."""
    default = Design("spong", {}, PAPER).values["limit"]
    assert Design("spong", {}, PAPER, 7.5).values["limit"] == 7.5 != default
    assert Design("spong", {"limit": 3.0}, PAPER, 7.5).values["limit"] == 3.0
    assert Design("spong", {}, PAPER, None).values["limit"] == default
    assert "limit" not in Design("comsip", GAINS, PAPER, 7.5).values


# ------------------------------------------------------------------------ reading
def test_from_dict_keeps_options_found_for_and_scores() -> None:
    data = _file(found_for={"set": "torus 3"}, scores={"fraction": 0.5})
    d = Design.from_dict(data)
    assert d.options == {"variant": "consistent"}
    assert d.found_for == {"set": "torus 3"} and d.scores == {"fraction": 0.5}
    assert d.torque_limit == 50.0 and d.params == PAPER and dict(d.values) == GAINS
    lqr = Design("lqr", {}, PAPER).to_dict()
    for key in ("options", "found_for", "scores"):
        del lqr[key]
    back = Design.from_dict(lqr)
    assert back.options == {} and back.found_for == {} and back.scores == {}


@pytest.mark.parametrize(
    "data, message",
    [
        ([1, 2], "mapping: a design file holds a JSON object"),
        (_file(colour="red", size=1), "mapping: unknown key.s. colour, size$"),
        (_file(format="acrobot-design/0"), "not a design file .format must be 'acrobot-design/1'"),
        ({k: v for k, v in _file().items() if k not in ("plant", "torque_limit")},
         "mapping: missing plant, torque_limit$"),
        (_file(values=[1.0]), "mapping: values and options are JSON objects"),
        (_file(options=["literal"]), "mapping: values and options are JSON objects"),
        (_file(values={"Kpt": 1.0}), "values lack Kdt, Kpr, Kdr .a comsip design"),
        (_file(options={}), "options lack variant"),
        (_file(plant={k: v for k, v in PAPER.to_dict().items() if k not in ("g", "Ia")}),
         "mapping: plant lacks Ia, g"),
        (_file(values=GAINS | {"Kdt": None, "Kdr": None}), "values Kdt, Kdr are null"),
        (_file(values=GAINS | {"Kpt": "x"}), "^mapping: "),
    ],
)  # fmt: skip
def test_from_dict_refuses_what_a_saved_design_cannot_hold(data, message: str) -> None:
    with pytest.raises(ValueError, match=message) as e:
        Design.from_dict(data)
    assert str(e.value).startswith("mapping: ") and str(e.value).count("mapping: ") == 1


@pytest.mark.parametrize(
    "data, message",
    [
        (_file(colour="red"), "unknown key.s. colour$"),
        (_file(format="other"), "not a design file .format must be 'acrobot-design/1'.$"),
        ({k: v for k, v in _file().items() if k != "torque_limit"}, "missing torque_limit$"),
        (_file(torque_limit=-1.0), r"torque_limit: .*\(design.schema.json\)$"),
        (
            _file(plant={k: v for k, v in PAPER.to_dict().items() if k != "g"}),
            r"plant: 'g' is a required property \(design.schema.json\)$",
        ),
        ([1, 2], "a design file holds a JSON object$"),
    ],
)
def test_load_names_the_file_and_the_cause(tmp_path: Path, data, message: str) -> None:
    path = _write(tmp_path, data)
    with pytest.raises(ValueError, match=f"^{path}: {message}"):
        load(path)


def test_load_reads_what_save_wrote_and_refuses_unreadable_files(tmp_path: Path) -> None:
    d = Design("comsip", GAINS, PAPER, 50.0, {"variant": "consistent"}, {"a": 1}, {"b": 2.5})
    assert load(save(d, tmp_path / "ok.json")) == d
    with pytest.raises(ValueError, match=r"cannot read design file .*: No such file or dir"):
        load(tmp_path / "missing.json")
    (tmp_path / "latin.json").write_bytes(b'{"family": "\xe9"}')
    with pytest.raises(ValueError, match="cannot read design file .*codec can't decode"):
        load(tmp_path / "latin.json")
    (tmp_path / "junk.json").write_text('{\n"a": nope}')
    with pytest.raises(ValueError, match=r"junk.json: not JSON \(line 2: Expecting value\)"):
        load(tmp_path / "junk.json")


# ------------------------------------------------------------------------ writing
def test_what_a_design_records_is_written_as_plain_json(tmp_path: Path) -> None:
    found = {"grid": np.arange(3), "nan": math.nan, "n": np.int64(4), "t": (1.5, math.inf),
             "name": "torus", "ok": True}  # fmt: skip
    d = Design("comsip", GAINS, PAPER, found_for=found, scores={"f": np.float64(0.25)})
    data = json.loads(save(d, tmp_path / "d.json").read_text())
    assert data["found_for"] == {"grid": [0, 1, 2], "nan": None, "n": 4, "t": [1.5, None],
                                 "name": "torus", "ok": True}  # fmt: skip
    assert data["scores"] == {"f": 0.25} and data["format"] == FORMAT


@pytest.mark.parametrize("path", [p for p in COMMITTED if "_500" not in p.name][:3])
def test_a_committed_design_re_saves_byte_for_byte(tmp_path: Path, path: Path) -> None:
    """Two-space indent, non-ASCII kept as is (the committed files have θ), a final
    newline: what ``save`` writes is what is committed."""
    text = path.read_bytes()
    assert any(b > 127 for b in text)
    assert save(load(path), tmp_path / path.name).read_bytes() == text


def test_save_sets_the_mode_from_the_umask(tmp_path: Path) -> None:
    old = os.umask(0o022)
    try:
        mode = save(Design("lqr", {}, PAPER), tmp_path / "d.json").stat().st_mode & 0o777
        left = os.umask(0o022)  # what save left behind: the umask it found
    finally:
        os.umask(old)
    assert mode == 0o644 and left == 0o022  # no execute bit for anyone


def test_save_writes_beside_the_target_and_cleans_up_a_failure(tmp_path, monkeypatch) -> None:
    made: list[str] = []
    real = tempfile.mkstemp

    def spy(*args, **kw):
        made.append(kw["dir"])
        return real(*args, **kw)

    monkeypatch.setattr(tempfile, "mkstemp", spy)
    monkeypatch.chdir(tmp_path)
    (tmp_path / "sub").mkdir()
    save(Design("lqr", {}, PAPER), tmp_path / "sub" / "d.json")
    assert [Path(m) for m in made] == [tmp_path / "sub"]
    (tmp_path / "sub" / "dir.json").mkdir()
    with pytest.raises(OSError):
        save(Design("lqr", {}, PAPER), tmp_path / "sub" / "dir.json")
    assert sorted(p.name for p in (tmp_path / "sub").iterdir()) == ["d.json", "dir.json"]
