"""The report builder: the order of the sections, running them, writing the report.

:data:`ORDER` is the report's table of contents, one :class:`~acrobot.paper.section.SectionSpec`
per section. :func:`reproduce` computes each section once all the sections it ``needs`` are
done (otherwise in the order of :data:`ORDER`), writes its figures as it finishes, and renders
``DIR/reproduction.md`` (:func:`render`). Adding a section is one module with a ``SPEC`` and
one entry here.
"""

from __future__ import annotations

import json
import re
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict
from pathlib import Path
from typing import Any

from .. import __version__
from ..analysis.basin import engine_digest
from ..params import AcrobotParams
from . import (
    basins,
    claims,
    denominator,
    fig2,
    figs34,
    kapitza,
    realaigym,
    signs,
    structure,
    tune,
    upright,
)
from . import markdown as md
from .config import DPI, REPORT_NAME, ReproConfig
from .section import Context, ReproductionResult, Section, SectionSpec

__all__ = [
    "ORDER",
    "compute_order",
    "read_sections",
    "render",
    "reproduce",
    "stamp",
    "stale_reasons",
]

#: The first line of a report: an HTML comment (invisible once rendered) holding its
#: :func:`stamp` as JSON, what :func:`stale_reasons` compares with the code.
STAMP_PREFIX = "<!-- acrobot reproduce "
STAMP_SUFFIX = " -->"

#: The sections in the order of the report (the claims table first, after the configuration).
ORDER: tuple[SectionSpec, ...] = (
    claims.SPEC,
    fig2.SPEC,
    figs34.SPEC_FIG3,
    figs34.SPEC_FIG4,
    structure.SPEC,
    denominator.SPEC,
    tune.SPEC,
    basins.SPEC_REST,
    basins.SPEC_VELOCITY,
    basins.SPEC_HORIZON,
    basins.SPEC_LINE,
    signs.SPEC_SIGNS,
    signs.SPEC_POSTURE,
    kapitza.SPEC_KAPITZA,
    kapitza.SPEC_PENDULUM,
    upright.SPEC,
    realaigym.SPEC,
)


def compute_order(order: Sequence[SectionSpec] = ORDER) -> list[SectionSpec]:
    """The order of computation: repeatedly the first spec of ``order`` whose needs are done.

    Raises
    ------
    ValueError
        A spec needs a key that is not in ``order``, or the needs form a cycle.
    """
    keys = [s.key for s in order]
    if len(set(keys)) != len(keys):
        raise ValueError(f"duplicate section keys in {keys}")
    for s in order:
        missing = set(s.needs) - set(keys)
        if missing:
            raise ValueError(f"section {s.key!r} needs unknown sections {sorted(missing)}")
    done: list[SectionSpec] = []
    left = list(order)
    while left:
        have = {s.key for s in done}
        nxt = next((s for s in left if set(s.needs) <= have), None)
        if nxt is None:
            raise ValueError(f"the needs of {[s.key for s in left]} form a cycle")
        done.append(nxt)
        left.remove(nxt)
    return done


