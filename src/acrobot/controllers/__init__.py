"""Controllers: callables ``ctrl(t, x) -> τa`` [N m] made from frozen parameter objects."""

from .base import Controller, KernelSpec, Sampled, Saturated
from .com_sip import PAPER_GAINS, VARIANTS, ComSip
from .compiled import Compiled, ControllerError, compiled_family, resolve
from .energy import EnergyLQR, gain_bounds
from .lqr import LQR, lqr_gain
from .mpc import MPC
from .pfl import NonCollocatedPFL
from .registry import (
    COMSIP_NAMES,
    CONTROLLER_NAMES,
    FAMILIES,
    Family,
    Parameter,
    describe_controller,
    family,
    family_of,
    make_controller,
    register,
)
from .spong import SpongSwingUp
from .switching import ComSipThenLQR

__all__ = [
    "Controller",
    "KernelSpec",
    "Saturated",
    "Sampled",
    "Compiled",
    "ControllerError",
    "compiled_family",
    "resolve",
    "ComSip",
    "VARIANTS",
    "PAPER_GAINS",
    "LQR",
    "lqr_gain",
    "MPC",
    "SpongSwingUp",
    "NonCollocatedPFL",
    "ComSipThenLQR",
    "CONTROLLER_NAMES",
    "COMSIP_NAMES",
    "make_controller",
    "EnergyLQR",
    "gain_bounds",
    "FAMILIES",
    "Family",
    "Parameter",
    "family",
    "family_of",
    "describe_controller",
    "register",
]
