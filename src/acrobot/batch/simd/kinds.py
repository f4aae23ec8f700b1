"""Which rows the SIMD kernels run: the controller kinds with a lane form
(:mod:`acrobot.batch.simd.lanes`); the others fall back to the exact kernels."""

from __future__ import annotations

import numpy as np

from ...controllers.base import Kind
from ...kernels import ControllerRow

__all__ = ["SIMD_KINDS", "lane_rows"]

#: Controller kinds with a lane form (others fall back to the exact kernel).
SIMD_KINDS = tuple(int(k) for k in (Kind.PASSIVE, Kind.COMSIP, Kind.LQR, Kind.SPONG, Kind.NCPFL,
                                     Kind.COMSIP_THEN_LQR, Kind.ENERGY_LQR))  # fmt: skip


def lane_rows(specs: list[ControllerRow], c_idx: np.ndarray) -> np.ndarray:
    """Which rows (bool, shape (N,)) the SIMD kernels run: those whose controller's kind has
    a lane form (:data:`SIMD_KINDS`) and which keep no state; the others run on the exact
    kernel."""
    ok = np.array([s.kind in SIMD_KINDS and s.state0.size == 0 for s in specs], dtype=bool)
    return ok[np.asarray(c_idx, dtype=np.int64)]
