"""The documentation site (docs/, Sphinx) in a real browser, offline, from ``file://``.

The site is the one ``.ci/run`` builds before the tests (``docs/_build/html``), or the one
``ACROBOT_DOCS_HTML`` names; without either these tests skip, saying how to build it. The
build itself (about 1-2 minutes: autosummary over the package, the notebooks from their
cache) is checked by ``.ci/run`` with ``-W -n`` and, from scratch into a temporary directory,
by the slow test here. The browser is the system's Chromium driven by Playwright, as in
tests/test_html_browser.py (skipped, with the reason, where either is missing).
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

from tests.test_html_browser import ARGS, CHROMIUM

ROOT = Path(__file__).resolve().parents[1]
BUILT = ROOT / "docs" / "_build" / "html"
#: What the issue asks the API reference to hold: (page, anchor of the object).
API = [
    ("api/acrobot.simulate.html", "acrobot.simulate.simulate"),
    ("api/acrobot.design.html", "acrobot.design.load"),
    ("api/acrobot.controllers.com_sip.html", "acrobot.controllers.com_sip.ComSip"),
    ("api/acrobot.controllers.lqr.html", "acrobot.controllers.lqr.LQR"),
]


def build(out: Path) -> subprocess.CompletedProcess:
    pytest.importorskip("sphinx", reason="Sphinx is not installed (pip install '.[docs]')")
    cmd = [sys.executable, "-m", "sphinx", "-W", "--keep-going", "-n", "-q", "-b", "html",
           str(ROOT / "docs"), str(out)]  # fmt: skip
    return subprocess.run(cmd, capture_output=True, text=True, timeout=1200, cwd=ROOT)


@pytest.fixture(scope="session")
def site() -> Path:
    """The built site's directory."""
    where = Path(os.environ.get("ACROBOT_DOCS_HTML", BUILT))
    if not (where / "index.html").exists():
        pytest.skip(
            f"no built site in {where}: build it with `python -m sphinx -b html docs "
            "docs/_build/html` (.ci/run does), or run the slow test_the_site_builds_from_scratch"
        )
    return where


@pytest.fixture(scope="module")
def browser(tmp_path_factory):
    sync_api = pytest.importorskip(
        "playwright.sync_api", reason="Playwright is not installed (pip install '.[browser]')"
    )
    if not Path(CHROMIUM).exists():
        pytest.skip(f"no Chromium at {CHROMIUM} (apt-get install chromium)")
    pw = sync_api.sync_playwright().start()
    try:
        ctx = pw.chromium.launch_persistent_context(
            str(tmp_path_factory.mktemp("docs-profile")), executable_path=CHROMIUM,
            headless=True, args=ARGS, offline=True,
        )  # fmt: skip
    except Exception as e:
        pw.stop()
        pytest.skip(f"Chromium at {CHROMIUM} cannot be launched: {str(e).splitlines()[0]}")
    yield ctx
    ctx.close()
    pw.stop()


def visit(ctx, url: str, ready: str):
    """Open ``url``, wait for the selector ``ready``; the page and its console messages."""
    page = ctx.new_page()
    messages: list[str] = []
    page.on("console", lambda m: messages.append(f"{m.type}: {m.text}") if m.type in
            ("error", "warning") else None)  # fmt: skip
    page.on("pageerror", lambda e: messages.append(f"pageerror: {e}"))
    page.on("requestfailed", lambda r: messages.append(f"request failed: {r.url}"))
    page.goto(url)
    page.wait_for_selector(ready, timeout=120_000)  # a hang guard: a loaded machine is slow
    return page, messages


