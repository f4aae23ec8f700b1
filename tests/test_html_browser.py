"""The browser pages in a real browser: headless Chromium driven by Playwright.

Each page is loaded from ``file://`` with the network off; the tests check that frames change
while playing, that the scrubber puts the Acrobot where :func:`acrobot.dynamics.tip_position`
says, that a click on a basin cell plays that cell's run, and that the console stays clean.
One screenshot per page is kept under pytest's temporary directory (the path is printed).

Skipped, with the reason, where Playwright or Chromium is missing or the browser cannot start
(``.ci/run`` installs Debian's ``chromium`` and the ``browser`` extra). The browser is the
system's (``/usr/bin/chromium``, or ``ACROBOT_CHROMIUM``); ``playwright install`` is never
needed.
"""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import numpy as np
import pytest

from acrobot import LQR, AcrobotParams, ComSip, simulate
from acrobot.analysis.basin import basin_map
from acrobot.analysis.compare import compare_grid
from acrobot.analysis.replay import basin_replays, compare_replays
from acrobot.controllers import PAPER_GAINS
from acrobot.dynamics import tip_position
from acrobot.viz.html import basin_page, compare_page, run_page
from acrobot.viz.html._page import ANGLE_SCALE

PARAMS = AcrobotParams.paper()
CHROMIUM = os.environ.get("ACROBOT_CHROMIUM", "/usr/bin/chromium")
ARGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]
#: The run page keeps angles to 6 decimals (0.5e-6 rad): at most 0.5e-6 (lp + 2 la) = 0.9e-6 m
#: at the tip; JavaScript's sin/cos add ~1e-16.
RUN_TOL = 1e-6
#: A basin cell's angles are int16 (half a unit, 0.5 / ANGLE_SCALE = 4.8e-5 rad, each): at most
#: 4.8e-5 (lp + 2 la) = 8.4e-5 m at the tip.
CELL_TOL = 0.5 / ANGLE_SCALE * (PARAMS.lp + 2 * PARAMS.la) * 1.01


@pytest.fixture(scope="module")
def browser_context(tmp_path_factory):
    sync_api = pytest.importorskip(
        "playwright.sync_api", reason="Playwright is not installed (pip install '.[browser]')"
    )
    if shutil.which(CHROMIUM) is None:
        pytest.skip(
            f"no Chromium at {CHROMIUM} (apt-get install chromium, or set ACROBOT_CHROMIUM)"
        )
    pw = sync_api.sync_playwright().start()
    try:
        ctx = pw.chromium.launch_persistent_context(
            str(tmp_path_factory.mktemp("chromium-profile")), executable_path=CHROMIUM,
            headless=True, args=ARGS, viewport={"width": 1100, "height": 900}, offline=True,
        )  # fmt: skip
    except Exception as e:  # the browser exists but cannot start here (sandbox, libraries)
        pw.stop()
        pytest.skip(f"Chromium at {CHROMIUM} cannot be launched: {str(e).splitlines()[0]}")
    yield ctx
    ctx.close()
    pw.stop()


@pytest.fixture(scope="module")
def shots(tmp_path_factory) -> Path:
    d = tmp_path_factory.mktemp("html-screenshots")
    print(f"screenshots in {d}")
    return d


def open_page(ctx, path: Path):
    """A new tab on ``path``, collecting console messages and page errors."""
    page = ctx.new_page()
    messages: list[str] = []
    page.on("console", lambda m: messages.append(f"{m.type}: {m.text}") if m.type in
            ("error", "warning") else None)  # fmt: skip
    page.on("pageerror", lambda e: messages.append(f"pageerror: {e}"))
    page.goto(path.resolve().as_uri())
    page.wait_for_function("window.acrobotView !== undefined")
    return page, messages


def scrub_to(page, frame: int) -> dict:
    page.evaluate(
        "(i) => { const s = document.getElementById('scrubber'); s.value = String(i);"
        " s.dispatchEvent(new Event('input')); }",
        frame,
    )
    return page.evaluate("acrobotView.state()")


def wait_frames_advance(page) -> tuple[int, int]:
    first = page.evaluate("acrobotView.state().frame")
    # a guard on a page that stopped playing, not a speed bound (a loaded machine draws slowly)
    page.wait_for_function(f"acrobotView.state().frame > {first} + 2", timeout=120_000)
    return first, page.evaluate("acrobotView.state().frame")


