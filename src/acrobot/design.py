"""Design files: a controller found by a search, with what it was found for and its scores.

A *design* is a controller family (:data:`acrobot.controllers.registry.FAMILIES`), a value for
every one of its parameters, its options, the plant it was designed on, and the torque limit
it was designed under (saturation in the loop). It also records what it was found for (the
design set, run and criterion, the search) and what it achieved (its scores), so that a design
file is a complete, citable result. :func:`load` returns a :class:`Design`, whose
:attr:`Design.controller` is accepted wherever a controller is.

File format: JSON, ``{"format": "acrobot-design/1", "family", "values", "options", "plant",
"torque_limit", "found_for", "scores"}``; ``torque_limit`` is a number [N m] or ``null`` for
none, ``plant`` the fields of :class:`~acrobot.params.AcrobotParams`. A design file is a
result, so it is read strictly: unknown keys are refused (a typo cannot drop a setting), and a
value, option or plant field it lacks is an error, never a family default (defaults belong to
families, not to saved designs); ``torque_limit`` must be present (``null`` for none). The
format is also given as a JSON Schema, ``acrobot/design.schema.json`` (package data,
:data:`SCHEMA`), which :func:`load` checks a file against before reading it (the schema cannot
say which parameters a family has: that check stays in :meth:`Design.from_dict`).
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any

from .controllers.base import Controller, Saturated
from .controllers.registry import family as _family
from .params import ALL_FIELDS, AcrobotParams

__all__ = ["FORMAT", "SCHEMA", "Design", "load", "save", "schema"]

#: The ``format`` tag of a design file.
FORMAT = "acrobot-design/1"
#: File name of the JSON Schema of a design file, beside this module (package data).
SCHEMA = "design.schema.json"
_KEYS = ("format", "family", "values", "options", "plant", "torque_limit", "found_for", "scores")


@dataclass(frozen=True)
class Design:
    """A controller design (module docstring).

    Parameters
    ----------
    family : str
        Registry name of the controller family.
    values : dict of str to float
        Every parameter of the family (missing ones take their defaults).
    params : AcrobotParams
        Plant it was designed on (and the model inside the controller).
    torque_limit : float or None
        Symmetric torque limit [N m] it was designed under; None for none.
    options : dict of str to str
        The family's options (e.g. ``variant``).
    found_for : dict
        What it was found for: design set, run, criterion, search (free-form, JSON-able).
    scores : dict
        What it achieved (free-form, JSON-able).
    """

    family: str
    values: Mapping[str, float]
    params: AcrobotParams
    torque_limit: float | None = None
    options: Mapping[str, str] = field(default_factory=dict)
    found_for: Mapping[str, Any] = field(default_factory=dict)
    scores: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        fam = _family(self.family)
        if not isinstance(self.params, AcrobotParams):
            raise ValueError(f"params must be AcrobotParams, got {self.params!r}")
        given = dict(self.values)
        tp = fam.torque_parameter  # the family's own clip follows the design's limit
        if tp is not None and tp not in given and self.torque_limit is not None:
            given[tp] = float(self.torque_limit)
        object.__setattr__(self, "values", fam.values(given, self.params))
        object.__setattr__(self, "options", fam.check_options(dict(self.options)))
        if self.torque_limit is not None:
            lim = float(self.torque_limit)
            if not (lim > 0 and not math.isnan(lim)):
                raise ValueError(f"torque limit must be positive, got {self.torque_limit}")
            object.__setattr__(self, "torque_limit", None if math.isinf(lim) else lim)

    @cached_property
    def controller(self) -> Controller:
        """The controller, saturated at :attr:`torque_limit` if there is one."""
        ctrl = self.unclipped
        return ctrl if self.torque_limit is None else Saturated(ctrl, self.torque_limit)

    @cached_property
    def unclipped(self) -> Controller:
        """The controller without the saturation at :attr:`torque_limit` (for a caller that
        applies the same limit itself); its family's own clip, if it has one, is
        ``min(value, torque_limit)`` (:meth:`~acrobot.controllers.family.Family.run_values`)."""
        return self.controller_under(self.torque_limit)

    def controller_under(self, torque_limit: float | None) -> Controller:
        """The controller, not saturated, for runs under ``torque_limit`` [N m] (e.g. an
        override of :attr:`torque_limit`): the family's own clip is
        ``min(value, torque_limit)``, so that it never clips a run below the caller's
        limit unless the design's value is lower."""
        fam = _family(self.family)
        return fam.build(self.params, self.values, torque_limit=torque_limit, **self.options)

    @property
    def vector(self):
        """The parameter vector in the family's order, shape (n,)."""
        return _family(self.family).vector(self.values, self.params)

    def to_dict(self) -> dict[str, Any]:
        """The JSON-able content of the design file."""
        return {
            "format": FORMAT,
            "family": self.family,
            "values": dict(self.values),
            "options": dict(self.options),
            "plant": self.params.to_dict(),
            "torque_limit": self.torque_limit,
            "found_for": _jsonable(self.found_for),
            "scores": _jsonable(self.scores),
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], source: str = "mapping") -> Design:
        """A design from the content of a design file; errors name ``source``."""
        if not isinstance(data, Mapping):
            raise ValueError(f"{source}: a design file holds a JSON object")
        unknown = sorted(set(data) - set(_KEYS))
        if unknown:
            raise ValueError(f"{source}: unknown key(s) {', '.join(unknown)}")
        if data.get("format") != FORMAT:
            raise ValueError(f"{source}: not a design file (format must be {FORMAT!r})")
        missing = [k for k in ("family", "values", "plant", "torque_limit") if k not in data]
        if missing:
            raise ValueError(f"{source}: missing {', '.join(missing)}")
        try:
            _check_complete(data, source)
            plant = AcrobotParams.from_dict(dict(data["plant"]), source=f"{source}: plant")
            return cls(
                family=str(data["family"]),
                values=dict(data["values"]),
                params=plant,
                torque_limit=data.get("torque_limit"),
                options=dict(data.get("options") or {}),
                found_for=dict(data.get("found_for") or {}),
                scores=dict(data.get("scores") or {}),
            )
        except (TypeError, ValueError) as e:
            msg = str(e)
            raise ValueError(msg if msg.startswith(source) else f"{source}: {msg}") from None


