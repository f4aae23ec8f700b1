"""One vocabulary for the Python API (issue 22, item 1), checked on every public signature.

Over every public function, class and method of the library (``inspect.signature``; the
command line and the report, which speak the command line's degrees, are not searched):

- the run's torque limit is called ``torque_limit``: no parameter ``limit``, ``max_torque``
  or ``tau_limit``;
- angles are in radians unless the name ends in ``_deg``: a parameter whose numpydoc entry
  gives degrees (``[deg]``, ``[deg/s]``, ``degrees``) must be named ``..._deg``, and one named
  ``..._deg`` must say degrees;
- one name per quantity: the velocity pairs are ``rates`` (not ``velocities``, ``slices``),
  many states ``x0s`` (``x0`` is one state, shape (4,)).

No exception is left for the engine modules (``Saturated``, ``SpongSwingUp``, ``KernelSpec``,
``ControllerRow`` and the planner say ``torque_limit`` too). A family's values are not
parameters: ``spong``'s and ``mpc``'s own clip keeps the value name ``limit`` that the design
files store (``values["limit"]``), mapped to ``torque_limit`` where the controller is built.
"""

from __future__ import annotations

import importlib
import inspect
import pkgutil
import re

import acrobot

#: The command line and the report: degrees and deg/s by design (their own rules).
ABOVE = ("acrobot.cli", "acrobot.paper")

#: Names meaning the run's torque limit that are not ``torque_limit``.
TORQUE_LIMIT_ALIASES = {"limit", "max_torque", "tau_limit"}

#: Other names of a quantity that has one name (``rates``, ``x0s``).
RENAMED = {"velocities": "rates", "slices": "rates"}

#: Result fields that are measurements, not the run's limit: the peak torque used (as
#: RealAIGym's ``max_tau`` criterion), kept by the names the design files and reports use.
MEASURED = {
    ("acrobot.analysis.tune.objective.Score", "max_torque"),
    ("acrobot.analysis.tune.result.TuneResult", "max_torque"),
}

#: Plot helpers draw labelled axes in degrees (allowed by the rule: degrees at the command
#: line and in labelled plot axes); their data arguments are not checked for units.
PLOTS = ("acrobot.viz",)

#: Parameters in degrees without ``_deg`` in the name, outside the engine modules: none
#: (``DenominatorStudy.min_grid``, ``min_refined`` and ``max`` were listed here: magnitudes
#: documented in one entry with their places in degrees; their entries are their own now).
DEGREE_EXCEPTIONS: set[tuple[str, str]] = set()

#: Types of parameters that hold other things (descriptions, datasets, labels), whose
#: entries may mention the degrees of what they hold.
_CONTAINERS = re.compile(r"dict|mapping|Dataset|\bstr\b|bool|callable", re.IGNORECASE)

_DEGREES = re.compile(r"\[deg(/s)?\]|\bdegrees\b|\[°(/s)?\]|°/s")


def _modules():
    for m in pkgutil.walk_packages(acrobot.__path__, "acrobot."):
        if m.name.startswith(ABOVE) or any(p.startswith("_") for p in m.name.split(".")[1:]):
            continue
        try:
            yield importlib.import_module(m.name)
        except ImportError:  # an optional dependency that is not installed
            continue


def _public_callables():
    """``(qualified name, callable)`` of every public function, class and public method
    defined in the package (each once, under the module that defines it)."""
    seen = set()
    for mod in _modules():
        names = getattr(mod, "__all__", None)
        if names is None:
            names = [n for n in vars(mod) if not n.startswith("_")]
        for name in names:
            obj = getattr(mod, name, None)
            if not (inspect.isfunction(obj) or inspect.isclass(obj)):
                continue
            if getattr(obj, "__module__", "") != mod.__name__ or id(obj) in seen:
                continue
            seen.add(id(obj))
            qual = f"{mod.__name__}.{name}"
            yield qual, obj
            if inspect.isclass(obj):
                for mname, meth in vars(obj).items():
                    if mname.startswith("_") or not inspect.isfunction(meth):
                        continue
                    yield f"{qual}.{mname}", meth


def _parameters(obj) -> list[str]:
    try:
        sig = inspect.signature(obj)
    except (TypeError, ValueError):
        return []
    return [p for p in sig.parameters if p not in ("self", "cls")]


def _documented_units(obj) -> dict[str, tuple[str, str]]:
    """Parameter name -> its numpydoc (type, description) (``a, b : type`` entries split)."""
    doc = inspect.getdoc(obj.__init__ if inspect.isclass(obj) else obj) or ""
    if inspect.isclass(obj):
        doc = (inspect.getdoc(obj) or "") + "\n" + doc
    out: dict[str, tuple[str, str]] = {}
    lines = doc.splitlines()
    in_params, current = False, []
    for i, line in enumerate(lines):
        if (
            line.strip() in ("Parameters", "Attributes")
            and i + 1 < len(lines)
            and set(lines[i + 1].strip()) == {"-"}
        ):
            in_params, current = True, []
            continue
        if not in_params:
            continue
        if line and not line.startswith(" ") and set(line.strip()) == {"-"}:
            continue
        m = re.match(r"^([A-Za-z_][\w, ]*?)\s*:\s*(.*)$", line)
        if m and not line.startswith(" "):
            current = [n.strip() for n in m.group(1).split(",")]
            for n in current:
                out[n] = (m.group(2), "")
        elif line.startswith(" ") and current:
            for n in current:
                out[n] = (out[n][0], out[n][1] + " " + line.strip())
        elif not line.strip():
            continue
        else:  # the next section
            in_params, current = False, []
    return out


