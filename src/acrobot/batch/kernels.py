"""Former home of the compiled closed-loop kernels, now :mod:`acrobot.kernels`.

They moved below :mod:`acrobot.simulate` so that ``simulate`` (which runs them for
``engine="compiled"``) no longer imports the ``batch`` package that imports ``simulate``.
This module re-exports them for the code that still imports them from here.
"""

from ..kernels import (
    CONTROL_KINDS,
    KIND_PASSIVE,
    _clip,
    _control,
    _inside,
    controller_spec,
    empty_outputs,
    run_rows,
    simulate_row,
)

__all__ = [
    "CONTROL_KINDS",
    "KIND_PASSIVE",
    "_clip",
    "_control",
    "_inside",
    "controller_spec",
    "empty_outputs",
    "run_rows",
    "simulate_row",
]
