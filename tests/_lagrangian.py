"""An independent SymPy derivation of the Acrobot's equations of motion, for the tests only.

Written from the Lagrangian, not from the formulas of ``acrobot.dynamics``: link CoM
positions in the upright convention (θp from the upward vertical, CCW, θa relative), kinetic
energy of translation plus rotation about each CoM, potential energy ``m g y``, then
Euler–Lagrange. ``M`` is read off as the coefficients of ``q̈``, ``b`` as the rest.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
import sympy as sp


@lru_cache(maxsize=1)
def lagrangian_model():
    """Return numeric functions ``M(params9, q) -> (2,2)`` and ``b(params9, q, dq) -> (2,)``
    and ``com(params9, q) -> (2,)``, ``tip(params9, q) -> (2,)``."""
    t = sp.symbols("t")
    lp, la, lcp, lca, mp, ma, ip, ia, g = sp.symbols("lp la lcp lca mp ma Ip Ia g", real=True)
    th1 = sp.Function("th1")(t)
    th2 = sp.Function("th2")(t)
    # CoM of each link, y up, angles from the upward vertical, CCW positive
    r1 = sp.Matrix([-lcp * sp.sin(th1), lcp * sp.cos(th1)])
    elbow = sp.Matrix([-lp * sp.sin(th1), lp * sp.cos(th1)])
    r2 = elbow + sp.Matrix([-lca * sp.sin(th1 + th2), lca * sp.cos(th1 + th2)])
    tip = elbow + sp.Matrix([-la * sp.sin(th1 + th2), la * sp.cos(th1 + th2)])
    v1 = r1.diff(t)
    v2 = r2.diff(t)
    w1 = th1.diff(t)
    w2 = th1.diff(t) + th2.diff(t)
    kin = (mp * v1.dot(v1) + ma * v2.dot(v2) + ip * w1**2 + ia * w2**2) / 2
    pot = g * (mp * r1[1] + ma * r2[1])
    lag = kin - pot
    q = [th1, th2]
    eqs = [sp.diff(lag.diff(qi.diff(t)), t) - lag.diff(qi) for qi in q]
    a1, a2, d1, d2, x1, x2 = sp.symbols("a1 a2 d1 d2 x1 x2", real=True)
    subs = {
        th1.diff(t, 2): a1, th2.diff(t, 2): a2,
        th1.diff(t): d1, th2.diff(t): d2,
    }  # fmt: skip
    eqs = [e.subs(subs).subs({th1: x1, th2: x2}) for e in eqs]
    mm = sp.Matrix([[sp.expand(e).coeff(a) for a in (a1, a2)] for e in eqs])
    bb = sp.Matrix([e.subs({a1: 0, a2: 0}) for e in eqs])
    pars = (lp, la, lcp, lca, mp, ma, ip, ia, g)
    ms = mp + ma
    com = (mp * r1 + ma * r2) / ms
    com = com.subs({th1: x1, th2: x2})
    tipx = tip.subs({th1: x1, th2: x2})
    f_m = sp.lambdify((pars, (x1, x2)), mm, "numpy")
    f_b = sp.lambdify((pars, (x1, x2), (d1, d2)), bb, "numpy")
    f_c = sp.lambdify((pars, (x1, x2)), com, "numpy")
    f_t = sp.lambdify((pars, (x1, x2)), tipx, "numpy")

    def m_fn(p, q):
        return np.array(f_m(tuple(p), tuple(q)), dtype=float)

    def b_fn(p, q, dq):
        return np.array(f_b(tuple(p), tuple(q), tuple(dq)), dtype=float).ravel()

    def com_fn(p, q):
        return np.array(f_c(tuple(p), tuple(q)), dtype=float).ravel()

    def tip_fn(p, q):
        return np.array(f_t(tuple(p), tuple(q)), dtype=float).ravel()

    return m_fn, b_fn, com_fn, tip_fn
