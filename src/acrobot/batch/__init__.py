"""Fast batch simulation: many closed-loop RK4 runs in compiled, parallel kernels.

:func:`simulate_many` runs every row of an ``(N, 4)`` array of initial states with the scheme
of :func:`acrobot.simulate` (``method="rk4"``, zero-order hold) and returns a
:class:`BatchResult` (final states, convergence, settle time, peak torque, divergence and
helicopter flags, optionally the recorded trajectories). The kernels, and how to add a
controller kind to them, are in :mod:`acrobot.kernels`; ``precision="fast"`` runs the SIMD
kernel of :mod:`acrobot.batch.simd`, and ``stop=StopCertificate(...)`` (with it) stops rows
whose outcome is already certain.
"""

from ..kernels import CONTROL_KINDS, controller_spec
from .engine import BLOCK_ROWS, BatchResult, simulate_many
from .simd import StopCertificate

__all__ = [
    "BatchResult",
    "simulate_many",
    "StopCertificate",
    "BLOCK_ROWS",
    "CONTROL_KINDS",
    "controller_spec",
]
