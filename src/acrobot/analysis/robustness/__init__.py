r"""Robustness of balance controllers: RealAIGym's test categories, adapted to balancing.

Every controller is run from the same set of perturbed upright starts (default 20 starts,
θp and θa uniform within ±2°, at rest) under each **category** of imperfection at each of
its **severities**, and a run counts as **held** when

    it did not diverge, and both wrapped joint angles stayed below ``hold_deg`` (30°) in
    magnitude at every sample of the run (``t = 0, dt, …, t_final``, default 10 s).

(The convergence box of :class:`~acrobot.criteria.ConvergenceCriterion` is also evaluated
and reported as ``converged``, but it is not the score: under persistent noise no controller
ends with its rates below 0.05 rad/s.) The **score** of a category is the fraction of runs
held at each severity, averaged over its severities (every severity has the same number of
runs, so it is also the fraction of all its runs held); the overall score is the mean of
the category scores. Higher is better; 1 is every run held. A ``nominal`` run set (no
perturbation at all) is reported beside them as a reference, not part of the mean: a
controller cannot be more robust than it is nominal.

Categories (:data:`CATEGORIES`) and their default severities:

- ``model``: model mismatch. The plant differs from the model every controller was built
  on (the caller builds them on the nominal ``params``): one parameter at a time scaled by
  ×0.75, ×0.875, ×1.125, ×1.25: the masses ``mp``, ``ma``, each link's length (``lp`` with
  ``lcp``, ``la`` with ``lca``: the link stretched), the inertias ``Ip``, ``Ia`` (skipped
  when nominally zero, as for the paper's point masses: scaling zero tests nothing); then
  viscous damping and Coulomb friction added to both joints of the plant, 0.5, 1, 2 and 4 %
  of the plant's gravity-torque scale ``G = g (mp lcp + ma (lp + lca))`` [N m] (in N m s/rad
  and N m). No randomness.
- ``velocity_noise``: Gaussian noise of std σ = 0, 0.1, …, 0.5 rad/s on both measured joint
  rates at every control step (angles measured exactly, no filter).
- ``torque_noise``: Gaussian noise of std σ = 0, 0.22, …, 1.1 N m added to the applied
  elbow torque at every step.
- ``lag``: actuator response ``τ ← τ + κ (τcmd − τ)`` once per control step (``dt``),
  κ = 0.1, 0.25, 0.5, 1, 1.5, 2 (1: ideal; κ > 1 overshoots).
- ``delay``: the controller sees the state of ``d`` steps ago, ``d dt`` = 0, 10, 20, 30,
  40 ms (rounded to whole steps).
- ``pulses``: random pushes: ``pulses_per_joint`` (2) Gaussian pulses in time on **each**
  joint, the passive one included, as generalised torques, ``a exp(−(t − μ)²/(2 s²))`` with
  ``s`` uniform in [0.01, 0.05] s, ``μ`` uniform in its own slice of [0.5 s, t_final − 0.5 s]
  (so pulses on one joint do not overlap), ``|a|`` uniform in [0.5, 1] × the severity's
  peak, random sign; peaks 5, 10, 20, 40 % of ``G``. ``pulse_mode="tip"`` instead pushes
  the tip horizontally (``2 pulses_per_joint`` pulses of ``Fx``, peak × ``G / (lp + la)``
  [N]), which acts on both joints through ``Jᵀ F``.

The loop with noise, lag, delay and pulses is the compiled kernel of
:mod:`acrobot.batch.perturbed` (RK4 with zero-order hold as everywhere in the package; with
no perturbation it gives ``simulate_many``'s states bit for bit). Reproducibility: every
random draw is pre-generated with NumPy's ``default_rng`` seeded by
``SeedSequence(seed, spawn_key=(category, severity index, start index))`` (the starts by
``spawn_key=(0,)``), so the same seed gives the same scores on any machine and thread count,
a different seed different noise; every controller sees the same draws (common random
numbers, a fair comparison).

Where this differs from RealAIGym's ``double_pendulum`` robustness benchmark
------------------------------------------------------------------------------
- **Task**: balancing from perturbed upright starts, not swing-up from hanging followed by
  stabilisation; success is staying up (the "held" rule above) rather than the final state
  being near the goal.
- **Pulses are not clipped.** In RealAIGym the perturbation torques are added to the motor
  commands before each joint's torque limit is applied, so on the acrobot (shoulder limit
  0) the shoulder pulses are clipped away and the passive joint is never pushed (a known
  flaw). Here a pulse is an external generalised torque (or tip force) on the plant, after
  the actuator: the passive joint's pulses move it (``tests/test_robustness.py``).
- **Scales**: friction and pulse amplitudes are relative to the plant's gravity-torque
  scale ``G`` (149.6 N m for the paper's 15 kg acrobot, 24.5 N m for Spong's), since
  RealAIGym's absolute values are made for its own 0.6 kg robot; the noise levels (σ up to
  0.5 rad/s and 1.1 N m) are RealAIGym's, absolute.
- **Model mismatch** scales the physical parameters one at a time (RealAIGym varies its
  own parameter set: ``m1 r1``, ``m2 r2``, ``m2``, inertias, damping, Coulomb friction and
  motor inertia); no motor-inertia model here.
- **Velocity noise** is unfiltered (RealAIGym also offers low-pass and Kalman filters);
  torque noise is added after the lag and clipped by the torque limit; the lag is applied
  per integration step ``dt`` (1 ms by default), so κ's time constant depends on ``dt``.
"""

from .benchmark import BYTES_PER_RUN as BYTES_PER_RUN  # a module-level name before the split
from .benchmark import RobustnessSize, robustness_benchmark, robustness_size
from .cases import _cases as _cases  # private: the CLI's size check and the tests use it
from .cases import _pulse_rows as _pulse_rows  # private: the tests use it
from .cases import robustness_starts
from .config import (
    CATEGORIES,
    CATEGORY_TITLES,
    MODEL_CASES,
    RobustnessConfig,
    gravity_torque_scale,
)
from .result import RobustnessResult

__all__ = [
    "CATEGORIES",
    "CATEGORY_TITLES",
    "MODEL_CASES",
    "RobustnessConfig",
    "RobustnessResult",
    "gravity_torque_scale",
    "robustness_benchmark",
    "robustness_size",
    "RobustnessSize",
    "robustness_starts",
]
