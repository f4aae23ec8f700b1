r"""The data of the paper's Fig. 2: θs of a "fan" run, its two time scales, its slow envelope.

End of the paper's sec. II: gains ``(Kpθ, Kdθ, Kpr, Kdr) = (200, 100, 0, 100)`` from
``θp = 28°, θa = 0`` at rest, "the active joint ... spins like the blades of a fan", and θs
"resembles the combination of two waveforms". :func:`fig2_spectrum` runs that case
(:func:`simulate_recorded`, at the finer step it needs: ``docs/reading.md``, defect 9) and
returns :class:`Fig2Data`: the θs spectrum, its fast and slow peaks, the decay of the slow
envelope (:func:`envelope_decay`) and the Kapitza analysis of the run.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ...controllers.base import Controller
from ...controllers.com_sip import ComSip
from ...params import AcrobotParams
from ...records import Record
from ...simulate import SimulationError, Trajectory
from .acrobot import KapitzaResult, kapitza_analysis
from .method import amplitude_spectrum, select_peaks

__all__ = [
    "EnvelopeDecay",
    "StepCheck",
    "FIG2_GAINS",
    "FIG2_X0_DEG",
    "Fig2Data",
    "envelope_decay",
    "fig2_spectrum",
    "simulate_recorded",
    "spectrum_data",
    "step_check",
]

#: The paper's Fig. 2 gains (Kpθ, Kdθ, Kpr, Kdr), end of sec. II.
FIG2_GAINS: tuple[float, float, float, float] = (200.0, 100.0, 0.0, 100.0)
#: The paper's Fig. 2 initial state (θp, θa, θ̇p, θ̇a) [deg, deg/s].
FIG2_X0_DEG: tuple[float, float, float, float] = (28.0, 0.0, 0.0, 0.0)

_TWO_PI = 2.0 * math.pi


def simulate_recorded(
    params: AcrobotParams,
    controller: Controller | None,
    x0: ArrayLike,
    t_final: float,
    dt: float = 1e-4,
    record_every: int = 10,
) -> Trajectory:
    """One compiled RK4 run (zero-order hold) kept every ``record_every`` steps, as a Trajectory.

    :func:`acrobot.batch.simulate_many` with one row: the fine step needed by the fast
    "fan" motion (the paper's Fig. 2 case is numerically unstable at ``dt = 1e-3`` s in the
    literal variant) without storing every step. ``u[k]`` is still the torque applied from
    ``t[k]``, so :func:`com_forces` is exact at the kept samples.

    Parameters
    ----------
    params : AcrobotParams
    controller : Controller or None
    x0 : array_like, shape (4,)
        Initial state [rad, rad/s].
    t_final, dt : float
        Duration and RK4 step [s].
    record_every : int
        Keep every this-many steps (sampling ``record_every * dt``).

    Returns
    -------
    Trajectory

    Raises
    ------
    SimulationError
        The run diverged.
    """
    from ...batch import simulate_many  # the batch engine depends on simulate, not on analysis

    x0 = np.asarray(x0, dtype=float)
    if x0.shape != (4,):
        raise ValueError(f"x0 must have 4 entries (θp, θa, θ̇p, θ̇a), got shape {x0.shape}")
    res = simulate_many(params, controller, x0[None, :], t_final, dt, record_every=record_every)
    if res.diverged[0]:
        raise SimulationError("the run diverged", float(res.t_diverged[0]), res.x_final[0])
    info = {
        "controller": repr(controller),
        "method": "rk4",
        "dt": float(dt),
        "zoh": True,
        "push": None,
        "torque_limit": None,
        "record_every": int(record_every),
    }
    assert res.t is not None and res.x is not None and res.u is not None  # recorded
    return Trajectory(t=res.t.copy(), x=res.x[0].copy(), u=res.u[0].copy(), params=params,
                      info=info)  # fmt: skip


@dataclass(frozen=True, repr=False)
class EnvelopeDecay(Record):
    """The slow envelope of :func:`envelope_decay`.

    Attributes
    ----------
    natural_rate2 : float
        ``(2π f)² + rate²`` [1/s²], the ``k/m`` of the damped oscillator
        ``m ẍ + c ẋ + k x = 0`` with that frequency and decay (times ``ms``: the slow
        stiffness the motion itself shows).
    ref : float
        Final value (mean over the tail) [signal units].
    t_peaks, peaks : ndarray, shape (m,)
        Envelope points: times [s] and ``|d|`` [signal units, > 0].
    decay_rate : float
        ``-λ`` [1/s] (NaN with fewer than 2 points).
    decays : bool
        The envelope decays (``decay_rate > 0``).
    lobe_frequency : float
        Slow frequency [Hz] (NaN with fewer than 2 lobes after the first).
    """

    natural_rate2: float
    ref: float
    t_peaks: np.ndarray
    peaks: np.ndarray
    decay_rate: float
    decays: bool
    lobe_frequency: float


def envelope_decay(
    t: ArrayLike, slow: ArrayLike, period: float, tail: float = 0.25, min_lobe: float = 2.0
) -> EnvelopeDecay:
    """Exponential rate of the envelope of a slow signal about its final value.

    Method: ``d = slow - ref`` with ``ref`` the mean over the last ``tail`` fraction; the
    record is cut at the sign changes of ``d`` into lobes (half cycles of the slow motion);
    lobes shorter than ``min_lobe`` fast periods are ripple left over by the split and are
    dropped; each remaining lobe gives one envelope point, its largest ``|d|`` and its time.
    A least-squares line through ``(t_i, ln |d|_i)`` gives ``ln |d| = c + λ t``; the decay
    rate is ``-λ`` (positive: the envelope decays). The slow frequency is
    ``1 / (2 × mean lobe duration)`` over the lobes kept, the first excluded (it starts at an
    arbitrary phase).

    Parameters
    ----------
    t : array_like, shape (n,)
        Times [s].
    slow : array_like, shape (n,)
        Slow signal (e.g. slow θs [rad]).
    period : float
        Fast period [s], > 0.
    tail : float
        Fraction of the record giving the final value.
    min_lobe : float
        Shortest lobe kept, in fast periods.

    Returns
    -------
    EnvelopeDecay
    """
    t = np.asarray(t, dtype=float)
    y = np.asarray(slow, dtype=float)
    if t.shape != y.shape or t.ndim != 1 or t.size < 4:
        raise ValueError("t and slow must be 1-D of equal length >= 4")
    if not (math.isfinite(period) and period > 0):
        raise ValueError(f"period must be positive, got {period}")
    ref = float(np.mean(y[t >= t[-1] - tail * (t[-1] - t[0]) - 1e-12]))
    d = y - ref
    sign = np.sign(d)
    cuts = np.flatnonzero(sign[1:] * sign[:-1] < 0) + 1
    bounds = np.concatenate([[0], cuts, [t.size]])
    tp, pk, lobes = [], [], []
    for i0, i1 in zip(bounds[:-1], bounds[1:], strict=True):
        dur = t[i1 - 1] - t[i0]
        if i1 - i0 < 2 or dur < min_lobe * period:
            continue
        j = i0 + int(np.argmax(np.abs(d[i0:i1])))
        if abs(d[j]) > 0.0:
            tp.append(float(t[j]))
            pk.append(float(abs(d[j])))
            lobes.append((float(dur), i0 > 0 and i1 < t.size))  # (duration, complete lobe)
    rate = math.nan
    if len(tp) >= 2:
        lam = np.polyfit(np.asarray(tp), np.log(np.asarray(pk)), 1)[0]
        rate = float(-lam)
    full = [dur for dur, complete in lobes if complete]
    freq = 1.0 / (2.0 * float(np.mean(full))) if len(full) >= 2 else math.nan
    return EnvelopeDecay(
        natural_rate2=(_TWO_PI * freq) ** 2 + rate**2,
        ref=ref,
        t_peaks=np.asarray(tp),
        peaks=np.asarray(pk),
        decay_rate=rate,
        decays=bool(math.isfinite(rate) and rate > 0.0),
        lobe_frequency=freq,
    )


@dataclass(frozen=True, repr=False)
class Fig2Data(Record):
    """Data of the paper's Fig. 2 (:func:`fig2_spectrum`).

    Attributes
    ----------
    t, theta_s, theta_s_slow : ndarray, shape (n,)
        Times [s], CoM angle (unwrapped) and its slow part (one-fast-period moving average)
        [rad].
    freq, amplitude : ndarray, shape (n_f,)
        Amplitude spectrum of θs (Hz, rad).
    peaks : list of (float, float)
        Spectral peaks examined (Hz, rad), strongest first.
    fast, slow : (float, float) or None
        Fast (spinning active joint) and slow (whole body) peaks (Hz, rad).
    theta_a_rate : float
        Mean θa rotation rate over the last half [Hz].
    envelope : EnvelopeDecay
        :func:`envelope_decay` of the slow part (``decay_rate`` [1/s], positive: decays).
    analysis : KapitzaResult
        :func:`kapitza_analysis` of the same run.
    traj : Trajectory
    info : dict
        Gains, variant, x0 [deg], dt, record_every, t_final.
    """

    t: NDArray[np.float64]
    theta_s: NDArray[np.float64]
    theta_s_slow: NDArray[np.float64]
    freq: NDArray[np.float64]
    amplitude: NDArray[np.float64]
    peaks: list[tuple[float, float]]
    fast: tuple[float, float] | None
    slow: tuple[float, float] | None
    theta_a_rate: float
    envelope: EnvelopeDecay
    analysis: KapitzaResult
    traj: Trajectory
    info: dict[str, Any]


def fig2_spectrum(
    params: AcrobotParams | None = None,
    t_final: float = 30.0,
    *,
    gains: tuple[float, float, float, float] = FIG2_GAINS,
    variant: str = "literal",
    x0_deg: ArrayLike = FIG2_X0_DEG,
    dt: float = 1e-4,
    record_every: int = 10,
    n_harmonics: int = 5,
    separation: float = 3.0,
) -> Fig2Data:
    """The paper's Fig. 2 case: θs, its two dominant frequencies, the decay of the slow part.

    Defaults: paper parameters, gains ``(Kpθ, Kdθ, Kpr, Kdr) = (200, 100, 0, 100)`` (end of
    sec. II), ``θp = 28°, θa = 0`` at rest, literal variant, RK4 at ``dt = 1e-4`` s (at
    ``1e-3`` s this run blows up after ~9 s; the fast frequency changes by ~1 % from 1e-4 to
    2e-5 s, the zero-order hold being first order in ``dt``), kept every 1 ms.

    The fast and slow frequencies are the two dominant θs peaks (:func:`select_peaks`); the
    envelope is :func:`envelope_decay` of the slow part (split at the fast period ``ω`` of
    :func:`kapitza_analysis`).

    Parameters
    ----------
    params : AcrobotParams, optional
        Default the paper's.
    t_final : float
        Duration [s].
    gains, variant, x0_deg
        Controller gains, E/G variant, initial state [deg, deg/s].
    dt, record_every
        RK4 step [s] and decimation of the record.
    n_harmonics, separation
        Passed to :func:`kapitza_analysis`.

    Returns
    -------
    Fig2Data
    """
    params = AcrobotParams.paper() if params is None else params
    ctrl = ComSip(params, gains=tuple(gains), variant=variant)
    x0 = np.radians(np.asarray(x0_deg, dtype=float))
    traj = simulate_recorded(params, ctrl, x0, t_final, dt, record_every)
    info = {
        "gains": tuple(float(g) for g in gains),
        "variant": variant,
        "x0_deg": tuple(float(v) for v in np.asarray(x0_deg, dtype=float)),
        "dt": float(dt),
        "record_every": int(record_every),
        "t_final": float(t_final),
    }
    return spectrum_data(traj, n_harmonics, separation=separation, info=info)


def spectrum_data(
    traj: Trajectory,
    n_harmonics: int = 5,
    *,
    separation: float = 3.0,
    info: dict[str, Any] | None = None,
    **analysis_kwargs: Any,
) -> Fig2Data:
    """:class:`Fig2Data` of any run: θs spectrum, fast/slow peaks, envelope decay, analysis.

    Parameters
    ----------
    traj : Trajectory
        Uniformly sampled run.
    n_harmonics, separation
        Passed to :func:`kapitza_analysis`, with ``analysis_kwargs``.
    info : dict, optional
        Stored as ``Fig2Data.info``.
    """
    res = kapitza_analysis(traj, n_harmonics, separation=separation, **analysis_kwargs)
    fast, slow = select_peaks(res.peaks, separation)
    span = res.t >= res.t_start - 1e-12
    freq, amp = amplitude_spectrum(res.t[span], res.theta_s[span])
    if math.isfinite(res.omega) and math.isfinite(res.window):
        env = envelope_decay(res.t[span], res.theta_s_slow[span], res.window)
    else:
        env = EnvelopeDecay(natural_rate2=math.nan, ref=math.nan, t_peaks=np.empty(0),
                            peaks=np.empty(0), decay_rate=math.nan, decays=False,
                            lobe_frequency=math.nan)  # fmt: skip
    return Fig2Data(
        t=res.t,
        theta_s=res.theta_s,
        theta_s_slow=res.theta_s_slow,
        freq=freq,
        amplitude=amp,
        peaks=res.peaks,
        fast=fast,
        slow=slow,
        theta_a_rate=res.theta_a_rate,
        envelope=env,
        analysis=res,
        traj=traj,
        info={} if info is None else dict(info),
    )


@dataclass(frozen=True, repr=False)
class StepCheck(Record):
    """The coarse-step rerun of :func:`step_check`.

    Attributes
    ----------
    diverged : bool
        The coarse run blew up.
    t_fell : float
        First time ``|θs| >= 90°`` (the CoM below the horizontal) [s], NaN if never.
    rate_max : float
        Largest coarse joint rate [rad/s].
    fine_rate_max : float
        Largest joint rate of the fine run [rad/s].
    fine_ths_max : float
        Largest ``|θs|`` of the fine run [rad].
    """

    diverged: bool
    t_fell: float
    rate_max: float
    fine_rate_max: float
    fine_ths_max: float


def step_check(
    params: AcrobotParams,
    controller: Controller | None,
    x0: ArrayLike,
    t_final: float,
    dt: float,
    fine: Trajectory,
    record_every: int = 10,
) -> StepCheck:
    """The run of ``fine`` again at the coarser step ``dt``: does the CoM fall? (defect 9)

    Parameters
    ----------
    params : AcrobotParams
    controller : Controller
        The controller of ``fine``.
    x0 : array_like, shape (4,)
        The initial state of ``fine`` [rad, rad/s].
    t_final, dt : float
        Its duration and the coarse RK4 step [s].
    fine : Trajectory
        The run at its fine step.
    record_every : int
        Decimation of the coarse record.

    Returns
    -------
    StepCheck
    """
    from ...batch import simulate_many
    from ..outcomes import polar

    x0 = np.asarray(x0, dtype=float)
    coarse = simulate_many(params, controller, x0[None], t_final, dt, record_every=record_every)
    fine_ths, _ = polar(params, fine.x)
    assert coarse.x is not None and coarse.t is not None  # recorded
    coarse_x = coarse.x[0]
    coarse_ths, _ = polar(params, coarse_x)
    fell = np.flatnonzero(~(np.abs(coarse_ths) < 0.5 * math.pi))  # CoM below horizontal
    return StepCheck(
        diverged=bool(coarse.diverged[0]),
        t_fell=float(coarse.t[fell[0]]) if fell.size else math.nan,
        rate_max=float(np.nanmax(np.abs(coarse_x[:, 2:]))),
        fine_rate_max=float(np.max(np.abs(fine.x[:, 2:]))),
        fine_ths_max=float(np.max(np.abs(fine_ths))),
    )