def test_the_public_api_is_found():
    names = {q for q, _ in _public_callables()}
    for expected in (
        "acrobot.simulate.simulate",
        "acrobot.analysis.basin.basin_map",
        "acrobot.analysis.compare.compare_grid",
        "acrobot.analysis.tune.search.tune_design",
        "acrobot.analysis.almost_global.verify_design",
        "acrobot.gym.BalanceEnv",
        "acrobot.analysis.realaigym.scoring.criteria",
    ):
        assert expected in names
    assert len(names) > 200


def test_the_run_s_torque_limit_is_called_torque_limit():
    bad, stale = [], set(MEASURED)
    for qual, obj in _public_callables():
        for p in _parameters(obj):
            if p in TORQUE_LIMIT_ALIASES:
                if (qual, p) in MEASURED:
                    stale.discard((qual, p))
                    continue
                bad.append(f"{qual}({p})")
    assert bad == [], "use torque_limit: " + ", ".join(bad)
    assert stale == set(), f"exceptions that no longer occur (remove them): {sorted(stale)}"


def test_angles_are_in_radians_unless_the_name_says_deg():
    in_degrees, mislabelled, stale = [], [], set(DEGREE_EXCEPTIONS)
    for qual, obj in _public_callables():
        if qual.startswith(PLOTS):
            continue
        docs = _documented_units(obj)
        for p in _parameters(obj):
            kind, text = docs.get(p, ("", ""))
            says_deg = bool(_DEGREES.search(kind + " " + text))
            named_deg = p.endswith("_deg")
            if says_deg and not named_deg and not _CONTAINERS.search(kind):
                if (qual, p) in DEGREE_EXCEPTIONS:
                    stale.discard((qual, p))
                else:
                    in_degrees.append(f"{qual}({p}): {text[:70]}")
            if named_deg and text and not says_deg:
                mislabelled.append(f"{qual}({p}): {text[:70]}")
    assert in_degrees == [], "degrees without _deg in the name:\n" + "\n".join(in_degrees)
    assert mislabelled == [], "named _deg, documented otherwise:\n" + "\n".join(mislabelled)
    assert stale == set(), f"exceptions that no longer occur (remove them): {sorted(stale)}"


def test_one_name_for_the_velocity_pairs_and_many_states():
    bad = []
    for qual, obj in _public_callables():
        sig_params = _parameters(obj)
        docs = _documented_units(obj)
        for p in sig_params:
            if p in RENAMED:
                bad.append(f"{qual}({p}): call it {RENAMED[p]}")
            entry = " ".join(docs.get(p, ("", "")))
            if p == "x0" and "(N, 4)" in entry.replace("(n, 4)", "(N, 4)"):
                bad.append(f"{qual}(x0): many states are x0s")
    assert bad == [], "\n".join(bad)


def test_the_plant_comes_first():
    """``params`` before the controller(s) wherever both are taken, e.g.
    ``compare_grid(params, controllers, ...)`` as ``simulate(params, controller, ...)``."""
    bad = []
    for qual, obj in _public_callables():
        ps = _parameters(obj)
        for ctrl in ("controller", "controllers"):
            if "params" in ps and ctrl in ps and ps.index(ctrl) < ps.index("params"):
                bad.append(f"{qual}({', '.join(ps[:3])}, ...)")
    assert bad == [], "the plant first: " + ", ".join(bad)


def test_one_name_for_the_recorded_time_axis():
    """``simulate_many``'s recording is named as ``simulate``'s trajectory: ``t`` [s] with
    ``x`` and ``u`` (``BatchResult.t_rec`` was renamed ``t``), and holds the same times."""
    import dataclasses

    import numpy as np

    from acrobot.batch import BatchResult, simulate_many
    from acrobot.params import AcrobotParams
    from acrobot.simulate import Trajectory, simulate

    batch = {f.name for f in dataclasses.fields(BatchResult)}
    traj = {f.name for f in dataclasses.fields(Trajectory)}
    assert {"t", "x", "u"} <= batch & traj and "t_rec" not in batch
    p, x0 = AcrobotParams.paper(), np.array([0.1, 0.0, 0.0, 0.0])
    res = simulate_many(p, None, x0[None], 0.05, record_every=5)
    tr = simulate(p, None, x0, 0.05, method="rk4")
    np.testing.assert_array_equal(res.t, tr.t[::5])
    np.testing.assert_allclose(res.x[0], tr.x[::5], rtol=0, atol=1e-10)
    assert simulate_many(p, None, x0[None], 0.05).t is None  # nothing recorded
