"""Linearisation of any closed loop by central finite differences."""

from __future__ import annotations

import numpy as np

from ..controllers.base import Controller
from ..dynamics import forward_dynamics
from ..params import AcrobotParams

__all__ = ["closed_loop_jacobian", "closed_loop_eigenvalues"]


def closed_loop_jacobian(
    params: AcrobotParams,
    controller: Controller,
    x: np.ndarray | None = None,
    eps: float = 1e-6,
) -> np.ndarray:
    """Jacobian of ``ẋ = f(x, ctrl(0, x))`` at ``x`` (default upright), shape (4, 4).

    Central differences with step ``eps`` [rad, rad/s]: truncation error ~ ``eps² |f'''|``.
    """
    x0 = np.zeros(4) if x is None else np.asarray(x, dtype=float)

    def f(z: np.ndarray) -> np.ndarray:
        return forward_dynamics(params, z, controller(0.0, z))

    jac = np.empty((4, 4))
    for k in range(4):
        e = np.zeros(4)
        e[k] = eps
        jac[:, k] = (f(x0 + e) - f(x0 - e)) / (2.0 * eps)
    return jac


def closed_loop_eigenvalues(
    params: AcrobotParams, controller: Controller, x: np.ndarray | None = None
) -> np.ndarray:
    """Eigenvalues of :func:`closed_loop_jacobian`, sorted by real part, shape (4,)."""
    ev = np.linalg.eigvals(closed_loop_jacobian(params, controller, x))
    return ev[np.argsort(ev.real)]
