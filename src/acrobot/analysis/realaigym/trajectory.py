"""RealAIGym's recorded trajectory (their ``sim_swingup.csv`` layout) and its conversions: the
type their criteria score (:mod:`acrobot.analysis.realaigym.scoring`), read from and written
to their CSV, and made from a run of :func:`acrobot.simulate.simulate` (``as_trajectory``).

Angles are this package's (``θp = q1 − π``, not wrapped); :func:`read_csv` converts at the
edge.
"""

from __future__ import annotations

import csv
import gzip
import io
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ...params import AcrobotParams
from ...records import Record

if TYPE_CHECKING:  # pragma: no cover
    from ...simulate import Trajectory as Run

__all__ = ["Trajectory", "as_trajectory", "read_csv", "read_csv_text", "to_csv_text",
           "UNIFORM_TOL"]  # fmt: skip


@dataclass(frozen=True, repr=False)
class Trajectory(Record):
    """A recorded run in their sampling.

    Attributes
    ----------
    t : ndarray, shape (N,)
        Sample times [s].
    x : ndarray, shape (N, 4)
        States (θp, θa, θ̇p, θ̇a) in this package's convention, θp **not** wrapped.
    u : ndarray, shape (N, 2)
        Commanded torques (shoulder, elbow) [N m].
    """

    t: np.ndarray
    x: np.ndarray
    u: np.ndarray

    def __post_init__(self) -> None:
        n = np.shape(self.t)[0]
        if np.shape(self.x) != (n, 4) or np.shape(self.u) != (n, 2) or n < 3:
            raise ValueError(
                f"trajectory needs t (N,), x (N, 4), u (N, 2) with N >= 3, got "
                f"{np.shape(self.t)}, {np.shape(self.x)}, {np.shape(self.u)}"
            )

    @classmethod
    def from_run(cls, run: Run) -> Trajectory:
        """Their layout of a simulated run (:class:`acrobot.simulate.Trajectory`): the same
        samples and states, the elbow torque ``u`` (N,) as ``u[:, 1]``, the passive
        shoulder's torque ``u[:, 0] = 0``."""
        u = np.asarray(run.u, dtype=np.float64)
        if u.ndim != 1:
            raise ValueError(f"a simulated run has one torque per sample (N,), got {u.shape}")
        return cls(t=np.asarray(run.t, dtype=np.float64), x=np.asarray(run.x, dtype=np.float64),
                   u=np.column_stack([np.zeros_like(u), u]))  # fmt: skip

    def to_run(self, params: AcrobotParams) -> Run:
        """This record as a simulated run of the plant ``params``
        (:class:`acrobot.simulate.Trajectory`: the elbow torque ``u[:, 1]`` (N,) [N m]),
        for what draws or measures one (``plot_trajectory``, the CoM ``sip``).

        Raises
        ------
        ValueError
            The record has a non-zero shoulder torque: the Acrobot's base is passive.
        """
        from ...simulate import Trajectory as SimulatedRun

        if np.any(self.u[:, 0] != 0.0):
            raise ValueError(
                "the record drives the shoulder (u[:, 0] != 0): the Acrobot's base is "
                "passive, a simulated run holds the elbow torque only"
            )
        return SimulatedRun(t=self.t, x=self.x, u=self.u[:, 1].copy(), params=params,
                            info={"source": "RealAIGym record"})  # fmt: skip


def as_trajectory(traj: Trajectory | Run) -> Trajectory:
    """``traj`` in their layout: a :class:`Trajectory` as it is, a simulated run
    (:class:`acrobot.simulate.Trajectory`) by :meth:`Trajectory.from_run`. Every criterion
    and scorer of this module (and ``acrobot.viz.plot_timeseries``) calls it, so either
    type is accepted.

    Raises
    ------
    TypeError
        Anything else (the message says what is accepted).
    """
    if isinstance(traj, Trajectory):
        return traj
    from ...simulate import Trajectory as SimulatedRun

    if isinstance(traj, SimulatedRun):
        return Trajectory.from_run(traj)
    raise TypeError(
        f"expected a run: acrobot.analysis.realaigym.Trajectory (t, x, u (N, 2)) or "
        f"acrobot.simulate.Trajectory (what simulate returns), got {type(traj).__name__}"
    )


# ------------------------------------------------------------------------- CSV edge
_X_COLS = (("pos_meas1", "pos_meas2", "vel_meas1", "vel_meas2"), ("pos1", "pos2", "vel1", "vel2"))
_U_COLS = (("tau_con1", "tau_con2"), ("tau1", "tau2"))


