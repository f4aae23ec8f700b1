r"""Compiled closed-loop kernels: many RK4 runs at once, one per row.

The compiled engine of both :func:`acrobot.simulate` (``engine="compiled"``, one row) and
:func:`acrobot.batch.simulate_many` (many rows in parallel). It sits in the simulate/batch
layer below both: it imports the model and the controllers only, ``simulate`` imports it and
:mod:`acrobot.batch` imports ``simulate`` and it (so the dependencies point one way).

One row is exactly the scheme of :func:`acrobot.simulate.simulate` with ``method="rk4"``,
``zoh=True``, through the same compiled step, so that both give the same floating-point
results:

- sample times ``t_k = k dt`` (``np.arange(n + 1) * dt``), ``n = round(t_final / dt)``;
- the torque ``τk`` is evaluated once per step at ``(t_k, x_k)``, clipped to ``[-L, L]`` with
  ``L`` the tighter of the run's torque limit and the controller's own, and held over the
  step (zero-order hold);
- the push force at the tip is held over each step like the torque, on for the steps with
  ``t_start <= t_k < t_end`` (exact for a window on the step grid);
- ``x_{k+1}`` from ``x_k`` by the one RK4 step :func:`acrobot.integrate.rk4_hold_step` of
  eq. (1)–(3);
- a row whose new state fails :func:`acrobot.integrate.state_ok` (non-finite, or a joint rate
  above the runaway bound) stops there and is flagged; the others are unaffected.

Controllers with state, and a control period
--------------------------------------------
Every row carries its controller's state: a float64 vector ``state`` (shape (s,), empty for
a stateless controller), a copy of the controller's ``KernelSpec.state0`` at the start of
the row (:func:`initial_states`), passed to the controller at each of its updates and
updated by it in place, kept across the time blocks of :mod:`acrobot.batch.engine` (a long
run cut into several compiled calls hands each row's state on; only the run's last call
samples its final state) and set back to ``state0`` where a protocol resets the plant
(RealAIGym's global test, :mod:`acrobot.batch.realaigym`). ``run_rows`` returns the states
at the end as ``controller_state`` (N, s). The controller runs every ``period`` steps
(``KernelSpec.period``): its torque is computed at the samples ``k = 0, period, 2 period,
...`` (``k == k_next`` in :func:`~acrobot.kernels.row._sample`) and held in between (the
recording, the peak torque and the push are unaffected). A compiled kind's torque is
``f(data, t, θp, θa, θ̇p, θ̇a)`` for a stateless kind and ``f(data, state, t, θp, θa, θ̇p,
θ̇a)`` for a kind of :data:`STATEFUL_KINDS` (the user's kind 7, which passes the state on
only to a stateful user function); stateless controllers at period 1 do exactly the
operations they did before either existed. The contract a controller implements is
written at :mod:`acrobot.controllers.compiled`.

The kernels also track, without storing the trajectory, what the analysis needs: the last
sample index outside the convergence box of :class:`acrobot.criteria.ConvergenceCriterion`,
the largest applied ``|τa|`` and the range of the unwrapped elbow angle ``θa``.

Adding a controller kind
------------------------
A kind is declared in the controller's own module and registered in
:mod:`~acrobot.kernels.kinds`. (A user's own controller needs no kind:
:class:`~acrobot.controllers.Compiled`, below.) To add a built-in kind (say ``XXX``, a new
baseline):

1. in its module ``controllers/xxx.py``: ``KIND = Kind.XXX``, its packed data as a
   :class:`~acrobot.controllers.base.Layout` ``LAYOUT`` (field names and sizes; the offsets
   follow), the frozen class whose ``kernel_spec()`` returns
   ``KernelSpec(kind=KIND, data=LAYOUT.pack(...))``, and its compiled torque
   ``kernel(data, t, thp, tha, dthp, dtha) -> τa`` [N m] reading ``data`` through
   module-level constants from ``LAYOUT.offset``/``LAYOUT.span`` (it should call the
   controller's own compiled core so there is one source of its equations); a stateful kind
   takes the row's ``state`` after ``data`` and is listed in :data:`STATEFUL_KINDS`;
2. its member ``XXX = 8`` of :class:`~acrobot.controllers.base.Kind` (its lower-case name
   is its name in :data:`~acrobot.controllers.base.KIND_NAMES`);
3. in :mod:`~acrobot.kernels.kinds`: its module in the registry ``KIND_MODULES`` (from which
   :data:`CONTROL_KINDS` and ``LAYOUTS`` follow) and its branch ``elif kind == _XXX: return
   xxx.kernel(data, t, thp, tha, dthp, dtha)`` in :func:`_control`: numba cannot call
   through a Python dict of functions in nopython mode, so dispatch is an ``if``/``elif``
   chain, **the one place that lists the kinds**.

It then runs on every exact engine; under ``precision="fast"`` it runs on the exact kernel
too until it has a lane form (:mod:`acrobot.batch.simd.lanes`, a branch of
``batch/simd/block.py``'s ``_lanes_control`` and ``controller_lanes``, reading its data
through the same ``LAYOUT``, and its kind in ``SIMD_KINDS``). A kind whose torque does not
depend on ``t`` may be added to ``acrobot.batch.engine.TIME_INVARIANT_KINDS``.

``tests/test_batch.py`` checks that every registered kind dispatches through :func:`_control`
to its own function, and that every kind named in ``KIND_NAMES`` is registered. A controller
whose kind is not registered still runs, through the Python path (:func:`controller_spec`
returns None for it). The first call after an edit of any compiled source of the package
recompiles the kernel (a few seconds; :mod:`acrobot._jit` stamps the cache); later processes
load it from the numba cache.

The alternative design, one kernel generated per kind by a closure factory, compiles less
per kind but cannot be cached reliably by numba (closures are keyed by their pickled cells);
a single cached kernel costs one well-predicted branch per step on a loop-invariant kind.

A user's function (kind 7)
--------------------------
A :class:`~acrobot.controllers.Compiled` controller is a user's ``@numba.njit`` function,
unknown when the kernels were compiled. Kind 7 calls it through its native entry address,
carried as a number in the controller's packed ``data`` row (layout at
:func:`_ctrl_compiled`), with numba's own calling convention (:func:`_call_user`), so that

- the one cached kernel serves every user function: nothing of the engine is compiled for a
  new function, in this process or the next (the function itself compiles once, or comes
  from numba's cache next to the user's module with ``cache=True``);
- an exception raised in the function comes back as a status, not as an unwinding through
  the parallel kernel nor as a message printed by a C wrapper: the row gets a NaN torque and
  stops as diverged, the first failure's time and state are recorded in ``data``, and
  :func:`raise_failures` (called after each kernel) re-evaluates the function there in
  Python and raises one :class:`~acrobot.controllers.ControllerError` naming the
  controller; a non-finite torque likewise;
- a batch may mix any number of user functions with the built-in kinds.

Its cost is one indirect, not inlined, call per step: ``bench/bench_user.py`` measures a
user copy of LQR within a few per cent of the built-in LQR kind. numba's first-class
function types (``numba.types.FunctionType``) would be the same indirect call, but through
the C wrapper of the function (an exception there is printed, needs the GIL inside a
parallel region, and the torque returned is meaningless) and with the kernel typed on the
number of user functions; a kernel specialised per user function (closure factory) would
inline the call but compile the whole engine (about 25 s) for every new function and needs
a cache keyed by the user's code (see the benchmark's ``--cold``).

The package
-----------
:mod:`~acrobot.kernels.kinds` the controller kinds, their dispatch and packing;
:mod:`~acrobot.kernels.user` kind 7; :mod:`~acrobot.kernels.row` one row, the helpers the
package's other row kernels share (the box, the clip, the recording, :func:`_store` of a row's
outputs) and the parallel kernel; :mod:`~acrobot.kernels.run` the Python side, with the
argument packing every row kernel shares (:func:`kernel_rows`, :func:`step_args`) and the
unpacking of its per-row table (:func:`unpack_table`).
"""

