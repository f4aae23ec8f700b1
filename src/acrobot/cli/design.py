"""``acrobot design``: what a design file holds, and how two differ.

- ``show FILE``: a readable table of the design (:func:`acrobot.design.load`): family and
  options, every parameter value with its unit and meaning, the plant (and the preset it
  equals), the torque limit, what it was found for (design set, run, criterion, search) and
  its scores;
- ``diff A B``: the entries in which two designs differ, side by side (every other entry is
  equal).

Both read the files strictly (a file missing a value is refused, one line, exit 2).
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Mapping
from typing import Any

__all__ = ["register", "run", "rows"]

#: Units of the entries of ``found_for`` that the search writes without one in their name.
_UNITS = {"t_final": "s", "dt": "s"}
#: Names of the criterion's entries in files written before they were named.
_CRITERION = ("angle_tol_deg", "rate_tol_rad_s", "hold_s")


def register(subparsers: Any) -> argparse.ArgumentParser:
    """Add the ``design`` parser to ``subparsers`` and return it."""
    p = subparsers.add_parser(
        "design",
        help="show a design file as a table, or the differences of two",
        description="What a design file (acrobot.design, written by tune --write-design) "
        "holds: family, values, plant, torque limit, provenance and scores.",
        epilog="Examples: acrobot design show designs/paper/comsip_then_lqr_500.json; "
        "acrobot design diff designs/paper/spong_500.json designs/paper/spong_300.json",
    )
    sub = p.add_subparsers(dest="action", metavar="ACTION", required=True)
    s = sub.add_parser("show", help="a design as a table",
                       description="A design file as a table: family, every value with its "
                       "unit, plant, torque limit, what it was found for, its scores.")  # fmt: skip
    s.add_argument("file", metavar="FILE.json", help="a design file")
    d = sub.add_parser("diff", help="the entries in which two designs differ",
                       description="The entries (values, options, plant, torque limit, "
                       "provenance, scores) in which two design files differ, side by "
                       "side.")  # fmt: skip
    d.add_argument("a", metavar="A.json", help="a design file")
    d.add_argument("b", metavar="B.json", help="another design file")
    return p


def _fmt(v: Any) -> str:
    if isinstance(v, bool) or v is None:
        return "none" if v is None else str(v).lower()
    if isinstance(v, float):
        return "inf" if math.isinf(v) else f"{v:.6g}"
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_fmt(x) for x in v) + "]"
    return str(v)


def _flat(prefix: str, obj: Any) -> list[tuple[str, str]]:
    """``(dotted key, text)`` of every leaf of a JSON-like object."""
    if isinstance(obj, Mapping):
        out: list[tuple[str, str]] = []
        for k, v in obj.items():
            out += _flat(f"{prefix}.{k}" if prefix else str(k), v)
        return out
    if isinstance(obj, (list, tuple)) and obj and isinstance(obj[0], Mapping):
        return [(prefix, f"{len(obj)} rows (in the file)")]  # e.g. the re-scored candidates
    return [(prefix, _fmt(obj))]


def rows(d: Any, docs: bool = True) -> list[tuple[str, str, str]]:
    """``(section, entry, value)`` rows of design ``d`` (an :class:`acrobot.design.Design`),
    units beside the values (and, with ``docs``, each parameter's meaning)."""
    from ..controllers.registry import family
    from ..params import PRESETS, AcrobotParams

    fam = family(d.family)
    opts = ", ".join(f"{k} = {v}" for k, v in d.options.items())
    out = [("design", "family", d.family + (f" ({opts})" if opts else ""))]
    lim = "none" if d.torque_limit is None else f"{d.torque_limit:g} N m"
    out.append(("design", "torque limit", lim))
    for p in fam.parameters:
        unit = f" {p.unit}" if p.unit else ""
        doc = f"  ({p.doc})" if p.doc and docs else ""
        out.append(("values", p.name, f"{d.values[p.name]:.6g}{unit}{doc}"))
    same = [n for n in PRESETS if AcrobotParams.preset(n) == d.params]
    units = {"lp": "m", "la": "m", "lcp": "m", "lca": "m", "mp": "kg", "ma": "kg",
             "Ip": "kg m²", "Ia": "kg m²", "g": "m/s²", "damping_p": "N m s",
             "damping_a": "N m s", "coulomb_p": "N m", "coulomb_a": "N m"}  # fmt: skip
    out.append(("plant", "preset", ", ".join(same) if same else "none (its own values)"))
    for k, v in d.params.to_dict().items():
        out.append(("plant", k, f"{v:g} {units.get(k, '')}".rstrip()))
    found = dict(d.found_for)
    crit = found.get("criterion")
    if isinstance(crit, (list, tuple)) and len(crit) == len(_CRITERION):
        found["criterion"] = dict(zip(_CRITERION, crit, strict=True))  # older files
    ds = found.get("design_set")
    if isinstance(ds, Mapping) and ds.get("kind") == "torus" and "angles" not in ds:
        n = ds.get("n")  # older files: the grid's ranges were recorded though unused
        ds = {k: v for k, v in ds.items() if k not in ("thp", "tha", "seed")}
        found["design_set"] = {**ds, "angles": f"θp, θa: {n} points each from -180° "
                               "(180° excluded)"}  # fmt: skip
    sel = found.get("selection")
    if isinstance(sel, Mapping) and isinstance(sel.get("candidates"), list):
        chosen = [c.get("trial") for c in sel["candidates"] if c.get("chosen")]
        found["selection"] = {**sel, "chosen trial": chosen[0] if chosen else "none"}
    for k, v in _flat("", found):
        unit = _UNITS.get(k, "")
        out.append(("found for", k, f"{v} {unit}".rstrip()))
    for k, v in _flat("", dict(d.scores)):
        unit = {"mean_settle": "s", "max_torque": "N m"}.get(k, "")
        out.append(("scores", k, f"{v} {unit}".rstrip()))
    return out


def _lines(table: list[tuple[str, ...]], header: tuple[str, ...]) -> list[str]:
    widths = [max(len(r[i]) for r in [header, *table]) for i in range(len(header) - 1)]
    fmt = "  ".join(f"{{:<{w}}}" for w in widths) + "  {}"
    return [fmt.format(*header), *(fmt.format(*r) for r in table)]


def run(args: argparse.Namespace) -> int:
    """Print the table (``show``) or the differences (``diff``). Returns 0."""
    from ..design import load

    if args.action == "show":
        d = load(args.file)
        print(f"acrobot design: {args.file}")
        for line in _lines(rows(d), ("section", "entry", "value")):  # type: ignore[arg-type]
            print("  " + line)
        return 0
    a, b = load(args.a), load(args.b)
    ra = {(s, k): v for s, k, v in rows(a, docs=False)}
    rb = {(s, k): v for s, k, v in rows(b, docs=False)}
    keys = list(ra) + [k for k in rb if k not in ra]
    diff = [(s, k, ra.get((s, k), "-"), rb.get((s, k), "-")) for s, k in keys
            if ra.get((s, k)) != rb.get((s, k))]  # fmt: skip
    print(f"acrobot design: A = {args.a}, B = {args.b}: {len(diff)} of {len(keys)} entries "
          "differ")  # fmt: skip
    if diff:
        for line in _lines(diff, ("section", "entry", "A", "B")):  # type: ignore[arg-type]
            print("  " + line)
    return 0
