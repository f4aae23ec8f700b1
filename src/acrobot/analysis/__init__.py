"""What the closed loop achieves, measured: every function returns data (the CLI and the report
write the files).

The modules, each importable on its own (importing this package imports none of them):

- :mod:`~acrobot.analysis.basin`: basin of attraction on a grid of initial angles
  (resumable Zarr stores, Dask), laid out by :mod:`~acrobot.analysis.basin_dataset`;
- :mod:`~acrobot.analysis.compare`: controllers side by side on one set of initial states
  (any callable, the Python path included);
- :mod:`~acrobot.analysis.tune`: design sets and the search over a family's parameters;
  :mod:`~acrobot.analysis.selection`: the best trials re-scored on held-out states;
- :mod:`~acrobot.analysis.almost_global`: a design on the whole torus, velocity slices and
  random 4-D states (:func:`~acrobot.analysis.almost_global.verify_design`);
- :mod:`~acrobot.analysis.outcomes`: runs judged over a window of samples;
- :mod:`~acrobot.analysis.roa`: region of attraction of LQR under a torque limit;
- :mod:`~acrobot.analysis.realaigym`: RealAIGym's criteria, scores and protocols;
- :mod:`~acrobot.analysis.robustness`: RealAIGym's robustness categories, for balancing;
- :mod:`~acrobot.analysis.kapitza`: the generalized Kapitza method (sec. III);
- :mod:`~acrobot.analysis.structure`, :mod:`~acrobot.analysis.denominator`: the paper's
  structural claims (sec. II) measured;
- :mod:`~acrobot.analysis.sweep`: chunked, resumable sweeps (the machinery of basin maps);
- :mod:`~acrobot.analysis.replay`, :mod:`~acrobot.analysis.linear`: the trajectories of a
  map's cells, the linearisation of any closed loop.

Conventions: states ``(θp, θa, θ̇p, θ̇a)`` [rad, rad/s] (:mod:`acrobot.conventions`); a grid
axis ``(lo, hi, n)`` has both ends included; torques in N m under the run's ``torque_limit``.
"""

__all__ = [
    "almost_global",
    "basin",
    "basin_dataset",
    "compare",
    "denominator",
    "kapitza",
    "linear",
    "outcomes",
    "realaigym",
    "replay",
    "roa",
    "robustness",
    "selection",
    "structure",
    "sweep",
    "tune",
]
