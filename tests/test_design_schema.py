"""The JSON Schema of a design file (package data) and :func:`acrobot.design.load`'s check."""

from __future__ import annotations

import json
from pathlib import Path

import jsonschema
import pytest

from acrobot.design import load, schema

DESIGNS = sorted((Path(__file__).parents[1] / "designs").rglob("*.json"))


def test_the_schema_is_valid_and_every_committed_design_follows_it():
    jsonschema.Draft202012Validator.check_schema(schema())
    assert DESIGNS
    for path in DESIGNS:
        jsonschema.validate(json.loads(path.read_text()), schema())


@pytest.mark.parametrize(
    ("change", "where"),
    [
        (lambda d: d["plant"].update(mp="heavy"), "plant.mp"),
        (lambda d: d["plant"].update(mp=-1.0), "plant.mp"),
        (lambda d: d["values"].update(Kpt="x"), "values.Kpt"),
        (lambda d: d.update(torque_limit=0), "torque_limit"),
        (lambda d: d["plant"].update(wheels=4), "plant"),
    ],
)
def test_load_names_the_place_the_schema_refuses(tmp_path, change, where):
    data = json.loads(DESIGNS[0].read_text())
    change(data)
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(data))
    with pytest.raises(ValueError, match=rf"^{bad}: {where}: .*design\.schema\.json") as e:
        load(bad)
    assert "\n" not in str(e.value)
