"""Self-contained HTML views for the browser (no network, no server, works from ``file://``).

- :func:`run_page`: one run animated (links, CoM, equivalent pendulum) with play/pause,
  speed, a time scrubber, and the θs, rs, τa and joint-angle plots with a linked cursor.
- :func:`basin_page`, :func:`compare_page`: basin maps; hover a cell for its initial state
  and outcome, click it to play its run (replays from :mod:`acrobot.analysis.replay`).

Each takes data and returns the page as a string; only the CLI writes files. The page's
script is plain JavaScript (``common.js``, ``run.js``, ``maps.js`` in this package), inlined
with the data.
"""

from .maps import basin_data, basin_page, compare_data, compare_page
from .run import run_data, run_page

__all__ = ["run_page", "run_data", "basin_page", "basin_data", "compare_page", "compare_data"]