def reproduce(
    out: str | Path,
    quick: bool = False,
    progress: Callable[[str], None] | None = None,
    *,
    config: ReproConfig | None = None,
    params: AcrobotParams | None = None,
    only: Sequence[str] | None = None,
    update: bool = False,
) -> ReproductionResult:
    """Regenerate every figure and number; write ``out/reproduction.md`` and the PNGs.

    Parameters
    ----------
    out : path-like
        Output directory (created). Basin stores and tuning studies go to ``out/stores``
        (a rerun resumes them where their configuration is unchanged).
    quick : bool
        The CI configuration (:meth:`ReproConfig.quick_run`) instead of the full one.
    progress : callable ``str -> None``, optional
        Called with one line when a section starts and when it ends.
    config : ReproConfig, optional
        Overrides ``quick``.
    params : AcrobotParams, optional
        Default the paper's.
    only : sequence of str, optional
        Keys of the sections to compute (with the sections they need); the report then holds
        only those. Default all of :data:`ORDER`.
    update : bool
        With ``only``: put the recomputed sections into the existing ``out/reproduction.md``
        in place of theirs and keep every other section as it is (text, figures, wall time;
        the total wall time changes by the difference). Refused, before any work, unless that
        report is current (:func:`stale_reasons` against its own section list: the same
        engine, configuration and plant) and holds every key of ``only``: what a changed
        input of a few sections (e.g. a committed design file) needs, without recomputing
        the rest.

    Returns
    -------
    ReproductionResult

    Raises
    ------
    ValueError
        ``out`` exists and is not a directory, a basin store cannot be used, or ``update``
        is refused.
    OSError
        The output cannot be written.
    """
    cfg = (
        config if config is not None else (ReproConfig.quick_run() if quick else ReproConfig.full())
    )
    params = AcrobotParams.paper() if params is None else params
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise ValueError(f"output {str(out)!r} exists and is not a directory")
    kept = _kept_sections(out / REPORT_NAME, only, cfg, params) if update else None
    out.mkdir(parents=True, exist_ok=True)
    say = progress or (lambda _msg: None)
    ctx = Context(cfg=cfg, params=params, stores=out / "stores")
    order = ORDER if only is None else _with_needs(only)
    t_all = time.perf_counter()
    for spec in compute_order(order):
        say(f"[{len(ctx.done) + 1}/{len(order)}] {spec.key} ...")
        t0 = time.perf_counter()
        sec = spec.build(ctx)
        sec.elapsed = time.perf_counter() - t0
        for name, fig in sec.figures.items():
            fig.savefig(out / name, dpi=DPI)
        sec.figures = dict.fromkeys(sec.figures)  # drop the figures once written
        ctx.done[spec.key] = sec
        say(f"[{len(ctx.done)}/{len(order)}] {spec.key} done in {sec.elapsed:.1f} s")
    elapsed = time.perf_counter() - t_all
    sections = [ctx.done[s.key] for s in order]
    if kept is not None:
        old, old_total = kept
        fresh = {s.key: s for s in sections}
        sections = [fresh[k] if k in (only or ()) else sec for k, sec in old.items()]
        elapsed = old_total + sum(fresh[k].elapsed - old[k].elapsed for k in only or ())
    report = out / REPORT_NAME
    report.write_text(render(cfg, params, sections, elapsed), encoding="utf-8")
    return ReproductionResult(report=report, sections=sections, config=cfg, elapsed=elapsed)


def _kept_sections(
    report: Path, only: Sequence[str] | None, cfg: ReproConfig, params: AcrobotParams
) -> tuple[dict[str, Section], float]:
    """The sections of an existing, current ``report`` by key and its total wall time [s],
    for :func:`reproduce` ``update=True``; ``ValueError`` saying why not."""
    if not only:
        raise ValueError("update needs the sections to recompute (--only KEY,...)")
    if not report.is_file():
        raise ValueError(f"cannot update {report}: there is no report (run it in full first)")
    found = read_stamp(report)
    if found is None:
        raise ValueError(f"cannot update {report}: it has no stamp (run it in full)")
    by_key = {s.key: s for s in ORDER}
    keys = [k for k in found.get("sections", []) if k in by_key]
    reasons = stale_reasons(report, cfg, params, [by_key[k] for k in keys])
    if reasons:
        raise ValueError(f"cannot update a stale report ({reasons[0]}): run it in full")
    missing = [k for k in only if k not in keys]
    if missing:
        raise ValueError(f"cannot update {report}: it has no section {', '.join(missing)}")
    titles, bodies, times = read_sections(report.read_text(encoding="utf-8"))
    if len(titles) != len(keys) or len(times) != len(keys) + 1:
        raise ValueError(f"cannot update {report}: its body does not match its stamp")
    out = {k: Section(key=k, title=t, markdown=b, elapsed=e)
           for k, t, b, e in zip(keys, titles, bodies, times, strict=False)}  # fmt: skip
    return out, times[-1]


def read_sections(text: str) -> tuple[list[str], list[str], list[float]]:
    """What :func:`render` wrote: the titles and bodies of the numbered sections, and the
    wall times [s] of its last table (one per section, then the total)."""
    heads = list(re.finditer(r"^## (\d+)\. (.*)$", text, flags=re.MULTILINE))
    wall = re.search(r"^## Wall time$", text, flags=re.MULTILINE)
    if wall is None:
        return [h.group(2) for h in heads], [], []
    ends = [h.start() for h in heads[1:]] + [wall.start()]
    bodies = [text[h.end() + 2 : e - 2] for h, e in zip(heads, ends, strict=True)]
    times = [float(m) for m in re.findall(r"^\|.*\| ([0-9.]+) \|$", text[wall.end() :],
                                          flags=re.MULTILINE)]  # fmt: skip
    return [h.group(2) for h in heads], bodies, times


def _with_needs(keys: Sequence[str]) -> tuple[SectionSpec, ...]:
    """The specs of ``keys`` and of every section they need, in the order of :data:`ORDER`."""
    by_key = {s.key: s for s in ORDER}
    unknown = [k for k in keys if k not in by_key]
    if unknown:
        raise ValueError(f"unknown section(s) {', '.join(unknown)} (choose {', '.join(by_key)})")
    want: set[str] = set()
    stack = list(keys)
    while stack:
        k = stack.pop()
        if k not in want:
            want.add(k)
            stack.extend(by_key[k].needs)
    return tuple(s for s in ORDER if s.key in want)


