"""The convergence criterion, clause by clause (every basin fraction of the project rests on it).

Each test pins one clause of :mod:`acrobot.criteria`'s documented box and settle rule, so
that a planted mistake in it fails here (``bench/mutation.py criteria``): each of the four
components checked against its own bound, the angle wrap, the strict bounds, the hold
measured with its 1e-12 s slack, the settle time as the first sample of the final run inside.
"""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

import acrobot.criteria as criteria_module
from acrobot.criteria import ConvergenceCriterion

#: An angle bound whose wrap is exact in binary (2^-5 rad), so that a state on the bound is
#: on it to the bit.
EXACT_TOL = 2.0**-5


def _box(**kw: float) -> ConvergenceCriterion:
    return ConvergenceCriterion(**kw)


def test_defaults_are_the_documented_criterion() -> None:
    doc = criteria_module.__doc__
    angle = float(re.search(r"\|θa\| < ([\d.]+)°", doc).group(1))
    rate = float(re.search(r"\|θ̇a\| < ([\d.]+) rad/s", doc).group(1))
    hold = float(re.search(r"hold = ([\d.]+) s", doc).group(1))
    c = ConvergenceCriterion()
    assert (c.angle_tol_deg, c.rate_tol, c.hold) == (angle, rate, hold)
    assert c.angle_tol == pytest.approx(angle * math.pi / 180, rel=1e-15)


@pytest.mark.parametrize("name", ["angle_tol_deg", "rate_tol", "hold"])
@pytest.mark.parametrize("bad", [0.0, -1.0, math.inf, -math.inf, math.nan])
def test_each_bound_must_be_positive_and_finite(name: str, bad: float) -> None:
    with pytest.raises(ValueError, match=name):
        ConvergenceCriterion(**{name: bad})


@pytest.mark.parametrize("name", ["angle_tol_deg", "rate_tol", "hold"])
def test_a_bound_below_one_is_accepted_and_stored_as_float(name: str) -> None:
    c = ConvergenceCriterion(**{name: 0.5})
    assert getattr(c, name) == 0.5 and isinstance(getattr(c, name), float)


@pytest.mark.parametrize("k", range(4))
def test_each_component_is_checked_against_its_own_bound(k: int) -> None:
    """A state is inside only when all four components are: each one alone, just outside its
    bound (angles 1.5 x their bound, rates 1.5 x theirs), puts it outside; just inside, not."""
    c = _box(angle_tol_deg=2.0, rate_tol=0.05)
    bound = [c.angle_tol, c.angle_tol, c.rate_tol, c.rate_tol][k]
    for sign in (1.0, -1.0):
        x = np.zeros(4)
        x[k] = sign * 1.5 * bound
        assert not c.inside(x)
        x[k] = sign * 0.5 * bound
        assert c.inside(x)


def test_rates_are_not_read_as_angles_nor_angles_as_rates() -> None:
    """A rate between the angle bound (2° = 0.035 rad) and the rate bound (0.05 rad/s) is
    inside; an angle between them is not (each slice reads its own components)."""
    c = ConvergenceCriterion()
    assert c.angle_tol < 0.04 < c.rate_tol
    for k in (2, 3):
        x = np.zeros(4)
        x[k] = 0.04
        assert c.inside(x)
    for k in (0, 1):
        x = np.zeros(4)
        x[k] = 0.04
        assert not c.inside(x)


def test_angles_are_wrapped_to_the_nearest_upright() -> None:
    c = ConvergenceCriterion()
    d = 0.5 * c.angle_tol
    for turns in (-2, -1, 1, 3):
        assert c.inside([2 * math.pi * turns + d, -2 * math.pi * turns - d, 0.0, 0.0])
    assert not c.inside([math.pi, 0.0, 0.0, 0.0])  # hanging
    assert not c.inside([0.0, math.pi + d, 0.0, 0.0])


@pytest.mark.parametrize("k", range(4))
def test_the_bounds_are_strict(k: int) -> None:
    c = _box(angle_tol_deg=math.degrees(EXACT_TOL), rate_tol=EXACT_TOL)
    assert c.angle_tol == EXACT_TOL  # the state below is on the bound to the bit
    x = np.zeros(4)
    x[k] = EXACT_TOL
    assert not c.inside(x)
    x[k] = EXACT_TOL - 2.0**-50  # below by 2 ulp of π, which the wrap keeps exactly
    assert c.inside(x)


