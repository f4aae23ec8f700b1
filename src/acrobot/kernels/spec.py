"""What the kernels know of one controller: :class:`ControllerRow`, made from a controller's
``kernel_spec()`` by :func:`acrobot.kernels.controller_spec`."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

__all__ = ["ControllerRow"]


class ControllerRow(NamedTuple):
    """One controller as the kernels run it.

    Attributes
    ----------
    kind : int
        Its kind (:data:`acrobot.kernels.CONTROL_KINDS`).
    data : ndarray, shape (m,)
        Its packed parameters (float64), laid out by its kind.
    torque_limit : float
        Its own torque limit [N m] (``inf``: none).
    state0 : ndarray, shape (s,)
        Initial state of a stateful controller (empty: stateless).
    period : int
        Control period [integration steps], >= 1.
    """

    kind: int
    data: np.ndarray
    torque_limit: float
    state0: np.ndarray
    period: int