from __future__ import annotations

# the compiled pieces of a row that the package's other row kernels (acrobot.batch.metrics,
# .perturbed, .realaigym) share, under public names
from ..controllers.compiled import KIND_COMPILED
from .kinds import (
    CONTROL_KINDS,
    KIND_PASSIVE,
    LAYOUTS,
    STATEFUL_KINDS,
    Packed,
    controller_spec,
    initial_states,
    pack_specs,
)
from .kinds import _control as control_torque
from .row import ROW_OUTPUTS
from .row import _batch_kernel as _batch_kernel
from .row import _clip as clip_torque
from .row import _inside as in_box
from .row import _nan_from as nan_fill_from
from .row import _put_state as put_state
from .row import _record as record_sample
from .row import _row as _row
from .row import _sample as sample_step
from .row import _store as store_row
from .row import _widen as widen_range
from .run import (
    SAMPLE_INDEX_OUTPUTS,
    KernelRows,
    empty_outputs,
    kernel_rows,
    run_rows,
    simulate_row,
    step_args,
    unpack_table,
    worker_threads,
)
from .spec import ControllerRow
from .user import raise_failures

__all__ = [
    "CONTROL_KINDS",
    "KIND_PASSIVE",
    "LAYOUTS",
    "STATEFUL_KINDS",
    "ControllerRow",
    "Packed",
    "initial_states",
    "KIND_COMPILED",
    "controller_spec",
    "raise_failures",
    "empty_outputs",
    "run_rows",
    "simulate_row",
    "pack_specs",
    "worker_threads",
    "KernelRows",
    "kernel_rows",
    "step_args",
    "unpack_table",
    "ROW_OUTPUTS",
    "SAMPLE_INDEX_OUTPUTS",
    "control_torque",
    "clip_torque",
    "in_box",
    "nan_fill_from",
    "put_state",
    "record_sample",
    "sample_step",
    "store_row",
    "widen_range",
]
