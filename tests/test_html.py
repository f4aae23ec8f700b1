"""The browser pages as data: self-contained, carrying what they show; replays equal the map.

What the pages do in a browser is tested in ``test_html_browser.py``.
"""

from __future__ import annotations

import base64
import json
import math
import re

import numpy as np
import pytest

from acrobot import LQR, AcrobotParams, ComSip, simulate
from acrobot.analysis.basin import basin_map
from acrobot.analysis.compare import compare_grid
from acrobot.analysis.replay import basin_replays, basin_states, compare_replays, subset_rows
from acrobot.cli import main
from acrobot.controllers import PAPER_GAINS
from acrobot.viz.html import basin_page, compare_page, run_data, run_page
from acrobot.viz.html._page import ANGLE_MISSING, ANGLE_SCALE, encode_angles

PARAMS = AcrobotParams.paper()


def page_data(page: str) -> dict:
    m = re.search(r'<script type="application/json" id="acrobot-data">(.*?)</script>', page, re.S)
    assert m, "no data element"
    return json.loads(m.group(1))


def assert_self_contained(page: str) -> None:
    """Nothing is fetched: no external script, style, image or font, no URL at all."""
    assert "<script src" not in page and "<link" not in page
    assert re.search(r"https?://", page) is None
    assert page.count("<script") == 2  # the data and the one inline script
    assert page.rstrip().endswith("</html>")


@pytest.fixture(scope="module")
def small_basin():
    ctrl = ComSip(PARAMS, gains=PAPER_GAINS, variant="literal")
    ds = basin_map(PARAMS, ctrl, thp_deg=(-30.0, 15.0, 4), tha_deg=(-30.0, 10.0, 3),
                   rates=((0.0, 0.0), (0.5, 0.0)), t_final=3.0, dt=1e-3)  # fmt: skip
    return ctrl, ds


def test_run_page_is_self_contained_and_carries_the_run():
    ctrl = ComSip(PARAMS, gains=PAPER_GAINS, variant="literal")
    traj = simulate(PARAMS, ctrl, np.radians([10.0, -35.0, 0.0, 0.0]), 2.0, push=(5, 0, 0.5, 1))
    page = run_page(traj, title="Fig. 3 </script> case")
    assert_self_contained(page)
    d = page_data(page)
    assert d == run_data(traj, title="Fig. 3 </script> case")
    idx = np.array(d["index"])
    assert idx[0] == 0 and idx[-1] == traj.t.size - 1  # first and last sample kept
    # the values are the run's, rounded to 6 decimals (angles) and 4 (θs in degrees)
    np.testing.assert_allclose(d["thp"], traj.x[idx, 0], atol=0.5e-6)
    np.testing.assert_allclose(d["ths"], np.degrees(traj.theta_s[idx]), atol=0.5e-4)
    np.testing.assert_allclose(d["rs"], traj.r_s[idx], atol=0.5e-6)
    assert d["push"] == {"fx": 5.0, "fy": 0.0, "t0": 0.5, "t1": 1.0}


def test_angles_round_trip_modulo_two_pi_to_half_a_unit():
    a = np.array([0.0, 1.0, -3.0, 3.14159, 7.0, -100.0, np.nan])
    raw = np.frombuffer(base64.b64decode(encode_angles(a)), dtype="<i2")
    assert raw[-1] == ANGLE_MISSING
    back = raw[:-1] / ANGLE_SCALE
    err = np.angle(np.exp(1j * (back - a[:-1])))  # difference modulo 2π
    assert np.max(np.abs(err)) <= 0.5 / ANGLE_SCALE + 1e-12


def test_subset_rows_is_regular_and_capped():
    assert np.array_equal(subset_rows((3, 4), None), np.arange(12))
    rows = subset_rows((73, 73), 1600)
    assert rows.size <= 1600 and rows.size == 37 * 37  # every 2nd point of each axis
    ip, ia = np.divmod(rows, 73)
    assert set(np.unique(ip)) == set(range(0, 73, 2)) and set(np.unique(ia)) == set(range(0, 73, 2))
    with pytest.raises(ValueError, match="max_cells"):
        subset_rows((3, 3), 0)


