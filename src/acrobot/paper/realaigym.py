"""Section "RealAIGym": our controllers on the field's public acrobot benchmark, beside its
published rows.

Not a claim of the paper: a check of this package's controllers and engine on someone else's
plant and protocols (:mod:`acrobot.analysis.realaigym`). The section reruns the two simulation
leaderboards (one 10 s run per entry; the ``ilqr`` entry's plan only when
``cfg.realaigym_ilqr``) and the global-policy test on ``cfg.realaigym_episodes`` seeded
episodes, and reads the committed designs of ``designs/realaigym/*.json`` (found by searches
that are too long for the report) with the scores they were committed with; in the full run
those scores are recomputed on the same episodes, so the section shows they reproduce.
"""

from __future__ import annotations

from pathlib import Path

from ..analysis import realaigym as rg
from ..design import Design, load
from ..params import AcrobotParams
from . import markdown as md
from .config import ReproConfig
from .section import Section, SectionSpec

__all__ = ["DESIGN_DIR", "committed_designs", "section_realaigym", "SPEC"]

#: Where the committed RealAIGym designs are (the repository's ``designs/realaigym``).
DESIGN_DIR = Path(__file__).resolve().parents[3] / "designs" / "realaigym"
#: Our fixed entries of the leaderboards and of the global-policy test.
_LEADERBOARD = ("ilqr", "spong", "spong-drake")
_GLOBAL = ("spong", "spong-drake")


def committed_designs(directory: Path = DESIGN_DIR) -> dict[str, Design]:
    """The design files of ``directory`` by stem (none if it does not exist)."""
    if not directory.is_dir():
        return {}
    return {p.stem: load(p) for p in sorted(directory.glob("*.json"))}


def section_realaigym(cfg: ReproConfig, designs: dict[str, Design] | None = None) -> Section:
    """Leaderboards v1 and v2 and the global-policy test, ours beside theirs.

    ``designs``: committed global-policy designs (default :func:`committed_designs`), each
    with ``scores["global_policy"] = {"seed", "episodes", "mean", "std", ...}``; each also
    runs the leaderboard of the version whose plant it was designed on (from hanging).
    """
    from ..viz.realaigym import plot_timeseries

    designs = committed_designs() if designs is None else designs
    body = [
        "RealAIGym (dfki-ric-underactuated-lab/double_pendulum) is the field's public acrobot "
        "benchmark. Its plants are `AcrobotParams.realaigym('v1')` and `('v2')` (their "
        "identified parameters, motor inertia and friction zeroed as in their simulation "
        "scripts); their criteria and scores are recomputed from their own published "
        "trajectories in the tests (every printed digit). Below, our controllers run their "
        "protocols on this package's compiled engine; the published rows are their CSVs, cited.",
        "",
    ]
    data: dict = {"leaderboard": {}, "global": {}, "designs": {}}
    for v in ("v1", "v2"):
        params = AcrobotParams.realaigym(v)
        names = [n for n in _LEADERBOARD if cfg.realaigym_ilqr or n != "ilqr"]
        runs = {n: rg.leaderboard_run(params, rg.make_entry(n, params, v), v) for n in names}
        # the committed designs on the version whose plant they were designed on
        runs |= {f"design {k}": rg.leaderboard_run(params, d.controller, v)
                 for k, d in designs.items() if d.params == params}  # fmt: skip
        header, rows, source = rg.leaderboard_table(v, runs)
        data["leaderboard"][v] = {n: r.score for n, r in runs.items()}
        body += [
            f"**Simulation leaderboard {v}** (hanging start, 10 s, RK4 2 ms with the torque "
            f"held, |τa| ≤ 6 N m; their Real AI Score {v}, {rg.SCORES[v].formula} form; published: "
            f"`{source}`):",
            "",
            md.table(header, rows),
            "",
        ]
    p2 = AcrobotParams.realaigym("v2")
    n_ep, seed = cfg.realaigym_episodes, cfg.realaigym_seed
    ctrls = {n: rg.make_entry(n, p2, "v3") for n in _GLOBAL}
    ctrls |= {f"design {k}": d.controller for k, d in designs.items()}
    results = {n: rg.global_policy(p2, c, n_ep, seed) for n, c in ctrls.items()}
    header, rows, source = rg.global_table(p2, results)
    data["global"] = {n: {"mean": r.mean, "std": r.std} for n, r in results.items()}
    body += [
        f"**Global-policy test** (their ICRA 2025 protocol on the v2 plant: 60 s from hanging, "
        "15 resets at jittered times during which a PID with gravity compensation drives both "
        "joints for 0.2 s towards uniform random angles; score = uptime / 60 s). Ours: "
        f"{n_ep} episodes, seed {seed}; theirs: one episode each (`np.random.seed(777)`), "
        f"`{source}`:",
        "",
        md.table(header, rows),
        "",
    ]
    if designs:
        drows = []
        for k, d in designs.items():
            sc = dict(d.scores.get("global_policy", {}))
            d_seed = int(sc.get("seed", seed))
            # the table above ran it already when the committed seed is the run's
            res = (results[f"design {k}"] if d_seed == seed
                   else rg.global_policy(p2, d.controller, n_ep, d_seed))  # fmt: skip
            same = int(sc.get("episodes", -1)) == n_ep
            data["designs"][k] = {"committed": sc, "recomputed": res.mean, "same_episodes": same}
            drows.append([
                f"`designs/realaigym/{k}.json`", d.family,
                f"{md.g(sc.get('mean'), 3)} ± {md.g(sc.get('std'), 2)} "
                f"({sc.get('episodes')} episodes, seed {sc.get('seed')})",
                f"{md.g(res.mean, 3)} ± {md.g(res.std, 2)} ({n_ep} episodes)",
                md.yes(abs(res.mean - float(sc.get("mean", float("nan")))) < 5e-4) if same
                else "other episodes",
            ])  # fmt: skip
        body += [
            "Committed designs (found by searches too long for this report; what each was "
            "found for is in its file):",
            "",
            md.table(["design", "family", "committed score", "recomputed", "reproduces"], drows),
            "",
        ]
    best = max(results, key=lambda n: results[n].mean)
    res = results[best]
    fig = plot_timeseries(res.record, title=f"{best}: global policy, episode 0 "
                          f"(score {res.score[0]:.3f})")  # fmt: skip
    body.append(md.figure("realaigym_global.png", f"Global-policy test, episode 0 of {best} "
                          "(their layout: q1 = θp + π, 0 hanging)."))  # fmt: skip
    return Section("realaigym", "RealAIGym", "\n".join(body), {"realaigym_global.png": fig}, data)


SPEC = SectionSpec("realaigym", lambda ctx: section_realaigym(ctx.cfg))
