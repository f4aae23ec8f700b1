"""The configuration of a reproduction run and the paper's settings every section shares.

:class:`ReproConfig` holds the sizes, horizons and steps (every field is printed in the
report); :meth:`ReproConfig.full` is the committed ``docs/reproduction``,
:meth:`ReproConfig.quick_run` the CI run. The paper's own settings are named once here
(Fig. 3's initial state, Fig. 4's push) or where the library already names them
(:data:`acrobot.controllers.com_sip.PAPER_GAINS`, :data:`acrobot.analysis.kapitza.fig2.FIG2_GAINS`).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

from ..simulate import Push

__all__ = ["ReproConfig", "VARIANT_NAMES", "FIG3_X0_DEG", "FIG4_PUSH", "REPORT_NAME", "DPI"]

#: Name of the report written into the output directory.
REPORT_NAME = "reproduction.md"
#: The two readings of E and G (docs/reading.md).
VARIANT_NAMES: tuple[str, str] = ("literal", "consistent")
#: Initial state of the paper's Fig. 3 [deg, deg/s].
FIG3_X0_DEG: tuple[float, float, float, float] = (10.0, -35.0, 0.0, 0.0)
#: Fig. 4's disturbance: 5 N at the tip, horizontal (+x: docs/reading.md, defect 6), for 3 s.
FIG4_PUSH = Push(5.0, 0.0, 0.0, 3.0)
#: Figure resolution [dots per inch]: the PNGs are committed, keep them small.
DPI = 100


@dataclass(frozen=True)
class ReproConfig:
    """Sizes, horizons and steps of a reproduction run (every field is printed in the report).

    Attributes
    ----------
    quick : bool
        The CI run (coarse grids, short horizons) rather than the full one.
    dt : float
        RK4 step of every closed-loop run but Fig. 2 [s] (zero-order hold).
    hold : float
        Length of the judging window of the criteria [s].
    rest_n, rest_t : int, float
        Points per angle of the at-rest basin maps over [-180°, 180°), and their horizon [s].
    vel_n, velocities, vel_t
        Grid of the velocity slices, the slices (θ̇p, θ̇a) [rad/s], horizon [s]. The slices of
        the opposite velocities are their mirror images (the closed loop is odd in the state).
    mirror_n
        Grid of the check of that symmetry (every criterion, the first slice and its opposite).
    horizons, horizon_step
        Horizons [s] of the horizon study, on every ``horizon_step``-th point of the at-rest
        grid (the first horizon is taken from the at-rest maps when it equals ``rest_t``).
    line_n
        Points of the θp line (θa = 0, at rest) over [-180°, 180°).
    tune_states, tune_budget, tune_t, tune_seed
        Design set (random states over the whole angle range, rates within ±3 rad/s), trials,
        horizon [s] and seed of :func:`~acrobot.analysis.tune.tune_gains`.
    sign_n
        Grid (at rest) of the sign study.
    kapitza_n, kapitza_t
        Grid (at rest) and horizon [s] of the Kapitza prediction-vs-convergence matrix.
    fig2_t, fig2_dt, fig2_record
        Fig. 2 run: duration [s], RK4 step [s], decimation of the record.
    fig3_t, fig4_t
        Durations of the Fig. 3 and Fig. 4 runs [s].
    den_n, den_samples
        Grid of the denominator map (points per angle) and random states of its velocity check.
    check_samples
        Random states of the structural checks (eq. 17, printed C coefficients).
    pendulum_ratios, pendulum_sim_ratios
        ``a/l`` of the Kapitza-pendulum thresholds (Floquet and effective; simulation).
    chart_ratios, chart_omegas
        Grid of the Floquet stability chart: ``a/l`` points and ``ω`` points [rad/s].
    realaigym_episodes, realaigym_seed
        Episodes and seed of RealAIGym's global-policy test (section "RealAIGym").
    realaigym_ilqr
        Whether that section plans the ``ilqr`` leaderboard entry (an iLQR solve per
        leaderboard version, tens of seconds).
    chunk_rows
        Rows per chunk of the basin stores.
    upright_n, upright_slice_n, upright_random, upright_t, upright_limits
        The designs' verification: torus at rest and velocity slices (points per angle),
        random 4-D states, run [s], the torque limits of the Pareto front [N m].
    upright_roa_samples, upright_switch_rows, upright_mujoco
        Samples per round of the LQR region estimate, runs whose mode switches are counted,
        map states replayed under MuJoCo.
    planning_spot
        Rows of each planning design's committed sweeps rerun on the exact kernel to compare
        outcomes (the sweeps themselves are not rerun: about a core-second per run).
    basin_precision, spot_checks
        Kernel of the basin maps of the sections at rest, with velocities and of the horizons
        (``"fast"``: the SIMD kernel, about 5x the exact one), and the rows of each such map
        rerun on the exact kernel to compare outcomes (the report states the agreement).
    workers
        numba threads (None: all).
    """

    quick: bool = False
    dt: float = 1e-3
    hold: float = 2.0
    rest_n: int = 73
    rest_t: float = 30.0
    vel_n: int = 25
    velocities: tuple[tuple[float, float], ...] = ((1.0, 0.0), (3.0, 0.0), (0.0, 1.0), (0.0, 3.0))
    mirror_n: int = 9
    vel_t: float = 30.0
    horizons: tuple[float, ...] = (30.0, 60.0, 120.0)
    horizon_step: int = 4
    line_n: int = 144
    tune_states: int = 32
    tune_budget: int = 48
    tune_t: float = 20.0
    tune_seed: int = 0
    sign_n: int = 9
    kapitza_n: int = 7
    kapitza_t: float = 30.0
    fig2_t: float = 30.0
    fig2_dt: float = 1e-4
    fig2_record: int = 10
    fig3_t: float = 30.0
    fig4_t: float = 30.0
    den_n: int = 721
    den_samples: int = 2000
    check_samples: int = 500
    pendulum_ratios: tuple[float, ...] = (0.01, 0.02, 0.03, 0.05, 0.07, 0.1, 0.15, 0.2, 0.3, 0.4)
    pendulum_sim_ratios: tuple[float, ...] = (0.01, 0.02, 0.05, 0.1, 0.2, 0.3, 0.4)
    chart_ratios: int = 60
    chart_omegas: int = 160
    realaigym_episodes: int = 100
    realaigym_seed: int = 0
    realaigym_ilqr: bool = True
    chunk_rows: int = 256
    upright_n: int = 73
    upright_slice_n: int = 73
    upright_random: int = 2000
    upright_t: float = 30.0
    upright_limits: tuple[float, ...] = (1000.0, 500.0, 300.0, 200.0, 150.0, 100.0, 60.0)
    upright_roa_samples: int = 500
    upright_switch_rows: int = 200
    upright_mujoco: int = 200
    planning_spot: int = 16
    basin_precision: str = "fast"
    spot_checks: int = 400
    workers: int | None = None

    @classmethod
    def full(cls) -> ReproConfig:
        """The configuration of the committed ``docs/reproduction`` (about 20 min on 2 cores)."""
        return cls()

    @classmethod
    def quick_run(cls) -> ReproConfig:
        """The CI configuration: every section, coarse grids, short horizons (< 3 min)."""
        return cls(
            quick=True,
            rest_n=9,
            rest_t=10.0,
            vel_n=5,
            vel_t=10.0,
            mirror_n=3,
            horizons=(10.0, 20.0, 40.0),
            horizon_step=2,
            line_n=24,
            tune_states=8,
            tune_budget=6,
            tune_t=5.0,
            sign_n=3,
            kapitza_n=2,
            kapitza_t=10.0,
            fig2_t=10.0,
            fig3_t=10.0,
            fig4_t=10.0,
            den_n=181,
            den_samples=200,
            check_samples=50,
            pendulum_ratios=(0.05, 0.1, 0.2),
            pendulum_sim_ratios=(0.1, 0.2),
            chart_ratios=20,
            chart_omegas=40,
            realaigym_episodes=2,
            realaigym_ilqr=False,
            chunk_rows=64,
            upright_n=6,
            upright_slice_n=3,
            upright_random=16,
            upright_t=6.0,
            upright_limits=(500.0, 150.0),
            upright_roa_samples=40,
            upright_switch_rows=3,
            upright_mujoco=2,
            planning_spot=0,
            spot_checks=20,
        )

    def rows(self) -> list[tuple[str, str]]:
        """(setting, value) rows of the configuration table."""
        d = asdict(self)
        out = []
        for k, v in d.items():
            if isinstance(v, tuple):
                v = ", ".join(
                    "(" + ", ".join(f"{a:g}" for a in x) + ")" if isinstance(x, tuple) else f"{x:g}"
                    for x in v
                )
            elif isinstance(v, float):
                v = f"{v:g}"
            out.append((k, str(v)))
        return out