def test_run_page_plays_scrubs_and_draws_the_right_state(browser_context, tmp_path, shots):
    ctrl = ComSip(PARAMS, gains=PAPER_GAINS, variant="literal")
    traj = simulate(PARAMS, ctrl, np.radians([10.0, -35.0, 0.0, 0.0]), 4.0, push=(5, 0, 1, 2))
    path = tmp_path / "run.html"
    path.write_text(run_page(traj, title="Fig. 3 case"), encoding="utf-8")
    page, messages = open_page(browser_context, path)

    page.click("#play")
    first, later = wait_frames_advance(page)
    assert later > first
    drawn_before = page.evaluate("acrobotView.state().drawn.tip")
    page.click("#play")  # pause
    assert not page.evaluate("acrobotView.state().playing")

    n = len(page.evaluate("acrobotView.data.t"))
    for frame in (0, n // 3, n - 1):
        st = scrub_to(page, frame)
        assert st["frame"] == frame and not st["playing"]
        i = st["index"]  # the trajectory sample shown
        assert st["t"] == pytest.approx(traj.t[i], abs=1e-6)
        pts = tip_position(PARAMS, traj.x[i, :2])
        np.testing.assert_allclose(st["drawn"]["elbow"], pts[0], atol=RUN_TOL)
        np.testing.assert_allclose(st["drawn"]["tip"], pts[1], atol=RUN_TOL)
        ths, rs = traj.theta_s[i], traj.r_s[i]  # the CoM at the end of the pendulum, eq. (10)
        np.testing.assert_allclose(st["drawn"]["com"], [-rs * np.sin(ths), rs * np.cos(ths)],
                                   atol=RUN_TOL)  # fmt: skip
        # every plot's cursor stands at the same time
        assert max(st["cursorX"]) - min(st["cursorX"]) < 1e-9
    assert drawn_before != st["drawn"]["tip"]
    # round ticks on every plot (the zero line of θs and τa labelled, not a "0.300" beside it)
    for k in (0, 2):
        ticks = page.evaluate(f"acrobotView.plots[{k}].yTicks")
        assert 0 in ticks and len(ticks) >= 3
        step = ticks[1] - ticks[0]
        assert all(abs(v / step - round(v / step)) < 1e-6 for v in ticks)
    page.screenshot(path=str(shots / "run.png"), full_page=True)
    assert (shots / "run.png").stat().st_size > 10_000
    assert messages == []
    page.close()


def test_basin_page_hover_and_click_play_that_cell(browser_context, tmp_path, shots):
    ctrl = ComSip(PARAMS, gains=PAPER_GAINS, variant="literal")
    ds = basin_map(PARAMS, ctrl, thp_deg=(-40.0, 40.0, 5), tha_deg=(-40.0, 20.0, 4), t_final=4.0)
    reps = basin_replays(ds, ctrl, frame_dt=0.05)
    path = tmp_path / "map.html"
    path.write_text(basin_page(ds, reps), encoding="utf-8")
    page, messages = open_page(browser_context, path)

    row = 2 * 4 + 1  # θp = 0°, θa = -20°
    c = page.evaluate(f"acrobotView.cellCentre(0, {row})")
    page.mouse.move(c["x"], c["y"])
    tip_text = page.inner_text("#tooltip")
    assert "θp0 = 0.0°, θa0 = -20.0°" in tip_text
    assert "θ̇p0 = 0.0°/s, θ̇a0 = 0.0°/s" in tip_text and "rad/s" not in tip_text  # as typed
    gap = page.evaluate(
        "document.getElementById('scene').getBoundingClientRect().left - "
        "document.getElementById('map-0').getBoundingClientRect().right"
    )
    assert 0 < gap < 80  # the scene beside the map, no empty gap
    settle = float(ds["settle_time"].values[0, 2, 1])
    if ds["converged"].values[0, 2, 1]:
        assert f"settled at t = {settle:.2f} s" in tip_text
    page.mouse.click(c["x"], c["y"])
    st = page.evaluate("acrobotView.state()")
    assert st["panel"] == 0 and st["row"] == row
    first, later = wait_frames_advance(page)
    assert later > first

    m = reps[0].t.size
    for frame in (0, m // 2, m - 1):
        st = scrub_to(page, frame)
        pts = tip_position(PARAMS, reps[0].angles[row, frame])
        np.testing.assert_allclose(st["drawn"]["elbow"], pts[0], atol=CELL_TOL)
        np.testing.assert_allclose(st["drawn"]["tip"], pts[1], atol=CELL_TOL)
    # another cell plays another run
    c2 = page.evaluate("acrobotView.cellCentre(0, 0)")
    page.mouse.click(c2["x"], c2["y"])
    st = scrub_to(page, m - 1)
    assert st["row"] == 0
    np.testing.assert_allclose(st["drawn"]["tip"], tip_position(PARAMS, reps[0].angles[0, -1])[1],
                               atol=CELL_TOL)  # fmt: skip
    page.screenshot(path=str(shots / "basin.png"), full_page=True)
    assert messages == []
    page.close()


def test_compare_page_click_plays_that_controllers_run(browser_context, tmp_path, shots):
    ctrls = {"comsip": ComSip(PARAMS, gains=PAPER_GAINS, variant="literal"), "lqr": LQR(PARAMS)}
    res = compare_grid(
        PARAMS, ctrls, thp_deg=(-20.0, 20.0, 3), tha_deg=(-20.0, 20.0, 3), t_final=3.0
    )
    reps = compare_replays(res, ctrls, max_cells=4)  # a subset: every 2nd point of each axis
    path = tmp_path / "compare.html"
    path.write_text(compare_page(res, reps), encoding="utf-8")
    page, messages = open_page(browser_context, path)

    assert list(reps["lqr"].rows) == [0, 2, 6, 8]
    c = page.evaluate("acrobotView.cellCentre(1, 1)")  # not embedded: says so, plays nothing
    page.mouse.click(c["x"], c["y"])
    st = page.evaluate("acrobotView.state()")
    assert st["panel"] is None and "(run not embedded)" in st["info"]
    c = page.evaluate("acrobotView.cellCentre(1, 8)")
    page.mouse.click(c["x"], c["y"])
    st = page.evaluate("acrobotView.state()")
    assert st["panel"] == 1 and st["row"] == 8 and st["playing"]
    j = list(reps["lqr"].rows).index(8)
    q = reps["lqr"].angles[j]
    for frame in (0, 5, q.shape[0] - 1):
        st = scrub_to(page, frame)
        if np.isfinite(q[frame]).all():
            want = tip_position(PARAMS, q[frame])[1]
            np.testing.assert_allclose(st["drawn"]["tip"], want, atol=CELL_TOL)
        else:  # after a divergence: no Acrobot drawn
            assert st["drawn"]["tip"] is None
    page.screenshot(path=str(shots / "compare.png"), full_page=True)
    assert messages == []
    page.close()
