r"""The Acrobot in MuJoCo: an independent physics engine to check :mod:`acrobot.dynamics`.

:func:`mjcf` writes an MJCF model of any :class:`~acrobot.params.AcrobotParams`;
:func:`simulate` runs any controller on MuJoCo's own RK4 integrator and returns the same
:class:`~acrobot.simulate.Trajectory` as :func:`acrobot.simulate.simulate`.

Frames and signs
----------------
MuJoCo's world is ``x`` right, ``z`` up; this package's plane is ``x`` right, ``y`` up
(:mod:`acrobot.conventions`), so our ``(x, y)`` is MuJoCo's ``(x, z)`` and the motion is in
MuJoCo's ``x-z`` plane. Seen from a camera on MuJoCo's ``-y`` axis (``x`` to the right,
``z`` up) our counter-clockwise positive sense is a right-handed rotation about ``-y``.
The hinges are therefore about ``(0, -1, 0)``: **MuJoCo's joint angles and rates are θp, θa,
θ̇p, θ̇a directly**, and a motor of gear 1 on the elbow applies ``τa`` in our sign. (With
hinges about ``+y``, the other choice ``docs/reading.md`` mentions ("The plant"), the joint angle
is ``−θ`` and the motor gear ``−1``; the two models are the same physics.)

Model
-----
Each link is a body whose frame sits at its joint with its ``z`` axis along the link: the
mass at the CoM distance ``lcp``/``lca`` on ``z``, and the inertia about the CoM as
``diaginertia = (I, I, ε)`` with ``I = Ip``/``Ia`` (the in-plane axis is ``y``; ``x`` is
set equal so that the inertia is the one of a thin rod along ``z`` and satisfies MuJoCo's
triangle inequality, and neither ``x`` nor ``z`` enters planar motion). MuJoCo needs
positive inertias, so ``I = max(I, ε)`` with ``ε =`` :data:`EPS_INERTIA`; for the paper's
point masses this adds ``2 ε`` to ``Mpp`` and ``ε`` to ``Mpa``, ``Maa``, relative changes
below 1e-9. No armature or stiffness; gravity ``−g`` along ``z``; no contacts
(``contype = conaffinity = 0`` and contacts disabled); integrator RK4.

Joint friction of the plant (:class:`~acrobot.params.AcrobotParams` ``damping_p, damping_a,
coulomb_p, coulomb_a``):

- viscous damping is MuJoCo's joint ``damping`` (passive torque ``-d θ̇``), which the RK4
  integrator treats explicitly, inside every stage: exactly the ``-d θ̇`` of
  :func:`acrobot.dynamics._accel`, so the two engines still integrate the same ODE;
- Coulomb friction ``-c sign(θ̇)`` has no exact MuJoCo counterpart. MuJoCo's joint
  ``frictionloss`` is a dry-friction *constraint* solved with a soft (regularised) model
  (``solreffriction``/``solimpfriction``): it can hold a joint at rest against a torque
  below ``c`` (true stiction, which ``-c sign(θ̇)`` cannot), it yields a force that rises
  smoothly through ``θ̇ = 0`` instead of jumping, and its value depends on the constraint
  solver's settings. So by default (``coulomb="raise"``) a plant with Coulomb friction is
  refused with a :class:`ValueError`; ``coulomb="frictionloss"`` maps ``c`` to
  ``frictionloss`` for a qualitative cross-check only (the trajectories agree while the
  joint rates stay away from zero, and differ near velocity reversals).

A push (:class:`~acrobot.simulate.Push`) is a force at the distal tip in the world frame,
applied through two actuators with a site transmission at the tip site measured in a world
reference site: MuJoCo recomputes their moment arms ``J_tip(q)ᵀ`` at every RK4 stage, which
is exactly the ``J_tipᵀ F`` of eq. (1)–(3) in :mod:`acrobot.dynamics`. (``xfrc_applied``
acts at the body's CoM, with the moment ``(tip − CoM) × F`` frozen over a step.)
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .controllers.base import Controller, control_period, reset_controller
from .extras import MissingExtra, require
from .integrate import steps
from .params import AcrobotParams
from .simulate import Push, SimulationError, Trajectory

__all__ = ["mjcf", "simulate", "MujocoNotInstalled", "EPS_INERTIA", "HINGE_AXIS", "COULOMB_MODES"]

#: Smallest moment of inertia about a link CoM given to MuJoCo [kg m^2] (it needs > 0).
EPS_INERTIA = 1e-9
#: Hinge axis in MuJoCo's world frame: ``-y`` makes the joint angles equal θp, θa.
HINGE_AXIS = (0.0, -1.0, 0.0)
#: What :func:`mjcf` and :func:`simulate` may do with Coulomb friction (module docstring).
COULOMB_MODES = ("raise", "frictionloss")
#: Joint rates beyond this [rad/s] count as a blow-up (as in :mod:`acrobot.simulate`).
RUNAWAY_RATE = 1e5

#: The optional dependency ``mujoco`` is missing (the package's :class:`MissingExtra`).
MujocoNotInstalled = MissingExtra


def _import_mujoco() -> Any:
    return require("mujoco", "mujoco", "the MuJoCo check")


def _f(v: float) -> str:
    """A float written exactly (shortest repr that round-trips)."""
    return repr(float(v))


def _joint_friction(params: AcrobotParams, coulomb: str) -> tuple[str, str]:
    """The ``damping``/``frictionloss`` attributes of the passive and active hinges."""
    if coulomb not in COULOMB_MODES:
        raise ValueError(f"coulomb must be one of {', '.join(COULOMB_MODES)}, got {coulomb!r}")
    p = params
    if coulomb == "raise" and (p.coulomb_p > 0 or p.coulomb_a > 0):
        raise ValueError(
            f"MuJoCo has no exact model of Coulomb friction -c sign(θ̇) (coulomb_p = "
            f"{p.coulomb_p:g}, coulomb_a = {p.coulomb_a:g} N m); pass coulomb='frictionloss' "
            "for MuJoCo's soft dry-friction constraint, an approximation"
        )
    attrs = [
        f'damping="{_f(d)}" frictionloss="{_f(c)}"'
        for d, c in ((p.damping_p, p.coulomb_p), (p.damping_a, p.coulomb_a))
    ]
    return attrs[0], attrs[1]


def mjcf(params: AcrobotParams, *, timestep: float = 1e-4, coulomb: str = "raise") -> str:
    """MJCF text of the Acrobot ``params`` (module docstring: frames, signs, inertias,
    joint friction).

    Parameters
    ----------
    params : AcrobotParams
        The plant; rigid links or point masses (``Ip = Ia = 0``). Its viscous damping
        ``damping_p, damping_a`` [N m s/rad] becomes the hinges' ``damping`` (exact).
    timestep : float
        MuJoCo's step [s], > 0 (:func:`simulate` overrides it with its ``dt``).
    coulomb : {"raise", "frictionloss"}
        What to do with Coulomb friction ``coulomb_p, coulomb_a`` > 0 [N m]: refuse it
        (default), or map it to the hinges' ``frictionloss``, MuJoCo's soft dry-friction
        constraint, which is only an approximation of ``-c sign(θ̇)`` (module docstring).

    Returns
    -------
    str
        The model: bodies ``proximal`` and ``distal``, hinges ``passive`` and ``active``
        (angles θp, θa), sites ``elbow``, ``tip`` and ``origin``, actuators ``elbow_motor``
        (ctrl = τa [N m]), ``push_x`` and ``push_y`` (ctrl = tip force [N] along our x, y).

    Raises
    ------
    ValueError
        Non-positive ``timestep``, unknown ``coulomb``, or Coulomb friction with
        ``coulomb="raise"``.
    """
    if not (math.isfinite(timestep) and timestep > 0):
        raise ValueError(f"timestep must be positive, got {timestep}")
    fric_p, fric_a = _joint_friction(params, coulomb)
    p = params
    ip = max(p.Ip, EPS_INERTIA)
    ia = max(p.Ia, EPS_INERTIA)
    ax = " ".join(_f(a) for a in HINGE_AXIS)
    r = 0.02 * max(p.lp, p.la)  # drawing radius of the links [m]; no mass, no contact
    joint = 'armature="0" stiffness="0" limited="false"'
    geom = 'contype="0" conaffinity="0" group="1"'
    return f"""<mujoco model="acrobot">
  <!-- acrobot.mujoco.mjcf: {p!r} -->
  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>
  <option timestep="{_f(timestep)}" integrator="RK4" gravity="0 0 {_f(-p.g)}">
    <flag contact="disable" energy="enable"/>
  </option>
  <worldbody>
    <site name="origin" pos="0 0 0" size="{_f(r)}"/>
    <body name="proximal" pos="0 0 0">
      <joint name="passive" type="hinge" pos="0 0 0" axis="{ax}" {fric_p} {joint}/>
      <inertial pos="0 0 {_f(p.lcp)}" mass="{_f(p.mp)}" diaginertia="{_f(ip)} {_f(ip)} {_f(EPS_INERTIA)}"/>
      <geom type="capsule" fromto="0 0 0 0 0 {_f(p.lp)}" size="{_f(r)}" {geom}/>
      <site name="elbow" pos="0 0 {_f(p.lp)}" size="{_f(r)}"/>
      <body name="distal" pos="0 0 {_f(p.lp)}">
        <joint name="active" type="hinge" pos="0 0 0" axis="{ax}" {fric_a} {joint}/>
        <inertial pos="0 0 {_f(p.lca)}" mass="{_f(p.ma)}" diaginertia="{_f(ia)} {_f(ia)} {_f(EPS_INERTIA)}"/>
        <geom type="capsule" fromto="0 0 0 0 0 {_f(p.la)}" size="{_f(r)}" {geom}/>
        <site name="tip" pos="0 0 {_f(p.la)}" size="{_f(r)}"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="elbow_motor" joint="active" gear="1" ctrllimited="false"/>
    <motor name="push_x" site="tip" refsite="origin" gear="1 0 0 0 0 0" ctrllimited="false"/>
    <motor name="push_y" site="tip" refsite="origin" gear="0 0 1 0 0 0" ctrllimited="false"/>
  </actuator>