def test_inside_keeps_the_leading_shape() -> None:
    c = ConvergenceCriterion()
    one = c.inside(np.zeros(4))
    assert np.shape(one) == () and bool(one)
    many = c.inside(np.zeros((3, 2, 4)))
    assert many.shape == (3, 2) and many.all()
    rows = np.zeros((2, 4))
    rows[1, 3] = 1.0
    assert c.inside(rows).tolist() == [True, False]


def _run(flags: list[bool], dt: float = 0.125, t0: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """Samples every ``dt`` from ``t0``, inside the box where ``flags`` is True (1 rad off
    otherwise)."""
    t = t0 + dt * np.arange(len(flags))
    x = np.zeros((len(flags), 4))
    x[~np.asarray(flags, dtype=bool), 0] = 1.0
    return t, x


def test_an_empty_record_does_not_converge() -> None:
    converged, settle = ConvergenceCriterion().evaluate(np.zeros(0), np.zeros((0, 4)))
    assert converged is False and math.isnan(settle)


def test_a_record_that_ends_outside_does_not_converge() -> None:
    t, x = _run([True] * 30 + [False])
    converged, settle = _box(hold=0.5).evaluate(t, x)
    assert converged is False and math.isnan(settle)


def test_settle_time_is_the_first_sample_of_the_final_run_inside() -> None:
    flags = [False, False, True, False, True, True, True, True, True, True]
    t, x = _run(flags)
    converged, settle = _box(hold=0.5).evaluate(t, x)
    assert converged is True
    assert settle == t[4]  # after the last outside sample (3), not the first (0) nor (1)


def test_settle_time_after_a_single_outside_sample() -> None:
    t, x = _run([False] + [True] * 8, t0=1.0)
    assert _box(hold=0.5).evaluate(t, x) == (True, t[1])


def test_a_record_inside_throughout_settles_at_its_first_sample() -> None:
    t, x = _run([True] * 9, t0=1.0)
    assert _box(hold=0.5).evaluate(t, x) == (True, 1.0)


def test_the_hold_is_measured_from_the_settle_time_to_the_last_sample() -> None:
    """Inside over exactly ``hold`` converges; one sample less does not; the run's start
    time does not count (records that do not start at 0)."""
    c = _box(hold=0.5)
    t, x = _run([True] * 5, t0=10.0)  # 0.5 s inside, from t = 10
    assert c.evaluate(t, x) == (True, 10.0)
    t, x = _run([True] * 4, t0=10.0)  # 0.375 s
    converged, settle = c.evaluate(t, x)
    assert converged is False and math.isnan(settle)
    t, x = _run([False, True, False, True, True, True, True], t0=10.0)  # 0.375 s after settle
    assert c.evaluate(t, x)[0] is False


def test_the_hold_has_a_slack_of_1e_12_s_and_no_more() -> None:
    hold = 2.0
    c = _box(hold=hold)
    t = np.array([0.0, hold - 1e-12])
    assert c.evaluate(t, np.zeros((2, 4)))[0] is True
    t = np.array([0.0, hold - 1e-9])
    assert c.evaluate(t, np.zeros((2, 4)))[0] is False
    t = np.array([0.0, hold - 0.25])
    assert c.evaluate(t, np.zeros((2, 4)))[0] is False


def test_the_last_samples_decide_not_the_second_nor_the_second_to_last() -> None:
    """With a hold shorter than the slack, one final sample inside converges, whatever the
    samples before it (an outside sample at index 1 or at −2 does not matter)."""
    c = _box(hold=1e-13)
    t, x = _run([True])
    assert c.evaluate(t, x) == (True, 0.0)
    for flags in ([True, False, True, True], [True, True, False, True]):
        t, x = _run(flags)
        assert c.evaluate(t, x) == (True, t[-1] if not flags[-2] else t[2])


def test_describe_states_the_bounds() -> None:
    text = _box(angle_tol_deg=3.0, rate_tol=0.25, hold=1.5).describe()
    assert "< 3°" in text and "< 0.25 rad/s" in text and "last 1.5 s" in text
