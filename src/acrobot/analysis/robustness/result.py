"""The outcome of :func:`~acrobot.analysis.robustness.robustness_benchmark`: one entry per
run, aggregated into per-severity levels and per-category scores, and written as a table,
Markdown or CSV."""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ...params import AcrobotParams
from ...records import Record
from ...tables import markdown_table
from .config import CATEGORY_TITLES, RobustnessConfig


@dataclass(repr=False)
class RobustnessResult(Record):
    """Outcome of :func:`robustness_benchmark`.

    Attributes
    ----------
    names : list of str
        Controllers, in the order given.
    runs : dict of ndarray
        One entry per run (controller × case × start), arrays of equal length:
        ``controller``, ``category``, ``case`` (model sub-case, else the category), ``index``
        (severity index), ``level`` (configured severity), ``value`` and ``unit`` (the
        severity in physical units), ``start`` (index into ``starts``), ``held``,
        ``diverged``, ``converged`` (the criterion's box over the last ``hold`` s),
        ``max_dev_deg`` (largest wrapped ``max(|θp|, |θa|)``), ``max_abs_torque`` [N m],
        ``effort`` (``Σ u² dt`` [N² m² s]).
    starts : ndarray, shape (n_starts, 4)
    params : AcrobotParams
        The nominal plant (every controller's model).
    config : RobustnessConfig
    seed : int
    labels : dict
        Controller descriptions.
    info : dict
        ``elapsed`` [s], ``gravity_torque_scale`` [N m], ``skipped`` model cases,
        ``precision`` (the kernel: ``"exact"`` or ``"fast"``).
    """

    names: list[str]
    runs: dict[str, np.ndarray]
    starts: np.ndarray
    params: AcrobotParams
    config: RobustnessConfig
    seed: int
    labels: dict[str, str] = field(default_factory=dict)
    info: dict[str, Any] = field(default_factory=dict)

    # --------------------------------------------------------------- aggregation
    def levels(self) -> list[dict[str, Any]]:
        """Per (category, case, severity, controller): ``held`` (fraction), ``converged``
        (fraction), ``max_dev_deg`` (mean over the starts), ``max_abs_torque`` (median),
        ``runs``; in the order of the runs."""
        r = self.runs
        keys = list(zip(r["category"], r["case"], r["index"], r["controller"], strict=True))
        order: dict[tuple, list[int]] = {}
        for i, k in enumerate(keys):
            order.setdefault(k, []).append(i)
        out = []
        for (cat, case, idx, name), rows in order.items():
            ii = np.asarray(rows)
            out.append({
                "category": cat, "case": case, "index": int(idx), "controller": name,
                "level": float(r["level"][ii[0]]), "value": float(r["value"][ii[0]]),
                "unit": str(r["unit"][ii[0]]), "runs": int(ii.size),
                "held": float(np.mean(r["held"][ii])),
                "converged": float(np.mean(r["converged"][ii])),
                "max_dev_deg": float(np.mean(r["max_dev_deg"][ii])),
                "max_abs_torque": float(np.median(r["max_abs_torque"][ii])),
            })  # fmt: skip
        return out

    def scores(self) -> dict[str, dict[str, float]]:
        """``scores[controller][category]``: fraction held averaged over the category's
        severities; ``scores[controller]["mean"]``: the mean over the categories;
        ``scores[controller]["nominal"]``: the fraction held without any perturbation (a
        reference, not part of the mean)."""
        lv = self.levels()
        out: dict[str, dict[str, float]] = {}
        for name in self.names:
            row = {}
            for cat in ("nominal", *self.config.categories):
                vals = [d["held"] for d in lv if d["controller"] == name and d["category"] == cat]
                row[cat] = float(np.mean(vals)) if vals else math.nan
            row["mean"] = float(np.mean([row[c] for c in self.config.categories]))
            out[name] = row
        return out

    # --------------------------------------------------------------- formatting
    def _summary_lines(self) -> list[str]:
        sc = self.scores()
        held = [f"{n}: mean {sc[n]['mean']:.3f} (nominal {sc[n]['nominal']:.2f})"
                for n in self.names[:7]]  # fmt: skip
        return [self.describe(), *held]

    def describe(self) -> str:
        """One line: starts, run (and the kernel, if not the exact one), the held rule, the
        seed."""
        c = self.config
        kernel = ", fast SIMD kernel" if self.info.get("precision") == "fast" else ""
        return (
            f"{c.n_starts} starts within ±{c.start_deg:g}° of upright at rest, "
            f"t_final = {c.t_final:g} s, dt = {c.dt:g} s{kernel}, seed {self.seed}; held = not "
            f"diverged and |θp|, |θa| < {c.hold_deg:g}° (wrapped) throughout"
        )

    def _score_cells(self) -> tuple[list[str], list[list[str]]]:
        cats = ["nominal", *self.config.categories]
        head = ["controller", *(CATEGORY_TITLES[c] for c in cats), "mean"]
        sc = self.scores()
        body = [[n, *(f"{sc[n][c]:.3f}" for c in cats), f"{sc[n]['mean']:.3f}"]
                for n in self.names]  # fmt: skip
        return head, body

    def table(self) -> str:
        """Scores as an aligned plain-text table (fraction held; 1 = every run held)."""
        head, body = self._score_cells()
        widths = [max(len(r[j]) for r in [head, *body]) for j in range(len(head))]
        lines = ["  ".join(c.ljust(w) if j == 0 else c.rjust(w)
                           for j, (c, w) in enumerate(zip(r, widths, strict=True)))
                 for r in [head, *body]]  # fmt: skip
        return "\n".join([lines[0], "-" * len(lines[0]), *lines[1:]])

    def to_markdown(self) -> str:
        """Scores as Markdown, with the plant, the set-up and the rule stated."""
        head, body = self._score_cells()
        p = self.params
        out = [
            f"Robustness scores (fraction of runs held, averaged over severities). Plant: "
            f"mp = {p.mp:g} kg, ma = {p.ma:g} kg, lp = {p.lp:g} m, la = {p.la:g} m; "
            f"G = {self.info.get('gravity_torque_scale', math.nan):.4g} N m. "
            f"{self.describe()}.",
            "",
            markdown_table(head, body, numeric=True),
        ]
        out += [
            "",
            "nominal: no perturbation (a reference, not in the mean); mean: of the "
            "category scores.",
        ]
        skipped = self.info.get("skipped") or []
        if skipped:
            out += ["", f"Model cases skipped (zero nominal value): {', '.join(skipped)}."]
        return "\n".join(out) + "\n"

    def scores_csv(self) -> str:
        """Scores as CSV: one row per controller, a column per category and ``mean``."""
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        cats = ["nominal", *self.config.categories]
        w.writerow(["controller", *cats, "mean"])
        sc = self.scores()
        for n in self.names:
            w.writerow([n, *(repr(sc[n][c]) for c in cats), repr(sc[n]["mean"])])
        return buf.getvalue()

    def levels_csv(self) -> str:
        """:meth:`levels` as CSV, one row per (category, case, severity, controller)."""
        cols = ("category", "case", "index", "level", "value", "unit", "controller", "runs",
                "held", "converged", "max_dev_deg", "max_abs_torque")  # fmt: skip
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(cols)
        for d in self.levels():
            w.writerow([repr(d[c]) if isinstance(d[c], float) else d[c] for c in cols])
        return buf.getvalue()
