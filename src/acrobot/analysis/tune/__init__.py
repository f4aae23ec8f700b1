r"""Controller design: a design set of initial states and a search over a family's parameters.

The paper leaves the "controller design problem" open (end of sec. III): choose the range of
initial joint states to design for, then the gains ``(Kpθ, Kdθ, Kpr, Kdr)`` of eq. (27)–(28)
that give the desired convergence over it. This module makes both steps explicit, for any
controller family of :data:`acrobot.controllers.registry.FAMILIES`:

- :func:`design_set`: the initial states, a grid, the whole torus, or a seeded uniform
  sample of a box.
- :func:`score`: what a design achieves on them; :attr:`Score.value` orders designs
  lexicographically, :attr:`Score.graded_value` adds the continuous companion
  (:func:`closeness`) that still ranks designs when none converges (section "Objective").
- :func:`evaluate`: one design through the batch engine (:func:`acrobot.batch.
  simulate_many`) under a torque limit, scored; :func:`evaluate_gains` for plain ComSip.
- :func:`tune_design`: an Optuna search (TPE or CMA-ES) that maximises that number, with the
  torque limit as a design constraint (saturation in the loop), resumable from a stored
  study (SQLite, or PostgreSQL shared by workers on several machines) and runnable in
  several processes; returns a :class:`TuneResult`.
  :func:`tune_gains` is the CoM-SIP gain search of the reproduction (lexicographic, TPE).

Objective
---------
Over the ``N`` design states, with ``k`` converged (:class:`~acrobot.criteria.
ConvergenceCriterion`), ``n = round(t_final / dt)`` steps per run, ``S`` the sum of the
settle times of the converged runs counted in steps, and ``τ`` the largest ``|τa|`` [N m] over
all runs::

    value = k/N − w1 · s − w2 · q,   s = S / (k n)  (mean settle / t_final; s = 1 if k = 0)
                                     q = τ / (τ + TORQUE_SCALE)    (in [0, 1), increasing)
    w1 = 1 / (2N),   w2 = w1 / (2 N n)

This is exactly lexicographic: more converged states first, then a lower mean settle time,
then a lower peak torque. Proof: two gain sets with different ``k`` differ by at least
``1/N`` in ``k/N`` while the penalties stay below ``w1 + w2 < 1/N``; with the same ``k``,
``s`` is a multiple of ``1/(k n)``, so two different mean settle times differ by at least
``w1/(k n) > w2 >= |w2 Δq|``. In floating point the torque term is resolved down to
differences in ``q`` of about ``1e-16 / w2`` (``2e-8`` for ``N = 49``, ``n = 20000``); the
ranking of the results (:attr:`Score.key`, :attr:`TuneResult.top`) uses the exact tuple
``(−k, mean settle, τ, trial number)`` and so never depends on that resolution.
TPE only ranks the values (its split into good and bad trials is by quantile), so their
scale is immaterial to the search.

That objective is flat when nothing converges (every trial scores ``−w1 − w2 q``), which is
what made the reproduction's first gain search blind. The **graded** objective (the default
of :func:`tune_design`) adds the closeness ``C`` of the rows that did not converge: per row,
the mean over samples every :data:`RECORD_EVERY_S` seconds of
``φ(x) = exp(−½ Σ_j (x̃_j/σ_j)²)`` (angles wrapped, ``σ`` = :data:`CLOSENESS_SCALE`), i.e.
a graded "time spent near upright"; ``C = 1`` when every row converged::

    graded value = k/N + (C − s)/(3N) − q/(12 N² n)

Ranking by :attr:`Score.graded_key` = ``(−k, s − C, τ)`` is exact; the value orders the
same way up to floating point: ``|C − s| < 1`` so one more converged row always wins.

Signs and samplers: a parameter on the "symlog" scale (the CoM-SIP gains, the kick) is one
continuous coordinate through zero, so TPE and CMA-ES both move across a sign change; the
sign pattern is a region of that coordinate, handled explicitly by ``ranges`` (a one-sided
range fixes a sign) rather than by a categorical parameter. CMA-ES starts at the reference
design's coordinates with ``σ0`` = :data:`CMAES_SIGMA0` (a factor of about 3).

Gain parametrisation
--------------------
Each gain is searched on one continuous "symmetric log" coordinate
``z = sign(K) log10(1 + |K| / K0)``, ``K0 = 1`` (in the gain's unit), uniform over
``[z(lo), z(hi)]`` of the gain's range ``(lo, hi)``. The signs are free (the paper's own
``Kdr`` is negative and nothing says which signs stabilise): a range across zero searches
both signs with equal weight on every decade of ``|K|`` above ``K0``, passing continuously
through zero so that TPE's kernels can move across a sign change; a one-sided range is
searched on a log-like scale too. Uniform sampling of ``K`` itself on ``(-2000, 2000)`` would
put 95 % of the samples at ``|K| > 100`` and almost never try small gains; a categorical sign
with a log-magnitude cannot represent zero or a range that is not symmetric.
The gains tried are rounded to :data:`SIGNIFICANT_DIGITS` significant digits, so that the
printed gains, passed to ``acrobot simulate --gains``, reproduce the scored runs exactly.

Reproducibility
---------------
The sampler is ``optuna.samplers.TPESampler`` (multivariate), re-created before every trial
with the seed ``SeedSequence([seed, 0, k])`` where ``k`` is the trial's number less the
trials before it that were failed on purpose (interrupted, or asked beyond the budget): in
one process, the number of complete trials. TPE then depends only on the stored history and
on the seed, never on the state of a Python object, so in ONE process a study run with a
budget of 5 and a study run with a budget of 3 and then resumed to 5 contain the same
trials, bit for bit (tested).

Several workers (``processes > 1``, or several ``acrobot tune`` processes on one storage URL
and study name, on one host or many) share one study. With the study's ``budget``, each runs
trials until the study holds ``budget`` complete ones; a trial asked when the budget is
already taken is failed unevaluated, so no trial is run twice and the study ends with exactly
``budget`` complete trials. With a call's own ``trials`` instead, each runs that many of its
own (two workers with ``trials=3`` add 6). Every trial gets its own ``k``, so two workers
never sample the same point. What is reproducible per seed is then each trial given the
history it saw; the history itself (which trials were complete when another one was sampled)
depends on timing, so two runs of the same command with several workers hold different
trials. A worker killed mid-trial leaves a
running trial that its heartbeat (:func:`open_storage`) marks failed; its point is tried
again once by a live worker. The batch engine itself is deterministic row by row whatever
its thread count.

Modules: :mod:`.objective` (the design set, the score and the objective), :mod:`.study`
(the Optuna study: coordinates, samplers, trials, :class:`TuneResult`), :mod:`.search`
(:func:`tune_design`, :func:`tune_gains`).
"""

