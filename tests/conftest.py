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


# --------------------------------------------------------------- scheduling under xdist
# ``-n N`` alone (the README's ``pytest -q -n 2``) distributes by xdist's ``load``: runs of
# consecutive tests, so a module can be cut between the two workers, each of which then
# computes its module-scoped fixtures (a ``reproduce --quick`` run, a reference basin map, a
# database cluster, a browser). Here ``-n`` alone means ``--dist loadgroup`` instead: the
# tests that use a module-scoped fixture of their module are one group, run by one worker,
# and every other test is handed out on its own to the worker that is free, in the order
# of collection (no reordering by group size). An explicit ``--dist`` is left as given.

#: Tests started before all others: long, and of the same cost whatever ran before them
#: (the assembly check compiles the SIMD kernel afresh, without the cache).
START_FIRST = ("tests/test_simd.py::test_the_kernel_is_vectorised_in_the_assembly",)


@pytest.hookimpl(tryfirst=True)
def pytest_cmdline_main(config):
    opt = config.option
    if getattr(opt, "numprocesses", None) and getattr(opt, "dist", "no") == "no":
        if not getattr(opt, "distload", False):
            opt.dist = "loadgroup"
            opt.loadscopereorder = False


@pytest.hookimpl(optionalhook=True)
def pytest_configure_node(node):
    """Tell each worker that its tests' groups are wanted (the master decided above)."""
    node.workerinput["acrobot_loadgroup"] = node.config.getoption("dist") == "loadgroup"


def pytest_configure(config):
    workerinput = getattr(config, "workerinput", None)
    if workerinput is not None and workerinput.get("acrobot_loadgroup"):
        config.option.loadgroup = True  # what xdist sets for an explicit --dist loadgroup


@pytest.hookimpl(tryfirst=True)
def pytest_collection_modifyitems(config, items):
    """On an xdist worker of ``--dist loadgroup``: mark the tests that use a module-scoped
    fixture of their module as one group, and move :data:`START_FIRST` to the front (none of
    them uses such a fixture). Elsewhere nothing changes."""
    if not getattr(config.option, "loadgroup", False):
        return
    for item in items:
        info = getattr(item, "_fixtureinfo", None)
        if info is None:  # not a Python test function (none in this suite)
            continue
        for name in info.names_closure:
            defs = info.name2fixturedefs.get(name, ())
            if any(d.scope in ("module", "class", "package") for d in defs):
                item.add_marker(pytest.mark.xdist_group(item.nodeid.split("::")[0]))
                break
    first = [item for item in items if item.nodeid in START_FIRST]
    if first:
        rest = [item for item in items if item.nodeid not in START_FIRST]
        items[:] = first + rest