def read_csv_text(text: str, source: str = "CSV") -> Trajectory:
    """Parse their trajectory CSV (``save_trajectory``: header ``time,pos_meas1,…``), the
    measured states and the commanded torques as their scoring reads them (``X_meas``,
    ``U_con``; plain ``pos1…``/``tau1…`` columns if those are absent), converted to this
    package's angles: ``θp = q1 − π`` (not wrapped), ``θa = q2``."""
    rows = list(csv.reader(io.StringIO(text)))
    if not rows:
        raise ValueError(f"{source}: empty file")
    head = [h.strip() for h in rows[0]]
    col = {h: i for i, h in enumerate(head)}
    twice = sorted({h for h in head if head.count(h) > 1})
    if twice:
        raise ValueError(f"{source}: column {', '.join(twice)} named twice")

    def pick(options: Sequence[Sequence[str]], what: str) -> list[int]:
        for names in options:
            if all(n in col for n in names):
                return [col[n] for n in names]
        raise ValueError(f"{source}: no {what} columns ({' or '.join(map(','.join, options))})")

    if "time" not in col:
        raise ValueError(f"{source}: no 'time' column")
    ix, iu = pick(_X_COLS, "state"), pick(_U_COLS, "torque")
    body = [(k + 2, r) for k, r in enumerate(rows[1:]) if r]
    for line, r in body:
        if len(r) != len(head):
            raise ValueError(f"{source}: line {line} has {len(r)} fields, the header {len(head)}")
    try:
        data = np.array([[float(v) for v in r] for _, r in body])
    except ValueError as e:
        raise ValueError(f"{source}: malformed row ({e})") from None
    if data.ndim != 2 or data.shape[0] < 3:
        raise ValueError(f"{source}: fewer than 3 samples")
    used = [col["time"], *ix, *iu]
    bad = ~np.isfinite(data[:, used])
    if bad.any():
        r, c = np.argwhere(bad)[0]
        raise ValueError(f"{source}: line {body[r][0]}: {head[used[c]]} is not finite "
                         f"({float(data[r, used[c]])!r}); every entry must be")  # fmt: skip
    _check_time(data[:, col["time"]], source, [line for line, _ in body])
    x = data[:, ix].copy()
    x[:, 0] -= math.pi  # their q1 = 0 hangs down; ours θp = 0 is upright
    return Trajectory(t=data[:, col["time"]].copy(), x=x, u=data[:, iu].copy())


#: Largest deviation of a time step from the median step, relative to it, that still counts
#: as the uniform sampling their scoring assumes (their records: a fixed dt, printed %.18e).
UNIFORM_TOL = 1e-3


def _check_time(t: np.ndarray, source: str, lines: Sequence[int]) -> None:
    """Their scores assume time strictly increasing at a fixed step (``Δt`` of the sums)."""
    dt = np.diff(t)
    if not (dt > 0).all():
        k = int(np.flatnonzero(~(dt > 0))[0])
        raise ValueError(f"{source}: time must increase: line {lines[k + 1]} has t = "
                         f"{t[k + 1]:g} s after {t[k]:g} s")  # fmt: skip
    step = float(np.median(dt))
    off = np.abs(dt - step) > UNIFORM_TOL * step
    if off.any():
        k = int(np.flatnonzero(off)[0])
        raise ValueError(f"{source}: time must be uniformly sampled (their scores sum with a "
                         f"fixed step, here {step:g} s): line {lines[k + 1]} is {dt[k]:g} s "
                         "after the previous one")  # fmt: skip


def read_csv(path: str | Path) -> Trajectory:
    """:func:`read_csv_text` of a file (``.csv`` or gzip-compressed ``.csv.gz``)."""
    path = Path(path)
    try:
        raw = path.read_bytes()
        text = (gzip.decompress(raw) if raw[:2] == b"\x1f\x8b" else raw).decode("utf-8")
    except FileNotFoundError:
        raise ValueError(f"trajectory file not found: {path}") from None
    except (OSError, UnicodeDecodeError, gzip.BadGzipFile) as e:
        raise ValueError(f"cannot read trajectory file {path}: {e}") from None
    return read_csv_text(text, source=str(path))


def to_csv_text(traj: Trajectory | Run) -> str:
    """Their CSV layout (``time,pos_meas1,pos_meas2,vel_meas1,vel_meas2,tau_con1,tau_con2``,
    ``%.18e``), angles converted back (``q1 = θp + π``)."""
    traj = as_trajectory(traj)
    q = traj.x.copy()
    q[:, 0] += math.pi
    data = np.column_stack([traj.t, q, traj.u])
    buf = io.StringIO()
    np.savetxt(buf, data, delimiter=",", comments="",
               header="time,pos_meas1,pos_meas2,vel_meas1,vel_meas2,tau_con1,tau_con2")  # fmt: skip
    return buf.getvalue()


# ------------------------------------------------------------------------- criteria