from __future__ import annotations

from .objective import (
    CLOSENESS_SCALE,
    GAIN_NAMES,
    PAPER_GAINS,
    RECORD_EVERY_S,
    TORQUE_SCALE,
    Score,
    closeness,
    design_set,
    evaluate,
    evaluate_gains,
    score,
)
from .result import TuneResult, result_design
from .search import (
    tune_design,
    tune_gains,
)
from .storage import HEARTBEAT_S, mask_url, open_storage
from .study import (
    CMAES_SIGMA0,
    DEFAULT_RANGE,
    N_STARTUP,
    OBJECTIVES,
    SAMPLERS,
    SIGNIFICANT_DIGITS,
    TOP,
    from_search,
    to_search,
)

__all__ = [
    "GAIN_NAMES",
    "PAPER_GAINS",
    "DEFAULT_RANGE",
    "TORQUE_SCALE",
    "SIGNIFICANT_DIGITS",
    "TOP",
    "Score",
    "TuneResult",
    "design_set",
    "score",
    "evaluate_gains",
    "evaluate",
    "closeness",
    "tune_gains",
    "tune_design",
    "result_design",
    "SAMPLERS",
    "OBJECTIVES",
    "CLOSENESS_SCALE",
    "RECORD_EVERY_S",
    "to_search",
    "from_search",
    "CMAES_SIGMA0",
    "N_STARTUP",
    "HEARTBEAT_S",
    "mask_url",
    "open_storage",
]