</mujoco>
"""  # noqa: E501


def _check_run(x0, t_final, dt, record_every, torque_limit):
    """:func:`simulate`'s run arguments checked: ``(x0, dt, n, record_every, lim)``, the
    start as floats, the step [s], the number of steps, the recording stride and the torque
    limit [N m] (``inf``: none); ValueError on a bad one."""
    x0 = np.asarray(x0, dtype=float)
    if x0.shape != (4,) or not np.all(np.isfinite(x0)):
        raise ValueError(f"x0 must be 4 finite numbers (θp, θa, θ̇p, θ̇a), got {x0}")
    t_final, dt = float(t_final), float(dt)
    if not (math.isfinite(t_final) and t_final > 0):
        raise ValueError(f"t_final must be positive, got {t_final}")
    if not (math.isfinite(dt) and dt > 0):
        raise ValueError(f"dt must be positive, got {dt}")
    n = steps(t_final, dt)
    if n < 1:
        raise ValueError(f"t_final = {t_final} is shorter than one step dt = {dt}")
    if isinstance(record_every, bool) or int(record_every) != record_every or record_every < 1:
        raise ValueError(f"record_every must be a positive integer, got {record_every}")
    record_every = int(record_every)
    if torque_limit is not None and not (float(torque_limit) > 0):
        raise ValueError(f"torque limit must be positive, got {torque_limit}")
    lim = math.inf if torque_limit is None else float(torque_limit)
    return x0, dt, n, record_every, lim


def simulate(
    params: AcrobotParams,
    controller: Controller | None,
    x0: np.ndarray,
    t_final: float,
    dt: float = 1e-4,
    push: Push | tuple | None = None,
    *,
    torque_limit: float | None = None,
    record_every: int = 1,
    coulomb: str = "raise",
) -> Trajectory:
    """Simulate the closed loop on MuJoCo's RK4 integrator (``mj_step``).

    The controller is evaluated once per step at ``(t_k, x_k)`` and its torque held over
    the step (zero-order hold, as ``acrobot.simulate.simulate(..., zoh=True)``); a
    controller with a control period of k steps at the steps 0, k, 2k, ... with its torque
    held in between, and a stateful one reset first (its ``reset()``), as in
    :func:`acrobot.simulate.simulate`. The push is
    exact: a step that contains an edge of its window is split there into two MuJoCo steps
    (same held torque), and the force is constant on each piece.

    Parameters
    ----------
    params : AcrobotParams
        The plant, with its viscous joint damping (exact) and Coulomb friction (see
        ``coulomb``).
    controller : callable ``(t, x) -> τa`` or None
        Elbow torque [N m] in this package's convention; ``None`` for passive motion.
    x0 : array_like, shape (4,)
        Initial state (θp, θa, θ̇p, θ̇a) [rad, rad/s].
    t_final : float
        Duration [s].
    dt : float
        MuJoCo's step [s].
    push : Push or (Fx, Fy, t_start, t_end), optional
        Force at the tip [N] (our x right, y up) over a window [s].
    torque_limit : float, optional
        Clip the torque to ``[-limit, limit]`` [N m].
    record_every : int
        Keep the states of steps 0, r, 2r, ... (r = ``record_every``); the final state is
        kept when the number of steps is a multiple of r.
    coulomb : {"raise", "frictionloss"}
        Coulomb friction of ``params``: refused (default) or approximated by MuJoCo's
        ``frictionloss`` (:func:`mjcf`).

    Returns
    -------
    Trajectory
        ``info["engine"] == "mujoco"``.

    Raises
    ------
    MujocoNotInstalled
        ``mujoco`` is missing (an :class:`ImportError`).
    ValueError
        Bad arguments, or Coulomb friction with ``coulomb="raise"``.
    SimulationError
        Non-finite or runaway state, or a MuJoCo instability warning.
    """
    x0, dt, n, record_every, lim = _check_run(x0, t_final, dt, record_every, torque_limit)
    push = Push.coerce(push)
    xml = mjcf(params, timestep=dt, coulomb=coulomb)  # checks coulomb before the import
    mujoco = _import_mujoco()

    model = mujoco.MjModel.from_xml_string(xml)
    data = mujoco.MjData(model)
    data.qpos[:] = x0[:2]  # hinge axes about -y: joint angles are θp, θa
    data.qvel[:] = x0[2:]
    # MuJoCo resets the state silently (with a warning count) when it goes unstable
    wt = mujoco.mjtWarning
    bad = [data.warning[w] for w in (wt.mjWARN_BADQACC, wt.mjWARN_BADQPOS, wt.mjWARN_BADQVEL)]

    period = control_period(controller)
    reset_controller(controller)  # a stateful controller starts from its state0

    def torque(t: float, x: np.ndarray) -> float:
        if controller is None:
            return 0.0
        u = float(controller(t, x))
        return min(max(u, -lim), lim)

    keep = np.arange(0, n + 1, record_every)
    xs = np.empty((keep.size, 4))
    us = np.empty(keep.size)
    snap = 1e-9 * dt  # a window edge this close to a step boundary [s] is on it
    x = x0.copy()
    j = 0
    u = 0.0
    for k in range(n + 1):
        t = k * dt
        if k % period == 0:
            u = torque(t, x)
        if k % record_every == 0:
            xs[j] = x
            us[j] = u
            j += 1
        if k == n:
            break
        data.ctrl[0] = u
        if push is None:
            mujoco.mj_step(model, data)
        else:
            cuts = [t, *(e for e in (push.t_start, push.t_end) if t + snap < e < t + dt - snap),
                    t + dt]  # fmt: skip
            for a, b in zip(cuts[:-1], cuts[1:], strict=True):
                data.ctrl[1:3] = push.force(0.5 * (a + b))  # constant on the sub-step
                model.opt.timestep = b - a
                mujoco.mj_step(model, data)
            model.opt.timestep = dt
        x = np.concatenate([data.qpos, data.qvel])
        if bad[0].number or bad[1].number or bad[2].number:
            raise SimulationError("MuJoCo reports an unstable simulation", (k + 1) * dt, x)
        if not (abs(x[2]) <= RUNAWAY_RATE and abs(x[3]) <= RUNAWAY_RATE):  # also catches NaN
            raise SimulationError("runaway or non-finite state", (k + 1) * dt, x)
    info = {
        "engine": "mujoco",
        "mujoco_version": mujoco.__version__,
        "controller": repr(controller),
        "method": "mujoco-rk4",
        "dt": dt,
        "zoh": True,
        "push": None if push is None else [push.fx, push.fy, push.t_start, push.t_end],
        "torque_limit": None if torque_limit is None else lim,
        "record_every": record_every,
        "hinge_axis": list(HINGE_AXIS),
        "coulomb": coulomb,
    }
    if period > 1:
        info["control_period"] = period
    return Trajectory(t=keep * dt, x=xs, u=us, params=params, info=info)
