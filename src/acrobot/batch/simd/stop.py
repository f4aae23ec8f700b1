"""Early stopping of rows whose outcome is certain: :class:`StopCertificate`, a verified
region of attraction of a catch controller, and the stop vector it gives a block."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ... import kernels
from ...controllers import energy, lqr, spong, switching
from ...controllers.base import Kind
from .block import STOP_LEN


def _catch_offsets(layout) -> tuple[int, int, int, int | None]:
    """(offset of K, of S, of the threshold, of the controller's own torque limit or None)
    in a switching kind's data laid out as ``layout``."""
    own = layout.offset("limit") if "limit" in layout else None
    return layout.offset("K"), layout.offset("S"), layout.offset("threshold"), own


#: Switching kinds whose LQR is in charge inside their own region, for
#: :meth:`StopCertificate.stop_vector`: kind -> (offset of K, of S, of the threshold, of
#: the controller's own torque limit or None) in its ``kernel_spec()`` data (its module's
#: ``LAYOUT``).
_SWITCH_LAYOUT = {
    int(Kind.COMSIP_THEN_LQR): _catch_offsets(switching.LAYOUT),
    int(Kind.SPONG): _catch_offsets(spong.LAYOUT),
    int(Kind.ENERGY_LQR): _catch_offsets(energy.LAYOUT),
}
#: Where an LQR's (kind 2) gain is in its data.
_LQR_K, _LQR_K_END = lqr.LAYOUT.span("K")


@dataclass(frozen=True, eq=False)
class StopCertificate:
    """A verified region of attraction of a catch controller: rows inside it stop early.

    The certificate asserts (it is the caller's proof, e.g. an LQR region-of-attraction
    estimate verified under the torque limit): for the plant ``params`` under ``catch``
    (an :class:`~acrobot.controllers.LQR`, torque clipped to ``torque_limit``), every sublevel
    set ``{x̃ᵀ S x̃ < c}``, ``0 < c ≤ rho``, is forward invariant for the simulated closed loop
    (RK4, zero-order hold, the run's ``dt``) and its trajectories converge to upright
    (``x̃``: angles wrapped to (-π, π]).

    A row then stops at the first sample where, with no push still to come,

    - its controller is the catch controller there: the same kind-2 gain ``K``, or a
      switching controller (:class:`~acrobot.controllers.ComSipThenLQR`,
      :class:`~acrobot.controllers.EnergyLQR`, :class:`~acrobot.controllers.SpongSwingUp`)
      with that ``K`` whose own LQR region contains the certified set; its plant is
      ``params``; its torque limit (with a controller's own, Spong's) is ``torque_limit``
      or the set's torque bound ``√(ρ Kᵀ S⁻¹ K)`` is below both limits;
    - ``x̃ᵀ S x̃ < ρ_stop = min(ρ, ρ_box)``, with ``ρ_box`` the largest level whose set lies
      inside the convergence box (``min_i b_i² / (S⁻¹)_ii``, ``b`` the box half-widths):
      from there the state never leaves the box, so the last sample outside it (the settle
      time) and the convergence flag are those of the full run;
    - its helicopter flag is already decided (θa stays within the box's angle of its
      current turn from then on).

    Stopped rows keep the state where they stopped as ``x_final`` (not ``t_final``'s) and
    their peak torque and θa range up to the stop; ``simulate_many`` reports them in
    ``info["t_stopped"]``. Diverged rows stop anyway.

    Parameters
    ----------
    params : AcrobotParams
    catch : LQR
    S : ndarray, shape (4, 4)
        Symmetric positive definite.
    rho : float
        Certified level (> 0).
    torque_limit : float or None
        Limit the certificate was verified under [N m]; None for none.
    """

    params: object
    catch: object
    S: np.ndarray
    rho: float
    torque_limit: float | None = None

    def __post_init__(self) -> None:
        s = np.asarray(self.S, dtype=np.float64)
        if s.shape != (4, 4) or not np.allclose(s, s.T) or np.linalg.eigvalsh(s).min() <= 0:
            raise ValueError("S must be a symmetric positive definite 4 x 4 matrix")
        if not (math.isfinite(float(self.rho)) and float(self.rho) > 0):
            raise ValueError(f"rho must be positive and finite, got {self.rho}")
        spec = kernels.controller_spec(self.catch)
        if spec is None or spec[0] != Kind.LQR:
            raise ValueError("the catch controller must be an LQR (kind 2)")
        object.__setattr__(self, "S", s)
        object.__setattr__(self, "rho", float(self.rho))

    def stop_vector(self, p_row, spec, lim, push, ang_tol, rate_tol) -> np.ndarray:
        """The block stop vector ``[ρ_stop, t_free, S]`` (:data:`STOP_LEN`) for rows of plant
        ``p_row`` (13,), controller ``spec`` (a ControllerRow) with effective limit
        ``lim``, push ``(Fx, Fy, t_start, t_end)``; ``ρ_stop = 0`` when it does not apply."""
        vec = np.zeros(STOP_LEN)
        vec[2:] = self.S.ravel()
        k_cert = kernels.controller_spec(self.catch)[1][_LQR_K:_LQR_K_END]  # type: ignore[index]  # a built-in catch
        kind, data = spec[0], spec[1]
        if not np.array_equal(np.asarray(p_row), self.params.plant_array()):  # type: ignore[attr-defined]
            return vec
        s_inv = np.linalg.inv(self.S)
        if kind == Kind.LQR:
            same = np.array_equal(data[_LQR_K:_LQR_K_END], k_cert)
        elif kind in _SWITCH_LAYOUT:  # LQR first inside its own region x̃ᵀ S_c x̃ < threshold
            i_k, i_s, i_thr, i_own = _SWITCH_LAYOUT[kind]
            s_c = data[i_s : i_s + 16].reshape(4, 4)
            # {V < ρ} ⊂ {V_c < threshold} iff ρ λmax(S⁻¹ S_c) ≤ threshold
            lam = np.max(np.real(np.linalg.eigvals(s_inv @ s_c)))
            same = np.array_equal(data[i_k : i_k + 4], k_cert) and self.rho * lam < data[i_thr]
            if i_own is not None:  # a limit of the controller's own (Spong's)
                lim = min(lim, float(data[i_own]))
        else:
            same = False
        cert_lim = math.inf if self.torque_limit is None else float(self.torque_limit)
        bound = math.sqrt(self.rho * float(k_cert @ s_inv @ k_cert))  # max |K x̃| on the set
        if not same or not (lim == cert_lim or bound < min(lim, cert_lim)):
            return vec
        b = np.array([ang_tol, ang_tol, rate_tol, rate_tol])
        rho_box = float(np.min(b**2 / np.diag(s_inv)))
        vec[0] = min(self.rho, rho_box) * (1.0 - 1e-9)  # margin for the rounding of x̃ᵀ S x̃
        t_on, t_off = float(push[2]), float(push[3])
        vec[1] = 0.0 if not math.isfinite(t_on) else max(t_off, 0.0)
        return vec
