"""The generalized Kapitza method (paper sec. III, eq. 29-47), its validation, its application.

- :mod:`.method`: the method on sampled forcing: Fourier coefficients (eq. 30-31), dominant
  frequencies, the slow/fast split (eq. 33), the effective potential (eq. 47).
- :mod:`.pendulum`: the classic Kapitza pendulum, the method against Floquet theory and
  simulation (its validation).
- :mod:`.forces`: the equivalent tangential and radial forces at the Acrobot's CoM;
- :mod:`.potential`: the effective potential of one coordinate of any sampled run;
- :mod:`.acrobot`: the Acrobot application: the analysis of one run;
- :mod:`.prediction`: its prediction against convergence over a grid of initial states.
- :mod:`.fig2`: the data of the paper's Fig. 2 (its run, spectrum and slow envelope).

The reading is ``docs/reading.md`` ("The Kapitza argument"). The names below are re-exported
so that ``from acrobot.analysis.kapitza import kapitza_analysis`` keeps working.
"""

from .acrobot import KapitzaResult, kapitza_analysis
from .fig2 import (
    FIG2_GAINS,
    FIG2_X0_DEG,
    EnvelopeDecay,
    Fig2Data,
    StepCheck,
    envelope_decay,
    fig2_spectrum,
    simulate_recorded,
    spectrum_data,
    step_check,
)
from .forces import FORCE_KINDS, com_forces
from .method import (
    FourierResult,
    amplitude_spectrum,
    dominant_frequencies,
    effective_potential,
    fourier_coefficients,
    select_peaks,
    split_slow_fast,
)
from .pendulum import (
    PENDULUM_METHODS,
    pendulum_effective_potential,
    pendulum_is_stable,
    pendulum_monodromy,
    pendulum_stability_margin,
    pendulum_threshold_omega,
    stability_chart,
)
from .potential import DirectionResult, direction_potential
from .prediction import KapitzaPrediction, kapitza_prediction_vs_convergence

__all__ = [
    "FORCE_KINDS",
    "FIG2_GAINS",
    "FIG2_X0_DEG",
    "PENDULUM_METHODS",
    "DirectionResult",
    "Fig2Data",
    "FourierResult",
    "KapitzaResult",
    "amplitude_spectrum",
    "com_forces",
    "direction_potential",
    "dominant_frequencies",
    "effective_potential",
    "envelope_decay",
    "EnvelopeDecay",
    "StepCheck",
    "fig2_spectrum",
    "fourier_coefficients",
    "kapitza_analysis",
    "kapitza_prediction_vs_convergence",
    "KapitzaPrediction",
    "pendulum_effective_potential",
    "pendulum_is_stable",
    "pendulum_monodromy",
    "pendulum_stability_margin",
    "pendulum_threshold_omega",
    "select_peaks",
    "simulate_recorded",
    "spectrum_data",
    "split_slow_fast",
    "stability_chart",
    "step_check",
]
