r"""The generalized Kapitza method (paper sec. III, eq. 29-47) applied to simulated Acrobot runs.

The paper's last paragraphs of sec. III: "determine the torque about the base link ... for the
input defined in (26) and divide by the instantaneous length of the CoM, rs, to yield an
equivalent tangential and radial force at the CoM. Then ... apply the generalized Kapitza
method ... in both directions to yield tangential and radial effective potential functions",
the Fourier coefficients being taken "using the discrete Fourier series of the results of
numerical solution". The reading is ``docs/reading.md`` ("The Kapitza argument"). Each step:

1. :func:`~acrobot.analysis.kapitza.forces.com_forces`: the equivalent tangential and radial
   forces at the CoM, ``F_t, F_r``.
2. :func:`kapitza_analysis`: the fast frequency ``ω`` (spectrum of θs, or θa's rotation rate
   for a helicopter run), the slow/fast split, the Fourier coefficients ``a_k, b_k`` of the
   fast part of each force over sliding one-period windows (eq. 29-31), binned by the slow
   coordinate (:func:`~acrobot.analysis.kapitza.potential.direction_potential`), the
   effective potential (eq. 47) and its minimum against the slow equilibrium actually
   simulated.
3. :func:`~acrobot.analysis.kapitza.prediction.kapitza_prediction_vs_convergence`: that
   prediction against convergence over a grid of initial states (confusion matrix).

The data of the paper's Fig. 2 are :mod:`acrobot.analysis.kapitza.fig2`.

The analysis of one run
-----------------------

1. Forces ``F_t, F_r`` by :func:`com_forces` (``kind``, ``controller``).
2. Fast angular frequency ``ω``: given, or by this rule. If the run helicopters (θa, unwrapped,
   sweeps more than 2π over the analysed span) ``ω`` is θa's mean rotation rate over the
   last half of the span (the fan's period is the forcing period); otherwise ``ω = 2π f``
   with ``f`` the fast peak of the θs spectrum (``dominant_frequencies`` on the unwrapped
   θs, :func:`select_peaks`: the higher of the two dominant peaks at least ``separation``
   apart in frequency). The θs peaks are reported in both cases.
3. Split (eq. 33): slow part = moving average over exactly one fast period
   (:func:`~acrobot.analysis.kapitza.method.split_slow_fast`); fast part = the rest.
   Applied to θs, rs, ``F_t`` and ``F_r``.
4. Fourier coefficients ``a_k, b_k`` (eq. 30-31) of the fast force over sliding windows of
   one fast period, hop ``step_fraction`` periods, inside the analysed span. Each window's
   slow coordinate is the slow θs (tangential) or slow rs (radial) at its centre (= the
   window mean). The windows are binned by it (``bins``: a count of equal bins over the
   visited range, or edges) and averaged (:class:`DirectionResult`).
5. ``U_eff = U + (1/(4 ms ω²)) Σ_k (a_k² + b_k²)/k²`` (eq. 47, via
   :func:`~acrobot.analysis.kapitza.method.effective_potential`) with the coordinates and
   ``U`` of the module docstring; its lowest bin is the predicted equilibrium, compared
   with the simulated slow equilibrium (mean slow coordinate over the last ``tail``
   fraction of the run).

Prediction rule (``predicted_stable``): there is a clear fast forcing (``ω >= fast_ratio
ω0``, ``ω0 = sqrt(g / r̄s)``, and a fast θs line of amplitude at least ``min_amplitude``
and prominence at least ``min_prominence``; for a helicopter run the θa rotation counts
as the forcing), and the tangential ``U_eff`` has an
interior minimum with ``|X_min| < tolerance``. Without fast forcing ``U_eff = U`` (the
inverted pendulum's gravity potential, a maximum at upright), so the prediction is
"unstable", always.

Conventions (θs, the polar unit vectors ``e_r``, ``e_θ``, gravity's components): those of
:mod:`acrobot.analysis.kapitza.forces`.

The Kapitza model used in each direction (eq. 32), ``m ẍ = -dU/dx + F(x, t)``:

- **tangential**: coordinate the arc length ``s = r̄s X`` [m] with ``X`` the slow θs [rad] and
  ``r̄s`` the mean slow CoM radius of the analysed span, mass ``m = ms``, static potential
  ``U(X) = ms g r̄s cos X`` [J] (gravity: ``-dU/ds = ms g sin X``), force ``F = F_t``. The
  same ``U_eff`` follows from the angle form ``Is θ̈ = -dU/dθ + τ`` with ``Is = ms r̄s²`` and
  ``τ = r̄s F_t`` (the ``r̄s²`` cancel in eq. 47).
- **radial**: coordinate ``r`` [m] (``X`` the slow rs), mass ``m = ms``, static potential
  ``U(r) = ms g cos(θ̄s) r`` [J] (gravity only, ``θ̄s`` the mean slow θs), force ``F = F_r``.

``U`` is gravity alone in both directions, as in the paper's eq. (32) ("a time-independent
potential field U(x)"), whose force series (29) has no constant term: the paper treats the
whole control force as the periodic forcing. In a real run the control force also has a slow
part (the PD terms acting on the slow motion); it is *not* in eq. (47). It is kept here as the
bin-averaged slow force ``mean_force`` and its potential ``U_slow`` (see
:class:`DirectionResult`), so that one can see which of the two, the fast forcing or the slow
control force, holds the Acrobot up. Terms neglected by the constant-mass model: the
tangential Coriolis force ``-2 ms ṙs θ̇s`` and the centrifugal force ``ms rs θ̇s²`` (they
are neither in ``U`` nor in ``F``), and the variation of ``rs`` in ``s = rs X``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ...controllers.base import Controller
from ...params import AcrobotParams
from ...records import Record
from ...simulate import Trajectory
from .forces import com_forces
from .method import amplitude_spectrum, dominant_frequencies, select_peaks, split_slow_fast
from .potential import DirectionResult, direction_potential

__all__ = ["KapitzaResult", "kapitza_analysis"]

_TWO_PI = 2.0 * math.pi
# Candidate spectral peaks examined when picking the fast and slow frequencies.
_N_PEAKS = 8
# "Minimum at upright" bound: the angle bound of the default ConvergenceCriterion [rad].
_DEFAULT_TOLERANCE = math.radians(2.0)


@dataclass(frozen=True, repr=False)
class KapitzaResult(Record):
    """Outcome of :func:`kapitza_analysis`.

    Attributes
    ----------
    t : ndarray, shape (n,)
        Sample times [s].
    theta_s, theta_s_slow : ndarray, shape (n,)
        CoM angle (unwrapped) and its slow part [rad].
    r_s, r_s_slow : ndarray, shape (n,)
        CoM radius and its slow part [m].
    F_t, F_r : ndarray, shape (n,)
        Equivalent CoM forces of :func:`com_forces` [N].
    kind : str
        Force reading, ``"realised"`` or ``"commanded"``.
    t_start : float
        Start of the analysed span (``t[0] + transient``) [s].
    omega : float
        Fast angular frequency used [rad/s] (NaN if none was found).
    omega_source : str
        ``"given"``, ``"theta_s spectrum"`` or ``"theta_a rotation"``.
    fast_frequency, fast_amplitude : float
        Fast peak of the θs spectrum [Hz], [rad] (NaN if none).
    slow_frequency, slow_amplitude : float
        Slow peak of the θs spectrum [Hz], [rad] (NaN if none).
    peaks : list of (float, float)
        The θs spectral peaks examined, (frequency [Hz], amplitude [rad]), strongest first.
    helicopter : bool
        θa swept more than 2π over the analysed span.
    theta_a_rate : float
        Mean rotation rate of θa over the last half of the analysed span [Hz] (signed).
    omega0 : float
        Gravity rate of the SIP ``sqrt(g / r̄s)`` [rad/s].
    fast_prominence : float
        Fast peak amplitude over the median θs spectrum in ``[f/2, 2f]`` (NaN if no peak).
    fast_forcing : bool
        A clear fast forcing exists (the rule of :func:`kapitza_analysis`).
    window, step : float
        Fourier window (one fast period) and hop [s] (NaN if no ``ω``).
    n_harmonics : int
    tangential, radial : DirectionResult
    predicted_stable : bool
        The rule of :func:`kapitza_analysis`.
    tolerance : float
        ``|X_min|`` bound of that rule [rad].
    """

    t: NDArray[np.float64]
    theta_s: NDArray[np.float64]
    theta_s_slow: NDArray[np.float64]
    r_s: NDArray[np.float64]
    r_s_slow: NDArray[np.float64]
    F_t: NDArray[np.float64]
    F_r: NDArray[np.float64]
    kind: str
    t_start: float
    omega: float
    omega_source: str
    fast_frequency: float
    fast_amplitude: float
    slow_frequency: float
    slow_amplitude: float
    peaks: list[tuple[float, float]]
    helicopter: bool
    theta_a_rate: float
    omega0: float
    fast_prominence: float
    fast_forcing: bool
    window: float
    step: float
    n_harmonics: int
    tangential: DirectionResult
    radial: DirectionResult
    predicted_stable: bool
    tolerance: float

    def _summary_lines(self) -> list[str]:
        h = self.headline()
        return [
            f"fast {h['fast_hz']:.4g} Hz ({h['fast_amp_deg']:.3g}°), slow {h['slow_hz']:.4g} Hz "
            f"({h['slow_amp_deg']:.3g}°), ω = {h['omega_rad_s']:.4g} rad/s",
            f"tangential min {h['tangential_min_deg']:.3g}° (sim {h['tangential_sim_deg']:.3g}°), "
            f"radial min {h['radial_min_m']:.3g} m (sim {h['radial_sim_m']:.3g} m)",
            f"predicted stable: {h['predicted_stable']}",
        ]

    def headline(self) -> dict[str, float | bool | str]:
        """The headline numbers, flat (angles in degrees, frequencies in Hz)."""
        tg, rd = self.tangential, self.radial
        return {
            "omega_rad_s": self.omega,
            "omega_source": self.omega_source,
            "fast_hz": self.fast_frequency,
            "fast_amp_deg": math.degrees(self.fast_amplitude),
            "slow_hz": self.slow_frequency,
            "slow_amp_deg": math.degrees(self.slow_amplitude),
            "fast_forcing": self.fast_forcing,
            "tangential_min_deg": math.degrees(tg.X_min),
            "tangential_interior": tg.interior,
            "tangential_slow_min_deg": math.degrees(tg.X_min_slow),
            "tangential_sim_deg": math.degrees(tg.X_sim),
            "radial_min_m": rd.X_min,
            "radial_interior": rd.interior,
            "radial_slow_min_m": rd.X_min_slow,
            "radial_sim_m": rd.X_sim,
            "predicted_stable": self.predicted_stable,
        }


def kapitza_analysis(
    traj: Trajectory,
    n_harmonics: int = 5,
    omega: float | None = None,
    *,
    kind: str = "realised",
    controller: Controller | None = None,
    transient: float = 0.0,
    bins: int | ArrayLike = 16,
    tail: float = 0.25,
    step_fraction: float = 0.25,
    separation: float = 3.0,
    fast_ratio: float = 3.0,
    min_amplitude: float = 1e-3,
    min_prominence: float = 5.0,
    min_count: int = 2,
    tolerance: float = _DEFAULT_TOLERANCE,
    fit_range: float = math.radians(10.0),
    fit_range_r: float = 0.1,
) -> KapitzaResult:
    r"""Tangential and radial effective potentials (eq. 29-47) of a simulated run.

    The steps and the prediction rule are those of the module docstring ("The analysis of one
    run"): forces, fast frequency, slow/fast split, Fourier coefficients binned by the slow
    coordinate, ``U_eff`` and its minimum against the simulated slow equilibrium.

    Parameters
    ----------
    traj : Trajectory
        Uniformly sampled run (``dominant_frequencies`` needs uniform samples).
    n_harmonics : int
        Harmonics ``K`` kept, >= 1.
    omega : float, optional
        Fast angular frequency [rad/s]; default the rule of step 2.
    kind : {"realised", "commanded"}
        Force reading, :func:`com_forces`.
    controller : ComSip, optional
        Needed for ``kind="commanded"``.
    transient : float
        Seconds skipped at the start (spectrum, windows, means) [s], >= 0.
    bins : int or array_like
        Number of bins or bin edges (in rad for tangential; the radial direction uses the same
        count, or 16 when edges are given).
    tail : float
        Fraction of the run (at its end) over which the simulated slow equilibrium is taken.
    step_fraction : float
        Window hop as a fraction of the fast period, in (0, 1].
    separation, fast_ratio : float
        See steps 2 and the rule.
    min_amplitude : float
        Smallest fast θs amplitude [rad] that counts as a fast forcing (default 1e-3 rad).
    min_prominence : float
        Smallest ratio of the fast peak's amplitude to the median of the θs amplitude spectrum
        over ``[f/2, 2f]``: a clear line, not one lobe of a broad-band (bursty) spectrum.
    min_count : int
        Bins with fewer windows are left out (NaN).
    tolerance : float
        ``|X_min|`` bound for "minimum at upright" [rad]; default 2°, the angle bound of
        :class:`~acrobot.criteria.ConvergenceCriterion`.
    fit_range, fit_range_r : float
        Half-widths around the simulated equilibrium of the stiffness fits [rad], [m].

    Returns
    -------
    KapitzaResult

    Raises
    ------
    ValueError
        Bad arguments, non-finite or too short a trajectory, or a window longer than the span.
    """
    n_harmonics = _check_arguments(n_harmonics, transient, tail, step_fraction)
    t = np.asarray(traj.t, dtype=float)
    x = np.asarray(traj.x, dtype=float)
    if t.ndim != 1 or t.size < 8:
        raise ValueError(f"the trajectory needs at least 8 samples, got {t.size}")
    F_t, F_r = com_forces(traj, controller, kind)  # validates x
    params = traj.params
    sip = traj.sip
    theta_s = np.unwrap(sip[:, 0])
    r_s = sip[:, 1]
    t_start = float(t[0] + transient)
    span = t >= t_start - 1e-9 * max(abs(t_start), 1.0)
    if span.sum() < 8 or t[-1] - t_start <= 0:
        raise ValueError(f"transient {transient} s leaves too little of the run")
    ts, ths_a = t[span], theta_s[span]
    r_bar = float(np.mean(r_s[span]))
    omega0 = math.sqrt(params.g / r_bar)
    fq = _fast_frequency(ts, ths_a, x[span, 1], omega, separation)  # step 2
    w, fast = fq["omega"], fq["fast"]
    fast_amp, prominence, fast_forcing = _fast_forcing(
        ts, ths_a, fq, omega0, fast_ratio, min_amplitude, min_prominence
    )
    # -- steps 3-5
    usable = math.isfinite(w) and (ts[-1] - ts[0]) >= _TWO_PI / w
    ths_slow = split_slow_fast(t, theta_s, w)[0] if usable else theta_s.copy()  # (33)
    rs_slow = split_slow_fast(t, r_s, w)[0] if usable else r_s.copy()  # (33)
    tangential, radial = _directions(
        t, span, theta_s, r_s, F_t, F_r, ths_slow, rs_slow, w, usable, r_bar, params,
        t_start=t_start, tail=tail, n_harmonics=n_harmonics, step_fraction=step_fraction,
        min_count=min_count, bins=bins, fit_range=fit_range, fit_range_r=fit_range_r,
    )  # fmt: skip
    period = _TWO_PI / w if usable else math.nan
    step = step_fraction * period
    predicted = bool(
        fast_forcing
        and tangential.interior
        and math.isfinite(tangential.X_min)
        and abs(tangential.X_min) < tolerance
    )
    slow = fq["slow"]
    return KapitzaResult(
        t=t,
        theta_s=theta_s,
        theta_s_slow=ths_slow,
        r_s=r_s,
        r_s_slow=rs_slow,
        F_t=F_t,
        F_r=F_r,
        kind=kind,
        t_start=t_start,
        omega=w,
        omega_source=fq["source"],
        fast_frequency=math.nan if fast is None else fast[0],
        fast_amplitude=fast_amp,
        slow_frequency=math.nan if slow is None else slow[0],
        slow_amplitude=math.nan if slow is None else slow[1],
        peaks=fq["peaks"],
        helicopter=fq["helicopter"],
        theta_a_rate=fq["theta_a_rate"],
        omega0=omega0,
        fast_prominence=prominence,
        fast_forcing=fast_forcing,
        window=period,
        step=step,
        n_harmonics=n_harmonics,
        tangential=tangential,
        radial=radial,
        predicted_stable=predicted,
        tolerance=float(tolerance),
    )


def _check_arguments(n_harmonics: int, transient: float, tail: float, step_fraction: float) -> int:
    """Validate the scalar arguments of :func:`kapitza_analysis`; ``n_harmonics`` as an int."""
    if int(n_harmonics) != n_harmonics or n_harmonics < 1:
        raise ValueError(f"n_harmonics must be a positive integer, got {n_harmonics!r}")
    if not (math.isfinite(transient) and transient >= 0):
        raise ValueError(f"transient must be finite and >= 0, got {transient}")
    if not 0.0 < tail <= 1.0:
        raise ValueError(f"tail must be in (0, 1], got {tail}")
    if not 0.0 < step_fraction <= 1.0:
        raise ValueError(f"step_fraction must be in (0, 1], got {step_fraction}")
    return int(n_harmonics)


def _fast_frequency(
    ts: NDArray[np.float64],
    ths_a: NDArray[np.float64],
    tha: NDArray[np.float64],
    omega: float | None,
    separation: float,
) -> dict[str, Any]:
    """Step 2: the θs peaks, the helicopter flag, θa's rotation rate and the fast ``ω``.

    ``ts, ths_a, tha``: times [s], unwrapped θs and θa [rad] over the analysed span.
    Returns ``peaks``, ``fast``, ``slow`` (:func:`select_peaks`), ``helicopter``,
    ``theta_a_rate`` [Hz], ``omega`` [rad/s] (NaN if none) and its ``source``.
    """
    peaks = dominant_frequencies(ts, ths_a, n=_N_PEAKS)
    fast, slow = select_peaks(peaks, separation)
    helicopter = bool(np.ptp(tha) > _TWO_PI)
    half = ts >= ts[0] + 0.5 * (ts[-1] - ts[0])
    th_half, t_half = tha[half], ts[half]
    theta_a_rate = (
        float((th_half[-1] - th_half[0]) / (t_half[-1] - t_half[0]) / _TWO_PI)
        if t_half.size > 1 and t_half[-1] > t_half[0]
        else 0.0
    )
    if omega is not None:
        w = float(omega)
        if not (math.isfinite(w) and w > 0):
            raise ValueError(f"omega must be positive, got {omega}")
        source = "given"
    elif helicopter and theta_a_rate != 0.0:
        w, source = _TWO_PI * abs(theta_a_rate), "theta_a rotation"
    elif fast is not None:
        w, source = _TWO_PI * fast[0], "theta_s spectrum"
    else:
        w, source = math.nan, "none"
    return {
        "peaks": peaks,
        "fast": fast,
        "slow": slow,
        "helicopter": helicopter,
        "theta_a_rate": theta_a_rate,
        "omega": w,
        "source": source,
    }


def _fast_forcing(
    ts: NDArray[np.float64],
    ths_a: NDArray[np.float64],
    fq: dict[str, Any],
    omega0: float,
    fast_ratio: float,
    min_amplitude: float,
    min_prominence: float,
) -> tuple[float, float, bool]:
    """The fast θs amplitude [rad], its prominence, and whether a clear fast forcing exists."""
    fast, w = fq["fast"], fq["omega"]
    fast_amp = math.nan if fast is None else fast[1]
    prominence = math.nan
    if fast is not None:
        freq, amp = amplitude_spectrum(ts, ths_a)
        band = (freq >= 0.5 * fast[0]) & (freq <= 2.0 * fast[0])
        floor = float(np.median(amp[band])) if band.any() else 0.0
        prominence = fast_amp / floor if floor > 0 else math.inf
    fast_forcing = bool(
        math.isfinite(w)
        and w >= fast_ratio * omega0
        and (
            fq["helicopter"]
            or (
                math.isfinite(fast_amp)
                and fast_amp >= min_amplitude
                and prominence >= min_prominence
            )
        )
    )
    return fast_amp, prominence, fast_forcing


def _directions(
    t: NDArray[np.float64],
    span: NDArray[np.bool_],
    theta_s: NDArray[np.float64],
    r_s: NDArray[np.float64],
    F_t: NDArray[np.float64],
    F_r: NDArray[np.float64],
    ths_slow: NDArray[np.float64],
    rs_slow: NDArray[np.float64],
    w: float,
    usable: bool,
    r_bar: float,
    params: AcrobotParams,
    *,
    t_start: float,
    tail: float,
    n_harmonics: int,
    step_fraction: float,
    min_count: int,
    bins: int | ArrayLike,
    fit_range: float,
    fit_range_r: float,
) -> tuple[DirectionResult, DirectionResult]:
    """Steps 3-5 in each direction: the tangential and radial :class:`DirectionResult`."""
    tail_sel = t >= t[-1] - tail * (t[-1] - t[0]) - 1e-12
    x_sim_t = float(np.mean(ths_slow[tail_sel]))
    x_sim_r = float(np.mean(rs_slow[tail_sel]))
    th_bar = float(np.mean(ths_slow[span]))
    ms, g = params.ms, params.g
    common: dict[str, Any] = {
        "omega": w if usable else math.nan,
        "t_start": t_start,
        "mass": ms,
        "n_harmonics": n_harmonics,
        "step_fraction": step_fraction,
        "min_count": min_count,
    }
    tangential = direction_potential(
        t,
        theta_s,
        F_t,
        direction="tangential",
        unit="rad",
        scale=r_bar,
        static=lambda X: ms * g * r_bar * np.cos(X),  # U = ms g r̄s cos X, -dU/ds = ms g s(X)
        static_d2=-ms * g * math.cos(x_sim_t) / r_bar,
        # slow tangential force: the slow torque about the base over r̄s (DirectionResult)
        slow_force=(split_slow_fast(t, r_s * F_t, w)[0] if usable else r_s * F_t) / r_bar,
        bins=bins,
        x_sim=x_sim_t,
        fit_range=fit_range,
        **common,
    )
    radial = direction_potential(
        t,
        r_s,
        F_r,
        direction="radial",
        unit="m",
        scale=1.0,
        static=lambda X: ms * g * math.cos(th_bar) * np.asarray(X),  # U = ms g c(θ̄s) r
        static_d2=0.0,
        bins=bins if np.ndim(bins) == 0 else 16,
        x_sim=x_sim_r,
        fit_range=fit_range_r,
        **common,
    )
    return tangential, radial