def render(
    cfg: ReproConfig, params: AcrobotParams, sections: Sequence[Section], elapsed: float
) -> str:
    """The whole report: header, configuration, the sections in order, wall times."""
    kind = "quick (CI) run" if cfg.quick else "full run"
    mark = json.dumps(stamp(cfg, params, [s.key for s in sections]), ensure_ascii=False)
    lines = [
        STAMP_PREFIX + mark + STAMP_SUFFIX,
        "# Reproduction of “Analytical Solution to Global Dynamic Balance Control of the Acrobot”",
        "",
        f"Generated by `acrobot reproduce{' --quick' if cfg.quick else ''}` ({kind}), acrobot "
        f"{__version__}, engine sources sha256 `{engine_digest()[:16]}` (SIMD kernel "
        f"`{engine_digest('fast')[:16]}`). Every number and "
        "figure below is computed by `acrobot.paper`; none is typed by hand. "
        "Model and conventions: `docs/reading.md` (point masses, θp from the upward "
        "vertical, θa relative, the two readings 'literal' and 'consistent' of E and G).",
        "",
        "## Contents",
        "",
    ]
    for i, sec in enumerate(sections, 1):
        lines.append(f"{i}. [{sec.title}](#{md.anchor(i, sec.title)})")
    lines += ["", "## Configuration", ""]
    prow = [(k, f"{v:g}") for k, v in params.to_dict().items()]
    lines.append(md.table(["plant parameter", "value (SI)"], prow))
    lines += ["", md.table(["setting", "value"], cfg.rows())]
    for i, sec in enumerate(sections, 1):
        lines += ["", f"## {i}. {sec.title}", "", sec.markdown]
    lines += ["", "## Wall time", ""]
    lines.append(
        md.table(
            ["section", "wall time [s]"],
            [[s.title, f"{s.elapsed:.1f}"] for s in sections] + [["total", f"{elapsed:.1f}"]],
        )
    )
    return "\n".join(lines) + "\n"


def stamp(cfg: ReproConfig, params: AcrobotParams, keys: Sequence[str]) -> dict[str, Any]:
    """What a report was computed from: the engine digests (exact and SIMD kernels,
    :func:`~acrobot.analysis.basin.engine_digest`), the configuration, the plant and the
    section keys (JSON-able)."""
    return {
        "engine": engine_digest(),
        "engine_fast": engine_digest("fast"),
        "config": json.loads(json.dumps(asdict(cfg))),
        "plant": params.to_dict(),
        "sections": list(keys),
    }


def read_stamp(report: str | Path) -> dict[str, Any] | None:
    """The :func:`stamp` written at the top of ``report`` (None if it has none)."""
    with open(report, encoding="utf-8") as f:
        first = f.readline().rstrip("\n")
    if not (first.startswith(STAMP_PREFIX) and first.endswith(STAMP_SUFFIX)):
        return None
    return json.loads(first[len(STAMP_PREFIX) : -len(STAMP_SUFFIX)])


def stale_reasons(
    report: str | Path,
    config: ReproConfig | None = None,
    params: AcrobotParams | None = None,
    order: Sequence[SectionSpec] = ORDER,
) -> list[str]:
    """Why ``report`` is not what ``acrobot reproduce`` computes now (empty: it is current).

    Cheap: reads the report's first line and hashes the engine's sources; computes nothing.
    Compared: both engine digests, the configuration (default: the full run's), the plant
    (default: the paper's) and the section keys (default: all of :data:`ORDER`, in order).
    """
    cfg = ReproConfig.full() if config is None else config
    plant = AcrobotParams.paper() if params is None else params
    found = read_stamp(report)
    if found is None:
        return [f"{report}: no stamp (written before reports were stamped): regenerate it"]
    want = stamp(cfg, plant, [s.key for s in order])
    labels = {
        "engine": "engine sources (exact kernel)",
        "engine_fast": "engine sources (SIMD kernel)",
        "config": "configuration",
        "plant": "plant",
        "sections": "sections",
    }
    out = []
    for key, label in labels.items():
        have, need = found.get(key), want[key]
        if have != need:
            if key == "config" and isinstance(have, dict):
                diff = sorted(k for k in set(have) | set(need) if have.get(k) != need.get(k))
                detail = f"settings {', '.join(diff)} differ"
            elif key == "sections" and isinstance(have, list):
                missing = [k for k in need if k not in have]
                extra = [k for k in have if k not in need]
                detail = f"missing {missing}, extra {extra}" if missing or extra else "order"
            else:
                detail = f"{str(have)[:16]} != {str(need)[:16]}"
            out.append(f"{report}: {label}: {detail}")
    return out