def test_basin_replays_end_where_the_map_ends(small_basin):
    ctrl, ds = small_basin
    reps = basin_replays(ds, ctrl, frame_dt=0.1)
    assert len(reps) == 2
    x0s = basin_states(ds).reshape(2, 12, 4)
    for k, rep in enumerate(reps):
        assert np.array_equal(rep.rows, np.arange(12))
        np.testing.assert_allclose(rep.t, np.arange(31) * 0.1, atol=1e-12)
        np.testing.assert_array_equal(rep.angles[:, 0, :], x0s[k, :, :2])
        # the same engine and scheme: the last sample is the map's x_final, bit for bit
        final = ds["x_final"].isel(velocity=k).values.reshape(12, 4)[:, :2]
        np.testing.assert_array_equal(rep.angles[:, -1, :], final)


def test_basin_page_cells_match_the_dataset(small_basin):
    ctrl, ds = small_basin
    reps = basin_replays(ds, ctrl, max_cells=6)
    page = basin_page(ds, reps)
    assert_self_contained(page)
    d = page_data(page)
    assert [len(p["status"]) for p in d["panels"]] == [12, 12]
    for k, p in enumerate(d["panels"]):
        sl = ds.isel(velocity=k)
        conv = sl["converged"].values.ravel()
        assert p["status"] == "".join("2" if dv else "1" if c else "0"
                                      for c, dv in zip(conv, sl["diverged"].values.ravel(),
                                                       strict=True))  # fmt: skip
        assert p["replay"]["rows"] == [int(r) for r in subset_rows((4, 3), 6)]
        n = len(p["replay"]["rows"]) * p["replay"]["m"] * 2
        assert len(base64.b64decode(p["replay"]["angles"])) == 2 * n
    assert d["t_final"] == 3.0 and math.isclose(d["lp"], PARAMS.lp)


def test_compare_page_has_one_map_per_controller():
    ctrls = {"comsip": ComSip(PARAMS, gains=PAPER_GAINS, variant="literal"), "lqr": LQR(PARAMS)}
    res = compare_grid(
        PARAMS, ctrls, thp_deg=(-10.0, 10.0, 3), tha_deg=(-10.0, 10.0, 2), t_final=2.0
    )
    reps = compare_replays(res, ctrls, frame_dt=0.2)
    d = page_data(compare_page(res, reps))
    assert [p["name"] for p in d["panels"]] == ["comsip", "lqr"]
    for p in d["panels"]:
        r = res.rows[p["name"]]
        assert p["status"] == "".join("2" if dv else "1" if c else "0"
                                      for c, dv in zip(r["converged"], r["diverged"],
                                                       strict=True))  # fmt: skip
        assert p["replay"]["m"] == 11
    with pytest.raises(ValueError, match="no controller given for lqr"):
        compare_replays(res, {"comsip": ctrls["comsip"]})


def test_cli_html_outputs(tmp_path, capsys):
    out = tmp_path / "run.html"
    assert main(["simulate", "--t-final", "1", "--html", str(out)]) == 0
    assert f"wrote {out}" in capsys.readouterr().out
    assert_self_contained(out.read_text(encoding="utf-8"))
    out = tmp_path / "map.html"
    # --hold below the 1 s run (a --hold not shorter than the run is refused before work)
    args = ["basin", "--thp", "-20,20,2", "--tha", "-20,20,2", "--t-final", "1", "--hold",
            "0.5", "--html", str(out), "--html-cells", "3"]  # fmt: skip
    assert main(args) == 0
    d = page_data(out.read_text(encoding="utf-8"))
    assert len(d["panels"][0]["replay"]["rows"]) <= 3
    capsys.readouterr()


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["simulate", "--html", "run.png"], "html"),
        (["compare", "--set", "random", "--n", "2", "--html", "c.html"], "needs --set grid"),
    ],
)
def test_cli_html_bad_input_is_one_line_exit_2(tmp_path, capsys, monkeypatch, args, message):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(SystemExit) as e:
        code = main(args)
        raise SystemExit(code)
    assert e.value.code == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1
