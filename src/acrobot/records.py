"""The base of the package's result classes: dataclasses returned by public functions instead
of dicts, each able to say what it holds in a few characters.

Every result (:class:`Record` subclass) has

- a short ``repr`` (under :data:`REPR_MAX` characters: arrays by shape and dtype, long
  containers by length, floats to 4 digits), so that a result printed at a prompt or in a
  log is readable;
- :meth:`Record.summary`: a few lines of its headline numbers (a subclass says which in
  ``_summary_lines``; by default its scalar fields and the shapes of its arrays);
- :meth:`Record.to_dict`: its fields as a plain dict in field order (nested records too),
  the form the report and the JSON files keep;
- :meth:`Record.table`: a text table (``str``), the one return type of every result's
  ``table()``; the rows behind it, as dicts, are the result's own (e.g.
  ``Verification.rows()``).

A dataclass result declares ``@dataclass(repr=False)`` (a dataclass writes its own
``__repr__`` otherwise) and derives from :class:`Record`.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from .tables import markdown_table

__all__ = ["Record", "REPR_MAX", "short"]

#: Upper bound of a result's ``repr`` [characters].
REPR_MAX = 500


def _plain(value: Any) -> Any:
    if isinstance(value, Record):
        return value.to_dict()
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_plain(v) for v in value]
    return value


def short(value: Any, width: int = 60) -> str:
    """``value`` in at most about ``width`` characters: an array as ``array<shape dtype>``, a
    record as ``Name(…)``, a long container by its length, a float to 4 digits."""
    if isinstance(value, np.ndarray):
        if value.size == 1 and value.ndim == 0:
            return short(value.item(), width)
        return f"array<{'×'.join(map(str, value.shape)) or '()'} {value.dtype}>"
    if isinstance(value, Record):
        return f"{type(value).__name__}(…)"
    if isinstance(value, bool | np.bool_):
        return str(bool(value))
    if isinstance(value, float | np.floating):
        return f"{float(value):.4g}"
    if isinstance(value, dict):
        if not value:
            return "{}"
        inner = ", ".join(f"{k!s}: {short(v, 20)}" for k, v in value.items())
        return f"{{{inner}}}" if len(inner) <= width else f"{{{len(value)} keys}}"
    if isinstance(value, list | tuple):
        if not value:
            return "[]" if isinstance(value, list) else "()"
        inner = ", ".join(short(v, 20) for v in value)
        if len(inner) <= width:
            return f"[{inner}]" if isinstance(value, list) else f"({inner})"
        return f"[{len(value)} items]" if isinstance(value, list) else f"({len(value)} items)"
    text = repr(value)
    return text if len(text) <= width else text[: width - 1] + "…"


def _scalar(value: Any) -> bool:
    return isinstance(value, int | float | str | bool | np.integer | np.floating | np.bool_)


class Record:
    """Mixin of the result dataclasses (module docstring)."""

    def to_dict(self) -> dict[str, Any]:
        """The fields as a dict, in their order; nested records as dicts (arrays not
        copied)."""
        return {f.name: _plain(getattr(self, f.name)) for f in dataclasses.fields(self)}  # type: ignore[arg-type]

    def __repr__(self) -> str:
        parts = [f"{f.name}={short(getattr(self, f.name))}" for f in dataclasses.fields(self)]  # type: ignore[arg-type]
        text = f"{type(self).__name__}({', '.join(parts)})"
        return text if len(text) <= REPR_MAX else text[: REPR_MAX - 2] + "…)"

    def _summary_lines(self) -> list[str]:
        """The headline lines of :meth:`summary` (without the class name); by default the
        scalar fields, then the arrays' shapes."""
        scalars, arrays = [], []
        for f in dataclasses.fields(self):  # type: ignore[arg-type]
            v = getattr(self, f.name)
            if _scalar(v):
                scalars.append(f"{f.name} = {short(v, 40)}")
            elif isinstance(v, np.ndarray):
                arrays.append(f"{f.name} {short(v)}")
        lines, line = [], ""
        for item in scalars:
            if line and len(line) + len(item) > 88:
                lines.append(line)
                line = ""
            line = f"{line}, {item}" if line else item
        if line:
            lines.append(line)
        if arrays:
            text = "arrays: " + ", ".join(arrays)
            lines.append(text if len(text) <= 100 else text[:99] + "…")
        return lines[:6] or ["(no fields)"]

    def summary(self) -> str:
        """A few lines of the headline numbers, the class name first."""
        lines = self._summary_lines()
        return "\n".join([type(self).__name__ + ":", *(f"  {line}" for line in lines)])

    def _table_rows(self) -> tuple[list[str], list[list[Any]]]:
        """Header and rows of :meth:`table`; by default one row per scalar field."""
        rows = [[f.name, short(getattr(self, f.name), 60)] for f in dataclasses.fields(self)]  # type: ignore[arg-type]
        return ["field", "value"], rows

    def table(self) -> str:
        """A Markdown table of the result (``str``: the one return type of ``table()``)."""
        head, rows = self._table_rows()
        return markdown_table(head, rows)
