"""The pieces every browser page shares: the document, inline data, colours, angle encoding.

A page is one HTML string: the style sheet, the data (JSON in a ``<script
type="application/json">`` element) and the scripts are all inline, so it opens from
``file://`` with no network. The scripts are this package's ``*.js`` files (plain JavaScript,
no library), read with :mod:`importlib.resources`.
"""

from __future__ import annotations

import base64
import html
import json
import math
from importlib import resources
from typing import Any

import numpy as np

__all__ = ["document", "palette", "encode_angles", "ANGLE_SCALE", "ANGLE_MISSING"]

#: int16 units per radian of an encoded angle (wrapped to [-π, π)): 1 unit = 9.6e-5 rad.
ANGLE_SCALE = 32767.0 / math.pi
#: The int16 code of a missing sample (after a divergence).
ANGLE_MISSING = -32768


def _asset(name: str) -> str:
    return resources.files(__package__).joinpath(name).read_text(encoding="utf-8")


def _script_json(data: Any) -> str:
    """JSON safe inside a ``<script>`` element (no ``</`` can close it early)."""
    text = json.dumps(data, separators=(",", ":"), allow_nan=False)
    return text.replace("</", "<\\/")


def document(title: str, data: dict[str, Any], scripts: tuple[str, ...]) -> str:
    """A whole HTML page: ``view.css``, the ``data`` and the named scripts, all inline.

    Parameters
    ----------
    title : str
        The page title.
    data : dict
        JSON-serialisable (no NaN: use ``None``); read by the scripts from the element
        ``#acrobot-data``.
    scripts : tuple of str
        File names of this package's scripts, in order (``common.js`` first).

    Returns
    -------
    str
    """
    code = "\n".join(_asset(s) for s in scripts).replace("</script", "<\\/script")
    return (
        '<!DOCTYPE html>\n<html lang="en">\n<head>\n<meta charset="utf-8">\n'
        f"<title>{html.escape(title)}</title>\n<style>\n{_asset('view.css')}</style>\n</head>\n"
        '<body>\n<div id="app"></div>\n'
        f'<script type="application/json" id="acrobot-data">{_script_json(data)}</script>\n'
        f"<script>\n{code}\n</script>\n</body>\n</html>\n"
    )


def palette(n: int = 64, name: str = "viridis") -> list[str]:
    """``n`` colours of a matplotlib colour map as ``#rrggbb`` (the static figures' map)."""
    from matplotlib import colormaps

    rgba = colormaps[name](np.linspace(0.0, 1.0, n))
    return ["#{:02x}{:02x}{:02x}".format(*(int(round(255 * c)) for c in row[:3])) for row in rgba]


def encode_angles(angles: np.ndarray) -> str:
    """Angles [rad] as base64 of little-endian int16, wrapped to [-π, π).

    Drawing needs an angle only modulo 2π; one unit is ``1 / ANGLE_SCALE`` rad (9.6e-5 rad,
    1e-4 m at the tip of a 1.25 m Acrobot). NaN becomes :data:`ANGLE_MISSING`.

    Parameters
    ----------
    angles : ndarray
        Any shape; flattened in C order.

    Returns
    -------
    str
    """
    a = np.asarray(angles, dtype=np.float64).ravel()
    bad = ~np.isfinite(a)
    wrapped = np.mod(np.where(bad, 0.0, a) + math.pi, 2.0 * math.pi) - math.pi
    code = np.clip(np.round(wrapped * ANGLE_SCALE), -32767, 32767).astype("<i2")
    code[bad] = ANGLE_MISSING
    return base64.b64encode(code.tobytes()).decode("ascii")
