"""The outcome of a search (:class:`TuneResult`) and its best design as a design file
(:func:`result_design`)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ...params import AcrobotParams
from ...records import Record

__all__ = ["TuneResult", "result_design"]


@dataclass(repr=False)
class TuneResult(Record):
    """Outcome of :func:`~acrobot.analysis.tune.search.tune_design` (and
    :func:`~acrobot.analysis.tune.search.tune_gains`).

    Attributes
    ----------
    family : str
        The controller family searched.
    values : dict of str to float
        Best parameter values found (every parameter of the family; exact order of
        :attr:`~acrobot.analysis.tune.objective.Score.key`-like keys, ties to the earlier
        trial).
    gains : tuple of float
        The CoM-SIP gains ``(Kpθ, Kdθ, Kpr, Kdr)`` of the best trial, for the families that
        have them, else ``()``.
    fraction : float
        Its converged fraction.
    converged, n_states : int
        Its converged count k and the number of design states N.
    mean_settle : float
        Its mean settle time over the converged states [s] (NaN if none).
    max_torque : float
        Its largest ``|τa|`` over the design set [N m].
    value : float
        Its objective value.
    trial : int
        Its trial number.
    reference : dict or None
        Row (as in :attr:`top`) of the reference trial, if any.
    top : list of dict
        The best :data:`~acrobot.analysis.tune.study.TOP` trials, best first: ``rank,
        trial``, one key per searched parameter, ``values, converged, n, fraction,
        closeness, mean_settle [s], max_torque [N m], diverged, helicopter, value,
        reference``.
    history : dict of str to ndarray
        All complete trials in trial order, arrays of shape (T,): ``trial`` (int),
        ``value``, ``fraction``, ``closeness``, ``best_fraction`` and ``best_value`` (of the
        best so far), ``reference`` (bool); ``vectors``, shape (T, P) (the family's full
        parameter vectors), and for CoM-SIP families ``gains``, shape (T, 4).
    n_trials : int
        Complete trials in the study.
    budget : int or None
        The study's budget: the complete trials it was to hold (None: none was given, only
        this call's own, ``info["trials"]``).
    resumed_from : int
        Complete trials the study held before this call.
    study_name : str
    storage : str or None
        Storage URL with its password masked
        (:func:`~acrobot.analysis.tune.storage.mask_url`), or None for an in-memory study.
    info : dict
        ``problem`` (what the study was made for), ``elapsed`` [s], ``processes``, ``ran``
        (the numbers of the trials this call completed, in all its processes), ``trials``
        (this call's own budget, or None).
    """

    family: str
    values: dict[str, float]
    gains: tuple[float, ...]
    fraction: float
    converged: int
    n_states: int
    mean_settle: float
    max_torque: float
    value: float
    trial: int
    reference: dict[str, Any] | None
    top: list[dict[str, Any]]
    history: dict[str, np.ndarray]
    n_trials: int
    budget: int | None
    resumed_from: int
    study_name: str
    storage: str | None
    info: dict[str, Any] = field(default_factory=dict)

    def _summary_lines(self) -> list[str]:
        lim = self.info.get("problem", {}).get("torque_limit")
        vals = ", ".join(f"{k} = {v:.4g}" for k, v in list(self.values.items())[:6])
        more = ", …" if len(self.values) > 6 else ""
        budget = "" if self.budget is None else f" (budget {self.budget})"
        return [
            f"{self.family}: best trial {self.trial} of {self.n_trials}{budget}, "
            f"|τa| <= {lim if lim is not None else 'inf'} N m",
            f"converged {self.converged}/{self.n_states} ({self.fraction:.1%}), mean settle "
            f"{self.mean_settle:.3g} s, peak |τa| {self.max_torque:.4g} N m",
            f"{vals}{more}",
        ]


def result_design(
    result: TuneResult, params: AcrobotParams, design_set_info: Mapping[str, Any]
) -> Any:
    """The best design of ``result`` as an :class:`acrobot.design.Design`: its family,
    values, options, plant and torque limit, what it was found for (``design_set_info``, the
    run, the criterion, the search) and its scores on that design set."""
    from ...design import Design

    p = result.info["problem"]
    best = result.top[0]
    return Design(
        family=result.family,
        values=result.values,
        params=params,
        torque_limit=p["torque_limit"],
        options=p["options"],
        found_for={
            "design_set": dict(design_set_info),
            "t_final": p["t_final"],
            "dt": p["dt"],
            "criterion": dict(
                zip(("angle_tol_deg", "rate_tol_rad_s", "hold_s"), p["criterion"], strict=True)
            ),  # fmt: skip
            "search": f"acrobot tune: {p['sampler']} seed {p['seed']}, objective "
            f"{p['objective']}, {result.n_trials} trials ("
            + ("chosen on validation sets" if "selection" in result.info else "best")
            + f": trial {result.trial})",
            "searched": p["searched"],
            "ranges_z": p["ranges_z"],
            **({"selection": result.info["selection"]} if "selection" in result.info else {}),
        },
        scores={
            "converged": best["converged"],
            "n": best["n"],
            "fraction": best["fraction"],
            "closeness": best["closeness"],
            "mean_settle": best["mean_settle"],
            "max_torque": best["max_torque"],
            "diverged": best["diverged"],
            "helicopter": best["helicopter"],
        },
    )
