"""Gaussian pulses in time, the disturbances of the robustness benchmark: their channels and
their sum at a time, compiled once for the exact and the SIMD perturbed-loop kernels
(:mod:`acrobot.batch.perturbed`, :mod:`acrobot.batch.simd.perturbed`)."""

from __future__ import annotations

import math

from .._jit import jit

__all__ = ["CHANNELS", "pulses_at"]

#: Pulse channels: index -> (name, unit).
CHANNELS = {0: ("tau_p", "N m"), 1: ("tau_a", "N m"), 2: ("fx", "N"), 3: ("fy", "N")}


@jit
def pulses_at(pulses, t):
    """Sum of the Gaussian pulses ``(μ, σ, a, channel)`` (rows of ``pulses``, (m, 4)) at
    ``t`` [s], per channel: ``(τp, τa, Fx, Fy)``. A pulse is cut beyond 8 σ (< 1e-13 a)."""
    tp = 0.0
    ta = 0.0
    fx = 0.0
    fy = 0.0
    for j in range(pulses.shape[0]):
        s = pulses[j, 1]
        z = (t - pulses[j, 0]) / s
        if abs(z) > 8.0:
            continue
        v = pulses[j, 2] * math.exp(-0.5 * z * z)
        ch = int(pulses[j, 3])
        if ch == 0:
            tp += v
        elif ch == 1:
            ta += v
        elif ch == 2:
            fx += v
        else:
            fy += v
    return tp, ta, fx, fy
