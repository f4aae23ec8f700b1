"""The browser view of basin maps: hover a cell for its initial state and outcome, click it to
play its run.

:func:`basin_page` (a basin Dataset, one map per velocity slice) and :func:`compare_page` (a
grid :class:`~acrobot.analysis.compare.CompareResult`, one map per controller) return one
self-contained HTML page. The cells have the colours of :func:`acrobot.viz.basin.plot_basin`:
a converged cell coloured by its settle time (viridis, 0 to ``t_final``), grey for not
converged, dark red for diverged, a black ``x`` on a run that helicoptered. With replays
(:mod:`acrobot.analysis.replay`) the page embeds each replayed cell's joint angles (int16,
:func:`~._page.encode_angles`) and plays a clicked cell's run; without, or for a cell left
out of a subset, it says so. Data in, string out.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from ..basin import DIVERGED_COLOUR, NOT_CONVERGED_COLOUR
from ._page import ANGLE_MISSING, ANGLE_SCALE, document, encode_angles, palette

if TYPE_CHECKING:  # pragma: no cover
    from ...analysis.compare import CompareResult
    from ...analysis.replay import Replays

__all__ = ["basin_page", "compare_page", "basin_data", "compare_data"]


def _maybe(values: np.ndarray, decimals: int) -> list[float | None]:
    v = np.round(np.asarray(values, dtype=np.float64).ravel(), decimals)
    return [float(e) if np.isfinite(e) else None for e in v]


def _panel(
    name: str,
    label: str,
    thp: np.ndarray,
    tha: np.ndarray,
    rates: Sequence[float],
    converged: np.ndarray,
    settle: np.ndarray,
    diverged: np.ndarray,
    t_diverged: np.ndarray | None,
    helicopter: np.ndarray,
    replay: Replays | None,
) -> dict[str, Any]:
    """One map: cells flat, θp-major (θa fastest), like the rows of a basin or a comparison."""
    conv = np.asarray(converged, dtype=bool).ravel()
    div = np.asarray(diverged, dtype=bool).ravel()
    status = np.where(div, 2, np.where(conv, 1, 0))
    out: dict[str, Any] = {
        "name": name,
        "label": label if len(label) <= 160 else label[:157] + "...",
        "thp": _maybe(thp, 6),
        "tha": _maybe(tha, 6),
        "rates": [float(r) for r in rates],
        "status": "".join(str(int(s)) for s in status),
        "settle": _maybe(np.where(conv, np.asarray(settle).ravel(), np.nan), 3),
        "tdiv": None if t_diverged is None else _maybe(t_diverged, 3),
        "heli": "".join("1" if h else "0" for h in np.asarray(helicopter, dtype=bool).ravel()),
        "converged_fraction": float(conv.mean()),
        "replay": None,
    }
    if replay is not None:
        out["replay"] = {
            "rows": [int(r) for r in replay.rows],
            "m": int(replay.t.size),
            "frame_dt": float(replay.frame_dt),
            "angles": encode_angles(replay.angles),
        }
    return out


def _common(title: str, lines: list[str], params: Mapping[str, float], t_final: float) -> dict:
    return {
        "kind": "maps",
        "title": title,
        "lines": lines,
        "lp": float(params["lp"]),
        "la": float(params["la"]),
        "t_final": float(t_final),
        "palette": palette(),
        "colours": {
            "not_converged": _hex_grey(NOT_CONVERGED_COLOUR),
            "diverged": DIVERGED_COLOUR,
        },  # fmt: skip
        "angle_scale": ANGLE_SCALE,
        "angle_missing": ANGLE_MISSING,
    }


def _hex_grey(colour: str) -> str:
    """A matplotlib grey level (``"0.78"``) or a hex colour, as ``#rrggbb``."""
    from matplotlib.colors import to_hex

    return to_hex(colour)


def basin_data(ds: Any, replays: Sequence[Replays] | None = None, *,
               title: str | None = None) -> dict:  # fmt: skip
    """The data of :func:`basin_page`.

    Parameters
    ----------
    ds : xarray.Dataset
        From :func:`~acrobot.analysis.basin.basin_map`.
    replays : sequence of Replays, optional
        One per velocity slice (:func:`~acrobot.analysis.replay.basin_replays`).
    title : str, optional

    Returns
    -------
    dict
    """
    n_v = int(ds.sizes.get("velocity", 1))
    if replays is not None and len(replays) != n_v:
        raise ValueError(f"need one Replays per velocity slice ({n_v}), got {len(replays)}")
    dthp = np.atleast_1d(ds["dthp"].values)
    dtha = np.atleast_1d(ds["dtha"].values)
    panels = []
    for k in range(n_v):
        sl = ds.isel(velocity=k)
        # deg/s, the unit of the command line (--velocities) and of the tooltips
        label = f"(θ̇p, θ̇a) = ({math.degrees(dthp[k]):.4g}, {math.degrees(dtha[k]):.4g}) °/s"
        panels.append(_panel(f"slice {k}", label, ds["theta_p"].values, ds["theta_a"].values,
                             (float(dthp[k]), float(dtha[k])), sl["converged"].values,
                             sl["settle_time"].values, sl["diverged"].values,
                             sl["t_diverged"].values, sl["helicopter"].values,
                             None if replays is None else replays[k]))  # fmt: skip
    attrs = ds.attrs
    crit = attrs.get("criterion", {}).get("description", "")
    lines = [
        f"controller: {attrs.get('controller', {}).get('description', '')}",
        f"run: rk4, dt = {attrs['dt']:g} s, t_final = {attrs['t_final']:g} s; converged = {crit}",
        f"converged: {100 * float(attrs.get('converged_fraction', np.nan)):.1f}% of "
        f"{int(ds['converged'].size)} runs",
    ]
    return {**_common(title or "Basin of attraction", lines, attrs["params"], attrs["t_final"]),
            "panels": panels}  # fmt: skip


def compare_data(result: CompareResult, replays: Mapping[str, Replays] | None = None, *,
                 title: str | None = None) -> dict:  # fmt: skip
    """The data of :func:`compare_page`.

    Parameters
    ----------
    result : CompareResult
        Made on a grid (``result.grid`` set).
    replays : mapping name -> Replays, optional
        From :func:`~acrobot.analysis.replay.compare_replays`.
    title : str, optional

    Returns
    -------
    dict
    """
    if result.grid is None:
        raise ValueError("the comparison was not made on a grid: no basin map to show")
    g = result.grid
    panels = []
    for name in result.names:
        r = result.rows[name]
        panels.append(_panel(name, result.labels.get(name, name), g["theta_p_deg"],
                             g["theta_a_deg"], g["rates"], r["converged"], r["settle_time"],
                             r["diverged"], None, r["helicopter"],
                             None if replays is None else replays.get(name)))  # fmt: skip
    lines = [result.describe()]
    return {**_common(title or "Controllers compared", lines, result.params.to_dict(),
                      result.t_final), "panels": panels}  # fmt: skip


def basin_page(ds: Any, replays: Sequence[Replays] | None = None, *,
               title: str | None = None) -> str:  # fmt: skip
    """One self-contained HTML page of a basin map (arguments: :func:`basin_data`)."""
    data = basin_data(ds, replays, title=title)
    return document(data["title"], data, ("common.js", "maps.js"))


def compare_page(result: CompareResult, replays: Mapping[str, Replays] | None = None, *,
                 title: str | None = None) -> str:  # fmt: skip
    """One self-contained HTML page of a comparison's maps (arguments: :func:`compare_data`)."""
    data = compare_data(result, replays, title=title)
    return document(data["title"], data, ("common.js", "maps.js"))
