"""Shared fixtures: the plants most tests run on, built once per session.

``AcrobotParams`` is frozen, so one instance serves every test.
"""

from __future__ import annotations

import pytest

from acrobot.criteria import ConvergenceCriterion
from acrobot.params import AcrobotParams


@pytest.fixture(scope="session")
def paper() -> AcrobotParams:
    """The paper's plant (:meth:`AcrobotParams.paper`)."""
    return AcrobotParams.paper()


@pytest.fixture(scope="session")
def spong_plant() -> AcrobotParams:
    """Spong's plant (:meth:`AcrobotParams.spong`)."""
    return AcrobotParams.spong()


@pytest.fixture(scope="session")
def realaigym_v1() -> AcrobotParams:
    """RealAIGym's plant of leaderboard v1 (:meth:`AcrobotParams.realaigym`)."""
    return AcrobotParams.realaigym("v1")


@pytest.fixture(scope="session")
def realaigym_v2() -> AcrobotParams:
    """RealAIGym's plant of leaderboards v2 and v3."""
    return AcrobotParams.realaigym("v2")


@pytest.fixture(scope="session")
def criterion() -> ConvergenceCriterion:
    """The default convergence criterion."""
    return ConvergenceCriterion()