def check_site(site: Path, ctx) -> None:
    page, msgs = visit(ctx, (site / "index.html").as_uri(), "div.toctree-wrapper")
    links = page.eval_on_selector_all("div.toctree-wrapper a", "as => as.map(a => a.href)")
    for target in ("/api.html", "/cli.html", "/reading.html", "/formats.html"):
        assert any(u.endswith(target) for u in links), target
    assert msgs == [], msgs

    page_name, anchor = API[0]
    page, msgs = visit(ctx, (site / page_name).as_uri(), f"[id='{anchor}']")
    assert "Parameters" in page.inner_text("body")
    assert msgs == [], msgs

    page, msgs = visit(ctx, (site / "search.html").as_uri() + "?q=simulate_many",
                       "#search-results ul.search li")  # fmt: skip
    hits = page.eval_on_selector_all("#search-results ul.search li a", "as => as.length")
    assert hits >= 1
    assert msgs == [], msgs


def check_pages(site: Path) -> None:
    """The pages the issue names, read as HTML."""
    for name, anchor in API + controller_pages():
        assert f'id="{anchor}"' in (site / name).read_text(), (name, anchor)
    engine = (site / "api" / "acrobot.batch.engine.html").read_text()
    assert 'id="acrobot.batch.engine.simulate_many"' in engine
    cli = (site / "cli.html").read_text()
    basin = cli[cli.index('<section id="acrobot-basin"') : cli.index('<section id="acrobot-tune"')]
    for opt in basin_options():
        assert f"<kbd>{opt}" in basin, opt
    for nb in ("01_fig3_and_com_sip", "02_basin_map", "03_design_gains"):
        html = (site / "examples" / f"{nb}.html").read_text()
        imgs = re.findall(r'<img [^>]*src="([^"]+)"', html)
        assert imgs, f"{nb}: no figure"
        assert all((site / "examples" / src).exists() for src in imgs if "://" not in src)
    gallery = (site / "gallery.html").read_text()
    assert len(re.findall(r"<img ", gallery)) == len(list((ROOT / "docs" / "reproduction")
                                                         .rglob("*.png")))  # fmt: skip
    # what moved from the README (issue 21): its headline, included, with its figure; the
    # other results, the usage and the architecture pages
    headline = (site / "headline.html").read_text()
    assert "What brings the paper" in headline and "Simulation leaderboard v1" in headline
    assert all((site / src).exists() for src in re.findall(r'<img [^>]*src="([^"]+)"', headline))
    assert "Side by side" in (site / "results.html").read_text()
    assert "open_zarr" in (site / "usage.html").read_text()
    assert "Layers" in (site / "architecture.html").read_text()


#: Classes :mod:`acrobot.controllers` exports that are not controllers.
_NOT_CONTROLLERS = ("KernelSpec", "ControllerError", "Family", "Parameter")


def controller_pages() -> list[tuple[str, str]]:
    """(page, anchor) of every controller class :mod:`acrobot.controllers` exports (the
    issue: "every controller class"), each documented on its module's page."""
    import inspect

    import acrobot.controllers as c

    out = []
    for name in c.__all__:
        obj = getattr(c, name)
        if inspect.isclass(obj) and name not in _NOT_CONTROLLERS:
            out.append((f"api/{obj.__module__}.html", f"{obj.__module__}.{name}"))
    assert len(out) >= 9, out  # ComSip, LQR, MPC, Spong, PFL, the two switches, Saturated, ...
    return out


def basin_options() -> list[str]:
    """Every option string of ``acrobot basin``, from its parser."""
    import argparse

    from acrobot.cli import build_parser

    sub = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    opts = [o for a in sub.choices["basin"]._actions for o in a.option_strings
            if not isinstance(a, argparse._HelpAction)]  # fmt: skip
    assert "--store" in opts
    return opts


def test_the_site_renders_offline_without_console_errors(site, browser):
    check_site(site, browser)


def test_the_site_holds_the_api_cli_notebooks_and_gallery(site):
    check_pages(site)


@pytest.mark.slow
def test_the_site_builds_from_scratch(tmp_path, browser):
    out = build(tmp_path / "html")
    assert out.returncode == 0, out.stderr[-4000:]
    check_pages(tmp_path / "html")
    check_site(tmp_path / "html", browser)
