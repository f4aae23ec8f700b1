"""The base of the package's result records: frozen dataclasses returned by public functions
instead of dicts.

A record's fields are its results; :meth:`Record.to_dict` gives them as a plain dict in field
order (nested records too), the form the report and the JSON files keep.
"""

from __future__ import annotations

import dataclasses
from typing import Any

__all__ = ["Record"]


def _plain(value: Any) -> Any:
    if isinstance(value, Record):
        return value.to_dict()
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_plain(v) for v in value]
    return value


class Record:
    """Mixin of the result dataclasses (``@dataclass(frozen=True)`` subclasses)."""

    def to_dict(self) -> dict[str, Any]:
        """The fields as a dict, in their order; nested records as dicts (arrays not
        copied)."""
        return {f.name: _plain(getattr(self, f.name)) for f in dataclasses.fields(self)}  # type: ignore[arg-type]
