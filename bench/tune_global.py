"""A search of the ``mpc`` family's values for RealAIGym's global-policy test.

Usage::

    python bench/tune_global.py --study global_mpc.db [--trials 40] [--episodes 16]
                                [--search-seed 1000] [--validate 3] [--write-design FILE]

The objective of a trial is the mean score of ``--episodes`` episodes of the global-policy
test (their v3 settings, :func:`acrobot.analysis.realaigym.global_policy`) drawn with
``--search-seed`` (1000: not the report's seed 0), the same episodes for every trial, so
trials are compared on common random resets. The sampler is Optuna's TPE (seed 0), started
from the committed ``designs/realaigym/global_mpc.json`` as its first trial. The study lives
in an SQLite file (``--study``): an interrupted search resumes where it stopped, and
``--trials`` counts the study's complete trials.

After the search, the ``--validate`` best trials (and the committed design) are scored on
100 episodes of seed 0, the episodes of the reproduction report's section 17, which no trial
saw; ``--write-design`` writes the best of those as a design file, with the search and its
held-out score recorded in it. Progress goes to stderr; the table of the held-out scores to
stdout.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from acrobot.analysis.realaigym import global_policy
from acrobot.design import Design, load, save

COMMITTED = Path(__file__).resolve().parents[1] / "designs" / "realaigym" / "global_mpc.json"

#: The searched values: (low, high, log scale, integer).
SPACE: dict[str, tuple[float, float, bool, bool]] = {
    "horizon": (40, 150, False, True),
    "iterations": (1, 4, False, True),
    "guesses": (4, 16, False, True),
    "q_a": (0.1, 10.0, True, False),
    "q_dp": (0.005, 0.5, True, False),
    "q_da": (0.005, 0.5, True, False),
    "r": (0.01, 3.0, True, False),
    "knot": (0.2, 1.0, False, False),
    "amplitude": (0.2, 1.0, False, False),
    "recold_interval": (0.3, 2.0, False, False),
}


def _design(base: Design, values: dict[str, float]) -> Design:
    return dataclasses.replace(base, values={**base.values, **values})


def _score(d: Design, episodes: int, seed: int) -> tuple[float, float]:
    r = global_policy(d.params, d.controller, n_episodes=episodes, seed=seed)
    return r.mean, r.std / math.sqrt(episodes)


def main() -> None:
    import optuna

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--study", type=Path, required=True, help="SQLite file of the study")
    ap.add_argument("--trials", type=int, default=40, help="complete trials of the study")
    ap.add_argument("--episodes", type=int, default=16, help="episodes per trial")
    ap.add_argument("--search-seed", type=int, default=1000)
    ap.add_argument("--validate", type=int, default=3, help="best trials scored on seed 0")
    ap.add_argument("--held-out", type=int, default=100, help="episodes of seed 0 (100)")
    ap.add_argument("--write-design", type=Path, default=None)
    a = ap.parse_args()
    base = load(COMMITTED)
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    study = optuna.create_study(
        study_name="global_mpc", storage=f"sqlite:///{a.study}", load_if_exists=True,
        direction="maximize", sampler=optuna.samplers.TPESampler(seed=0),
    )  # fmt: skip
    if not study.trials:
        study.enqueue_trial({k: base.values[k] for k in SPACE})

    def objective(trial: Any) -> float:
        values = {}
        for k, (lo, hi, log, integer) in SPACE.items():
            values[k] = (float(trial.suggest_int(k, int(lo), int(hi))) if integer else
                         trial.suggest_float(k, lo, hi, log=log))  # fmt: skip
        t0 = time.time()
        mean, se = _score(_design(base, values), a.episodes, a.search_seed)
        trial.set_user_attr("se", se)
        print(f"trial {trial.number}: {mean:.4f} ± {se:.4f} ({time.time() - t0:.0f} s)",
              file=sys.stderr, flush=True)  # fmt: skip
        return mean

    done = sum(t.state == optuna.trial.TrialState.COMPLETE for t in study.trials)
    if done < a.trials:
        study.optimize(objective, n_trials=a.trials - done)
    complete = [t for t in study.trials if t.state == optuna.trial.TrialState.COMPLETE]
    start = {k: base.values[k] for k in SPACE}
    others = [t for t in complete if {k: float(v) for k, v in t.params.items()} != start]
    best = sorted(others, key=lambda t: -t.value)[: a.validate]  # the start is scored anyway
    rows = [("committed global_mpc.json", None, base)] + [
        (f"trial {t.number}", t, _design(base, {k: float(v) for k, v in t.params.items()}))
        for t in best
    ]
    print(f"{len(complete)} trials, {a.episodes} episodes each (seed {a.search_seed}); held "
          f"out: {a.held_out} episodes of seed 0\n")  # fmt: skip
    print("| design | search score | held-out mean ± s.e. | min | max |")
    print("|---|---|---|---|---|")
    scored = []
    for name, t, d in rows:
        r = global_policy(d.params, d.controller, n_episodes=a.held_out, seed=0)
        se = r.std / math.sqrt(a.held_out)
        scored.append((r.mean, se, r, name, t, d))
        search = f"{t.value:.4f}" if t is not None else "–"
        print(f"| {name} | {search} | {r.mean:.4f} ± {se:.4f} | {np.min(r.score):.3f} | "
              f"{np.max(r.score):.3f} |", flush=True)  # fmt: skip
    if a.write_design is not None:
        mean, se, r, name, t, d = max(scored, key=lambda s: s[0])
        search = (
            f"Optuna TPE (seed 0) over {', '.join(SPACE)}: {len(complete)} trials, each the "
            f"mean of {a.episodes} global-policy episodes of seed {a.search_seed}, started "
            f"from the hand-set design (python bench/tune_global.py); the {a.validate} best "
            f"and the hand-set design then scored on {a.held_out} episodes of seed 0; kept: {name}"
        )
        found = {**base.found_for, "search": search}
        scores = {"global_policy": {
            "episodes": a.held_out, "seed": 0, "mean": round(mean, 5), "std": round(r.std, 5),
            "min": round(float(np.min(r.score)), 5), "max": round(float(np.max(r.score)), 5),
            "command": f"acrobot realaigym global --design {a.write_design} "
                       f"--episodes {a.held_out} --seed 0",
        }}  # fmt: skip
        save(dataclasses.replace(d, found_for=found, scores=scores), a.write_design)
        print(f"\nwrote {a.write_design} ({name}: {mean:.4f} ± {se:.4f})")


if __name__ == "__main__":
    main()
