"""The reproduction of the paper, as a report that mirrors it (the report layer).

One module per figure or claim group of the paper, each building one or two sections of the
report from :mod:`acrobot.analysis` (data) and :mod:`acrobot.viz` (figures):

- :mod:`.fig2` (Fig. 2), :mod:`.figs34` (Figs. 3 and 4);
- :mod:`.structure` (the structural claims of sec. II), :mod:`.denominator` (eq. 25);
- :mod:`.tune` (the gains tuned for the whole range);
- :mod:`.basins` (at rest, with velocities, horizons, the helicopter line);
- :mod:`.signs` (other gain signs; Kpr and the posture);
- :mod:`.kapitza` (the Kapitza analysis of the Acrobot; the classic pendulum);
- :mod:`.realaigym` (our controllers on RealAIGym's benchmark, beside its published rows);
- :mod:`.claims` (the claims table, built from the sections' results).

:mod:`.report` is the builder (:data:`~.report.ORDER`, :func:`reproduce`, :func:`render`),
:mod:`.markdown` the formats, :mod:`.section` what a section is, :mod:`.config` the run's
settings, :mod:`.stores` where its resumable stores go. The reading of the paper is
``docs/reading.md``. ``acrobot reproduce [--out DIR] [--quick]`` is the command line.
"""

from .config import REPORT_NAME, VARIANT_NAMES, ReproConfig
from .markdown import figure_names
from .report import ORDER, compute_order, render, reproduce
from .section import Context, ReproductionResult, Section, SectionSpec

__all__ = [
    "ORDER",
    "REPORT_NAME",
    "VARIANT_NAMES",
    "Context",
    "ReproConfig",
    "ReproductionResult",
    "Section",
    "SectionSpec",
    "compute_order",
    "figure_names",
    "render",
    "reproduce",
]
