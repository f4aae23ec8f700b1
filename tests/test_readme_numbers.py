"""The README's result numbers are those of the committed reports (issue 19, item 5).

The README keeps the headline results; the other measured results moved to the site's page
``docs/results.md`` (issue 21), and are checked the same way: "the README" below is both
files, and every claim's pattern must occur exactly once in them (no second, unchecked copy).
Each test reads a claim of README.md (a sentence or table, by a pattern) and the report it
comes from (``docs/reproduction/**``: the full reproduction, the upright section, the
planning measurements), and checks that the numbers agree, so a regenerated report that
changes a number fails here until the README says the same. Whitespace and the minus sign
(− or -) are normalised; a README number rounded from the report's is compared rounded.

The "Side by side" table is a command's output, not a report's: its test re-runs the
commands the README names (about 14 M trajectory-steps, seconds) and compares.

Not covered (no committed output holds them): the speed paragraph and the tune throughput
(``bench/``), the robustness scores (a command of minutes), the physics checks (tests).
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import pytest

from acrobot.cli import main

ROOT = Path(__file__).resolve().parents[1]
REPORTS = ROOT / "docs" / "reproduction"
FULL = REPORTS / "reproduction.md"
UPRIGHT = FULL  # the upright section is a section of the full report
PLANNING = REPORTS / "planning" / "README.md"
#: The site's page of the measured results besides the headline (moved from the README).
RESULTS = ROOT / "docs" / "results.md"

NUM = r"-?\d+(?:\.\d+)?(?:e[+-]?\d+)?"

pytestmark = pytest.mark.skipif(
    not all(p.is_file() for p in (ROOT / "README.md", RESULTS, FULL, UPRIGHT, PLANNING)),
    reason="needs the repository's README and committed reports",
)


def _norm(text: str) -> str:
    return " ".join(text.replace("−", "-").replace("\u2009", " ").split())


def _readme() -> str:
    """README.md and docs/results.md normalised (:func:`_norm`), without their bold marks."""
    texts = (p.read_text(encoding="utf-8") for p in (ROOT / "README.md", RESULTS))
    return _norm("\n".join(texts).replace("**", ""))


def _find(text: str, pattern: str, what: str) -> re.Match:
    m = re.search(pattern, text)
    assert m is not None, f"{what} no longer says {pattern!r}: update this test with it"
    if what == "README":  # one copy of each claim: a second one would go unchecked
        n = len(re.findall(pattern, text))
        assert n == 1, f"README and docs/results.md say {pattern!r} {n} times"
    return m


def _table(path: Path, after: str) -> list[dict[str, str]]:
    """The first Markdown table after the first line containing ``after``: its rows as
    ``{header: cell}`` (cells stripped, ``**`` removed)."""
    lines = path.read_text(encoding="utf-8").splitlines()
    start = next((i for i, ln in enumerate(lines) if after in ln), None)
    assert start is not None, f"{path.name}: no line with {after!r}"
    rows = []
    for ln in lines[start:]:
        ln = ln.strip()
        if ln.startswith("|"):
            rows.append(_cells(ln))
        elif rows:
            break
    header, body = rows[0], rows[2:]
    return [dict(zip(header, r, strict=True)) for r in body]


def _cells(line: str) -> list[str]:
    parts = re.split(r"(?<!\\)\|", line.strip().strip("|"))
    return [_norm(c.replace("**", "")) for c in parts]


def _num(cell: str) -> float:
    return float(_find(cell, NUM, "a table cell").group())


def _same(readme: str, report: float) -> bool:
    """A README number equals the report's, to the README's digits."""
    digits = len(readme.split(".")[1]) if "." in readme else 0
    return round(report, digits) == float(readme)


# ------------------------------------------------------------------ upright (issue 16 report)
def _best_design() -> dict[str, dict[str, str]]:
    return {r["set"]: r for r in _table(UPRIGHT, "**The best design**")}


def test_the_headline_at_150_n_m_is_the_reports_moonshot_line():
    rep = _norm(UPRIGHT.read_text(encoding="utf-8"))
    best = _find(rep, rf"best ({NUM}) % \((\w+)[;)]", UPRIGHT.name)
    readme = _readme()
    intro = _find(readme, rf"at 150 N m the best is ({NUM}) %", "README")
    bullet = _find(readme, rf"the best is (\w+) with ({NUM}) %", "README")
    assert intro.group(1) == bullet.group(2) == best.group(1)
    assert bullet.group(1) == best.group(2)


def test_the_best_designs_table_is_the_reports():
    best = _best_design()
    readme = _readme()
    torus = _find(readme, rf"\| torus 73² at rest \| ({NUM}) % \((\d+)/(\d+)\) \| "
                          rf"({NUM}) / ({NUM}) \|", "README")  # fmt: skip
    row = best["torus 73² at rest"]
    assert _same(torus.group(1), _num(row["converged"]))
    assert int(torus.group(3)) == int(row["states"])
    assert int(torus.group(2)) == round(_num(row["converged"]) / 100 * int(row["states"]))
    assert (torus.group(4), torus.group(5)) == (row["settle median [s]"], row["settle p90 [s]"])
    slices = [r for k, r in best.items() if k.startswith("slice 73²")]
    assert len(slices) == 4
    s = _find(readme, rf"\| ({NUM}) % each \| ({NUM})–({NUM}) / ({NUM})–({NUM}) \|",
              "README")  # fmt: skip
    assert all(_same(s.group(1), _num(r["converged"])) for r in slices)
    med = sorted(_num(r["settle median [s]"]) for r in slices)
    p90 = sorted(_num(r["settle p90 [s]"]) for r in slices)
    assert [float(s.group(i)) for i in (2, 3, 4, 5)] == [med[0], med[-1], p90[0], p90[-1]]
    rnd = next(r for k, r in best.items() if k.startswith("random 4-D"))
    m = _find(readme, rf"2000 random 4-D states, \\\|θ̇\\\| ≤ 3 rad/s \| ({NUM}) % \| "
                      rf"({NUM}) / ({NUM}) \|", "README")  # fmt: skip
    assert _same(m.group(1), _num(rnd["converged"])) and rnd["states"] == "2000"
    assert (m.group(2), m.group(3)) == (rnd["settle median [s]"], rnd["settle p90 [s]"])


def _limits_table() -> tuple[list[float], dict[str, list[float]]]:
    """The report's Pareto table: its limits, and each family's fractions by its first word
    (``mpc (planning)`` is ``mpc``), NaN where it has no design at a limit ("—")."""
    rows = _table(UPRIGHT, "Converged fraction against the torque limit")
    limits = [_num(h) for h in rows[0] if h != "family"]
    return limits, {r["family"].split()[0]: [math.nan if v == "—" else _num(v)
                                             for k, v in r.items() if k != "family"]
                    for r in rows}  # fmt: skip


def test_the_per_limit_table_is_the_reports():
    limits, report = _limits_table()
    lines = (ROOT / "README.md").read_text(encoding="utf-8").splitlines()
    i = next(i for i, ln in enumerate(lines) if ln.strip().startswith("| family | 1000 |"))
    header = _cells(lines[i])
    assert [_num(h) for h in header[1:]] == limits
    seen = set()
    for ln in lines[i + 2 :]:
        if not ln.strip().startswith("|"):
            break
        cells = _cells(ln)
        family = cells[0].split()[0]
        assert family in report, f"README's family {family} is not in the report"
        got = [c.rstrip(" %") for c in cells[1:]]
        assert all(math.isnan(v) if g == "—" else _same(g, v)
                   for g, v in zip(got, report[family], strict=True)), (family, got)  # fmt: skip
        seen.add(family)
    assert seen == set(report)


def test_the_per_limit_sentences_are_the_reports():
    limits, report = _limits_table()
    readme = _readme()
    ctl = dict(zip(limits, report["comsip_then_lqr"], strict=True))
    m = _find(readme, rf"keep ({NUM})–100 % of the torus down to (\d+) N m", "README")
    floor, down = float(m.group(1)), float(m.group(2))
    kept = [v for lim, v in ctl.items() if lim >= down]
    assert _same(m.group(1), min(kept)) and max(kept) == 100.0
    assert max(lim for lim, v in ctl.items() if v < floor) < down
    m = _find(readme, rf"spong reaches ({NUM}) %, energy_lqr ({NUM}) %", "README")
    col = limits.index(150.0)
    assert _same(m.group(1), report["spong"][col])
    assert _same(m.group(2), report["energy_lqr"][col])
    designs = _table(UPRIGHT, "| family | \\|τa\\| ≤ [N m] | parameters |")
    d150 = next(r for r in designs if r["family"] == "comsip_then_lqr" and r[_LIM] == "150")
    m = _find(readme, rf"against the committed design's ({NUM}) %", "README")
    assert _same(m.group(1), _num(d150["on its design set"]))
    full = _table(UPRIGHT, "Every design on the full sets at its own torque limit")
    r200 = next(r for r in full if r["family"] == "comsip_then_lqr" and r[_LIM] == "200")
    m = _find(readme, rf"At 200 N m the comsip_then_lqr design also keeps ({NUM})–({NUM}) % of "
                      rf"the slices and ({NUM}) % of the random states", "README")  # fmt: skip
    sl = [_num(v) for k, v in r200.items() if k.startswith("73², (")]
    assert len(sl) == 4 and _same(m.group(1), min(sl)) and _same(m.group(2), max(sl))
    assert _same(m.group(3), _num(next(v for k, v in r200.items() if k.startswith("random"))))
    rob = _find(readme, rf"The robustness score .*? is ({NUM})–({NUM}) for every design", "README")
    scores = [_num(r["robustness"]) for r in full]
    assert _same(rob.group(1), min(scores)) and _same(rob.group(2), max(scores))


_LIM = "\\|τa\\| ≤ [N m]"


def test_catch_chatter_and_mujoco_are_the_reports():
    rep = _norm(UPRIGHT.read_text(encoding="utf-8"))
    readme = _readme()
    rho = _find(readme, rf"verified region is ρ ≈ ({NUM})", "README").group(1)
    values = [float(v) for v in re.findall(rf"ρ = ({NUM}) at", rep)]
    assert values and all(_same(rho, v) for v in values)
    ch = _find(readme, r"the mode changes a median (\d+) times, p90 (\d+), max (\d+)", "README")
    assert ch.groups() == _find(rep, r"median (\d+), p90 (\d+), max (\d+)", UPRIGHT.name).groups()
    mj = _find(rep, rf"MuJoCo replay of (\d+) random states of the map: outcomes agree for "
                    rf"({NUM}) %", UPRIGHT.name)  # fmt: skip
    for pattern in (r"(\d+) random map states replayed under MuJoCo agree in outcome (\d+) %",
                    r"(\d+) states of the torus replayed under MuJoCo agree (\d+) %"):  # fmt: skip
        m = _find(readme, pattern, "README")
        assert m.group(1) == mj.group(1) and _same(m.group(2), float(mj.group(2)))


# ----------------------------------------------------------------- the full reproduction
def test_the_basin_at_rest_is_the_reports():
    rows = _table(FULL, "| variant | gains | map flag: joint 2° over [T−2, T] | joint 2° |")
    printed = {r["variant"]: r for r in rows if r["gains"].startswith("printed")}
    readme = _readme()
    joint = _find(readme, rf"\(\|θ\| < 2°, \|θ̇\| < 0.05 rad/s\) ({NUM}) % for both",
                  "README").group(1)  # fmt: skip
    assert all(_same(joint, _num(printed[v]["joint 2°"])) for v in ("literal", "consistent"))
    com = _find(readme, rf"({NUM}) % \(literal\) and ({NUM}) % \(consistent\); the CoM angle "
                        rf"alone within 2°: ({NUM}) % and ({NUM}) %", "README")  # fmt: skip
    assert _same(com.group(1), _num(printed["literal"]["CoM 2°/2 cm"]))
    assert _same(com.group(2), _num(printed["consistent"]["CoM 2°/2 cm"]))
    assert _same(com.group(3), _num(printed["literal"]["θs 2°"]))
    assert _same(com.group(4), _num(printed["consistent"]["θs 2°"]))
    heli = _find(readme, rf"({NUM}) % of the starts \"helicopter\"", "README").group(1)
    assert _same(heli, _num(printed["literal"]["helicopter (whole run)"]))
    remark = _table(FULL, "| variant | gains | helicopter, abs(θp) ≤ 60° |")
    lit = next(r for r in remark if r["variant"] == "literal" and r["gains"] == "printed")
    least = _find(readme, rf"from as little as θp = ({NUM})°", "README").group(1)
    assert _same(least, _num(lit["smallest abs(θp) with helicopter"]))


def test_linearisation_fig3_and_kapitza_are_the_reports():
    rep = _norm(FULL.read_text(encoding="utf-8"))
    readme = _readme()
    eig = _find(rep, r"eigenvalues of the closed-loop Jacobian at x = 0 \| ([^|]+) \|", FULL.name)
    ours = _find(readme, r"linearisation has eigenvalues ([-\d., ]+?):", "README").group(1)
    pairs = zip(ours.split(", "), eig.group(1).split(", "), strict=True)
    assert all(_same(a, float(b)) for a, b in pairs)
    fig3 = next(r for r in _table(FULL, "| run | joint 2° (settles) |") if r["run"] == "literal")
    m = _find(readme, r"θs stays within (\[[^]]+\]) of upright but rs keeps oscillating "
                      r"within (\[[^]]+\]) m .*? the elbow keeps moving over (\[[^]]+\])",
              "README")  # fmt: skip
    assert m.group(1) == fig3["θs, last 5 s"]
    assert m.group(2) == fig3["rs [m], last 5 s"]
    assert m.group(3) == fig3["θa, last 5 s"]
    spin = _find(readme, rf"a ({NUM}) Hz elbow spin", "README").group(1)
    assert f"θa at {spin} Hz" in rep
    kap = next(r for r in _table(FULL, "| variant | fast ω | tangential U_eff min |")
               if r["variant"] == "literal")  # fmt: skip
    m = _find(readme, rf"has its minimum at ({NUM})°, the edge of its range", "README")
    assert kap["tangential U_eff min"] == f"{m.group(1)}° (edge of range)"
    m = _find(readme, rf"simulated slow θs ({NUM})°", "README")
    assert kap["simulated slow θs"] == f"{m.group(1)}°"
    pred = _table(FULL, "| variant | actual | TP | FP | FN | TN |")
    slow = next(r for r in pred if r["variant"] == "literal" and r["actual"].startswith("slow"))
    m = _find(readme, r"misses every one of the (\d+) runs \(literal\)", "README")
    assert slow["TP"] == "0" and slow["FN"] == m.group(1)


def test_the_kapitza_pendulum_is_the_reports():
    rep = _norm(FULL.read_text(encoding="utf-8"))
    readme = _readme()
    m = _find(readme, rf"Floquet and simulation thresholds agree within ({NUM}) % for a/l ∈ "
                      rf"\[({NUM}), ({NUM})\]", "README")  # fmt: skip
    sim = _find(rep, rf"Simulation against Floquet: at most ({NUM}) %", FULL.name).group(1)
    assert m.group(1) == sim
    rows = {_num(r["a/l"]): r for r in _table(FULL, "| a/l | textbook [rad/s] | Floquet")}
    assert (float(m.group(2)), float(m.group(3))) == (min(rows), max(rows))
    text = _find(readme, r"low by the Mathieu correction \(([^)]+)\)", "README").group(1)
    pairs = re.findall(rf"({NUM}) % at (?:a/l = )?({NUM})", text)
    assert len(pairs) == 3
    for err, ratio in pairs:
        assert _same(err, _num(rows[float(ratio)]["textbook vs Floquet"])), (err, ratio)


# ---------------------------------------------------------------------- planning (mpc)
def test_the_planning_numbers_are_the_reports():
    rows = _table(PLANNING, "| limit [N m] | set | converged | converged, no helicopter |")
    at = {(r["limit [N m]"], r["set"].split(",")[0]): r for r in rows}
    big = _table(PLANNING, "## The issue's sets through the engine")
    sets = {(r["limit [N m]"], r["set"].split(",")[0].split(" (")[0]): r for r in big}
    torus, rand = sets[("150", "torus 73² at rest")], sets[("150", "2000 random 4-D states")]
    readme = _readme()
    conv = lambda r: _num(r["converged"])  # noqa: E731
    intro = _find(readme, rf"brings the Acrobot to upright from ({NUM}) % of the 73² torus "
                          rf"at rest and ({NUM}) % of the 2000 random 4-D states",
                  "README")  # fmt: skip
    assert _same(intro.group(1), conv(torus)) and _same(intro.group(2), conv(rand))
    m = _find(readme, rf"at 150 N m the 73² torus at rest converges from ({NUM}) % "
                      rf"\((\d+)/(\d+)\) and 2000 random 4-D states from ({NUM}) % "
                      rf"\((\d+)/(\d+)\), the issue's targets \(≥ 99 % and ≥ 97 %\); 200 of "
                      rf"the random states replayed under MuJoCo agree ({NUM}) %. ({NUM}) % of "
                      rf"the torus converges without a helicopter phase \(median elbow range "
                      rf"(\d+)°; ({NUM}) % without the bound on the 12² torus\), short of the "
                      rf"≥ 95 % target. The 73² torus converges from ({NUM}) % at 100 N m and "
                      rf"({NUM}) % at 60 N m \(1.5 times the largest elbow gravity torque: the "
                      rf"issue's moonshot\), ({NUM}) % of it without a helicopter phase at 60 N m",
              "README")  # fmt: skip
    assert _same(m.group(1), conv(torus)) and f"({m.group(2)}/{m.group(3)})" in torus["converged"]
    assert _same(m.group(4), conv(rand)) and f"({m.group(5)}/{m.group(6)})" in rand["converged"]
    assert conv(torus) >= 99.0 and conv(rand) >= 97.0  # what "the targets" says
    agree = _find(rand["MuJoCo agreement"], rf"({NUM}) % \(200/200\)", "the planning report")
    assert _same(m.group(7), float(agree.group(1)))
    assert _same(m.group(8), _num(torus["converged, no helicopter"]))
    assert m.group(9) == torus["elbow range median / p90 [°]"].split(" / ")[0]
    rep = _norm(PLANNING.read_text(encoding="utf-8"))
    assert f"only {m.group(10)} % without a helicopter phase" in rep
    t100, t60 = sets[("100", "torus 73² at rest")], sets[("60", "torus 73² at rest")]
    assert _same(m.group(11), conv(t100)) and _same(m.group(12), conv(t60))
    assert conv(t60) >= 99.0  # what "the moonshot" says
    assert _same(m.group(13), _num(t60["converged, no helicopter"]))
    r100 = sets[("100", "2000 random 4-D states")]
    r60 = sets[("60", "2000 random 4-D states")]
    rr = _find(readme, rf"the random states from ({NUM}) % and ({NUM}) %\. The four velocity "
                       rf"slices at 150 N m, on 37² tori \(not yet the 73² ones\), converge from "
                       rf"({NUM}) % each", "README")  # fmt: skip
    assert _same(rr.group(1), conv(r100)) and _same(rr.group(2), conv(r60))
    slices = [r for r in big if r["limit [N m]"] == "150" and r["set"].startswith("slice 37²")]
    assert len(slices) == 4 and all(_same(rr.group(3), conv(r)) for r in slices)
    low = _find(readme, rf"from ({NUM}) % of the torus at 60 N m", "README")
    assert _same(low.group(1), conv(t60))
    t20 = {r["set"]: r for r in _table(PLANNING, "The 20 N m design on the issue's 73² torus")}
    t20 = t20["torus 73² at rest"]
    every = _find(readme, r"from every state of the 73² torus at 20 N m \((\d+)/(\d+)",
                  "README")  # fmt: skip
    assert conv(t20) == 100.0 and f"({every.group(1)}/{every.group(2)})" in t20["converged"]
    assert every.group(1) == every.group(2)
    m20 = _find(readme, rf"73² torus converges from ({NUM}) % \((\d+)/(\d+)\) at 20 N m, "
                        rf"({NUM}) % of it without a helicopter phase \(settle p90 ({NUM}) s\)",
                "README")  # fmt: skip
    assert _same(m20.group(1), conv(t20)) and _same(
        m20.group(4), _num(t20["converged, no helicopter"])
    )
    assert m20.group(5) == t20["settle median / p90 [s]"].split(" / ")[1]
    assert at  # the 12² rows stay in the report


# ------------------------------------------------------------ side by side (a command's output)
def test_the_global_policy_numbers_are_the_reports():
    """The README's global-policy sentence (100 episodes) is section 17's table."""
    rows = _table(FULL, "**Global-policy test**")
    by = {r["Controller"]: r for r in rows}
    readme = _readme()
    m = _find(readme, rf"global_mpc_tuned.json` \(the `mpc` family, receding-horizon iLQR, "
                      rf"its values searched on the test: .*?\) ({NUM}) ± ({NUM}) \(min ({NUM}), "
                      rf"max ({NUM})\), the hand-set `global_mpc.json` ({NUM}) ± ({NUM}) \(min "
                      rf"({NUM}), max ({NUM})\), tuned `spong` ({NUM}) ± ({NUM}) \(min ({NUM}), "
                      rf"max ({NUM})\), Drake's Spong ({NUM}) ± ({NUM}),", "README")  # fmt: skip
    cols = ("RealAI Score", "Score std", "Score min", "Score max")
    for k, name in ((1, "design global_mpc_tuned"), (5, "design global_mpc"), (9, "spong")):
        assert by[name]["Episodes"] == "100"
        for j, col in enumerate(cols):
            assert _same(m.group(k + j), _num(by[name][col])), (name, col)
    best = max(_num(r["RealAI Score"]) for r in rows if r["Source"] == "published")
    tuned = by["design global_mpc_tuned"]
    assert _num(tuned["RealAI Score"]) > best  # "above their best entry"
    lb = {r["Controller"]: r for r in _table(FULL, "**Simulation leaderboard v2**")}
    v2 = _find(readme, rf"from hanging \(their torque and smoothness costs count\) it scores "
                       rf"({NUM})", "README")  # fmt: skip
    assert _same(v2.group(1), _num(lb["design global_mpc_tuned"]["RealAI Score"]))
    # the checks beside the report's episodes are the design file's recorded scores
    import json

    rec = json.loads((ROOT / "designs" / "realaigym" / "global_mpc_tuned.json").read_text())
    other = _find(readme, rf"\(seed 2: ({NUM}) ± ({NUM})\) and on their protocol's own "
                          rf"episode \(`--legacy-seed --seed 777`: ({NUM}), (\d+) swing-ups",
                  "README")  # fmt: skip
    unseen = rec["scores"]["global_policy_unseen"]
    legacy = rec["scores"]["global_policy_legacy_777"]
    assert (unseen["seed"], unseen["episodes"]) == (2, 100)
    assert _same(other.group(1), unseen["mean"]) and _same(other.group(2), unseen["std"])
    assert _same(other.group(3), legacy["score"]) and int(other.group(4)) == legacy["swingups"]
    cost = _find(readme, rf"one core: ({NUM}) ms per 500 Hz control call at p99, but a median "
                         rf"({NUM}) ms for the cold start", "README")  # fmt: skip
    calls = {r["calls"].split(" (")[0]: r for r in _table(PLANNING, "| calls | count |")}
    assert _same(cost.group(1), _num(calls["every control call"]["p99 [ms]"]))
    assert _same(cost.group(2), _num(calls["cold start"]["median [ms]"]))
    drake = by["spong-drake"]
    assert _same(m.group(13), _num(drake["RealAI Score"]))
    assert _same(m.group(14), _num(drake["Score std"]))


def _compare(capsys, args: list[str]) -> dict[str, tuple[float, int, int]]:
    """``acrobot compare ARGS``: {controller: (converged %, diverged, helicopter)}."""
    assert main(args) == 0
    lines = capsys.readouterr().out.splitlines()
    i = next(i for i, ln in enumerate(lines) if ln.split()[:2] == ["controller", "converged"])
    out = {}
    for ln in lines[i + 2 :]:
        cols = ln.split()
        if not cols:
            break
        out[cols[0]] = (float(cols[1].rstrip("%")), int(cols[-2]), int(cols[-1]))
    return out


def test_the_side_by_side_table_is_what_compare_prints(capsys):
    readme = _readme()
    cmd = _find(readme, r"`acrobot compare (--preset paper [^`]+)`", "README").group(1).split()
    clip = _find(readme, r"is `--controllers spong (--param limit=\d+)`", "README").group(1)
    spong_plant = [a if a != "paper" else "spong" for a in cmd]
    only_spong = cmd[: cmd.index("--controllers")] + ["--controllers", "spong", *clip.split()]
    runs = {
        "paper": _compare(capsys, ["compare", *cmd]),
        "spong": _compare(capsys, ["compare", *spong_plant]),
    }
    clipped = {
        "paper": _compare(capsys, ["compare", *only_spong])["spong"],
        "spong": _compare(
            capsys, ["compare", *[a if a != "paper" else "spong" for a in only_spong]]
        )["spong"],
    }
    rows = _table(RESULTS, "| controller | paper plant: converged |")
    names = []
    for r in rows:
        label = r["controller"]
        name = label.split()[0].rstrip(",")
        if name == "spong" and "N m" in label:
            paper, spong = clipped["paper"], clipped["spong"]
        else:
            paper, spong = runs["paper"][name], runs["spong"][name]
            names.append(name)
        assert _same(r["paper plant: converged"].rstrip(" %"), paper[0]), label
        assert (int(r["diverged"]), int(r["helicopter"])) == paper[1:], label
        assert _same(r["Spong plant: converged"].rstrip(" %"), spong[0]), label
    assert sorted(names) == sorted(runs["paper"])  # every controller the command runs
