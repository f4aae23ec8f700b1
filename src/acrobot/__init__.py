"""acrobot: balance control of the Acrobot.

The model (:mod:`acrobot.dynamics`, :mod:`acrobot.com`), the paper's CoM-SIP controller and
baselines (:mod:`acrobot.controllers`), simulation (:func:`simulate`), and analysis.
State convention: :mod:`acrobot.conventions`.
"""

from . import notices  # noqa: F401  # first: the compile notice covers every kernel
from .controllers import LQR, ComSip, Saturated
from .conventions import from_hanging, to_hanging, wrap_angle
from .criteria import ConvergenceCriterion
from .params import AcrobotParams
from .simulate import Push, SimulationError, Trajectory, simulate

__all__ = [
    "AcrobotParams",
    "ComSip",
    "LQR",
    "Saturated",
    "ConvergenceCriterion",
    "Push",
    "SimulationError",
    "Trajectory",
    "simulate",
    "from_hanging",
    "to_hanging",
    "wrap_angle",
]
__version__ = "0.1.0"