def _check_complete(data: Mapping[str, Any], source: str) -> None:
    """Every parameter and option of the family is in the file (none taken from defaults)."""
    fam = _family(str(data["family"]))
    values, options = data["values"], data.get("options") or {}
    if not isinstance(values, Mapping) or not isinstance(options, Mapping):
        raise ValueError("values and options are JSON objects")
    lacking = [n for n in fam.names if n not in values]
    if lacking:
        raise ValueError(
            f"values lack {', '.join(lacking)} (a {fam.name} design gives every one of "
            f"{', '.join(fam.names)}; a saved design takes no defaults)"
        )
    lacking = [n for n in fam.options if n not in options]
    if lacking:
        raise ValueError(f"options lack {', '.join(lacking)} (a {fam.name} design gives each)")
    plant = data["plant"]
    lacking = [n for n in ALL_FIELDS if isinstance(plant, Mapping) and n not in plant]
    if lacking:
        raise ValueError(f"plant lacks {', '.join(lacking)} (a saved design gives every field)")
    nulls = [n for n in fam.names if values[n] is None]
    if nulls:
        raise ValueError(f"values {', '.join(nulls)} are null (not finite when saved?)")


def _jsonable(obj: Any) -> Any:
    """Numbers, lists and dicts as plain JSON types (NumPy scalars and arrays included);
    non-finite floats as None."""
    if isinstance(obj, Mapping):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if hasattr(obj, "tolist"):
        return _jsonable(obj.tolist())
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def schema() -> dict[str, Any]:
    """The JSON Schema of a design file (:data:`SCHEMA`, draft 2020-12), as a dict."""
    from importlib.resources import files

    return json.loads(files("acrobot").joinpath(SCHEMA).read_text(encoding="utf-8"))


def _check_schema(data: Any, source: str) -> None:
    """Validate ``data`` against :func:`schema`; a ValueError naming ``source`` and the
    first offending place (``plant.mp``, ``values.Kpt``, ...)."""
    import jsonschema

    validator = jsonschema.Draft202012Validator(schema())
    err = jsonschema.exceptions.best_match(validator.iter_errors(data))
    if err is None:
        return
    where = ".".join(str(p) for p in err.absolute_path)
    if err.validator == "additionalProperties" and not where:
        unknown = sorted(set(data) - set(_KEYS))
        raise ValueError(f"{source}: unknown key(s) {', '.join(unknown)}")
    if err.validator == "const" and where == "format":
        raise ValueError(f"{source}: not a design file (format must be {FORMAT!r})")
    if err.validator == "required" and not where:
        missing = [k for k in schema()["required"] if k not in data]
        raise ValueError(f"{source}: missing {', '.join(missing)}")
    raise ValueError(f"{source}: {where or 'the file'}: {err.message} (design.schema.json)")


def load(path: str | os.PathLike) -> Design:
    """Read a design file, checked against its JSON Schema (:func:`schema`).

    Raises
    ------
    ValueError
        Unreadable file, not JSON, not valid under the schema, or a design that does not
        check (the message names the file and, for JSON errors, the line).
    """
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as e:
        reason = getattr(e, "strerror", None) or e
        raise ValueError(f"cannot read design file {p}: {reason}") from None
    try:
        data = json.loads(text)
    except json.JSONDecodeError as e:
        raise ValueError(f"{p}: not JSON (line {e.lineno}: {e.msg})") from None
    if isinstance(data, Mapping):
        _check_schema(data, str(p))
    return Design.from_dict(data, source=str(p))


def save(design: Design, path: str | os.PathLike) -> Path:
    """Write ``design`` to ``path`` atomically (a temporary file, then a rename); the file's
    mode is that of any new file (0644 under the usual umask 022)."""
    p = Path(path)
    text = json.dumps(design.to_dict(), indent=2, ensure_ascii=False) + "\n"
    fd, tmp = tempfile.mkstemp(prefix=f".{p.name}.", dir=p.parent or ".")
    try:
        umask = os.umask(0)
        os.umask(umask)
        os.fchmod(fd, 0o666 & ~umask)  # mkstemp makes 0600: a design is a shared result
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
        os.replace(tmp, p)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return p
