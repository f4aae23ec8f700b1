"""``acrobot realaigym``: RealAIGym's criteria, scores and protocols, our entries beside theirs.

Subcommands (all on :meth:`acrobot.params.AcrobotParams.realaigym`, their plant):

- ``score FILE.csv``: every criterion and the Real AI Scores v1 and v2 of a trajectory in
  their CSV format (``time,pos_meas1,…,tau_con2``; ``.csv.gz`` too), ``--plot`` their
  time-series figure;
- ``leaderboard``: their simulation-leaderboard protocol (hanging start, 10 s, RK4 2 ms,
  ``|τ|`` ≤ 6 N m) for our entries, printed in their table layout with their published rows
  (cited) below ours; ``--out DIR`` writes ``leaderboard.md``, ``leaderboard.csv`` and per
  entry ``<name>/sim_swingup.csv`` (their format) and ``<name>/timeseries.png``;
- ``global``: their global-policy test (60 s, 15 random PID resets, score = uptime / 60 s)
  over ``--episodes`` seeded episodes per entry, mean and spread beside their ICRA 2025 rows.

The definitions are in :mod:`acrobot.analysis.realaigym`.
"""

from __future__ import annotations

import argparse
import csv
import io
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..tables import markdown_table
from ._common import byte_size, positive_float, positive_int
from .options import DEFAULT_MAX_MEMORY, add_output, check_design_plant
from .validate import Outputs, check_request

if TYPE_CHECKING:
    from ..params import AcrobotParams

#: Refuse ``global`` requests of more trajectory-steps than this (tens of minutes on 2 cores,
#: the bound of compare and robustness).
MAX_TOTAL_STEPS = 5e9
#: Working memory per episode [bytes]: its reset draws and outcomes (the recorded episode 0
#: is :data:`RECORD_BYTES`).
BYTES_PER_EPISODE = 1000
#: Working memory of the recorded episode 0 (60 s at 2 ms: t, x, u) and its CSV [bytes].
RECORD_BYTES = 30_001 * 6 * 8 * 4

__all__ = ["register", "run"]

_FORMATS = ("text", "md", "csv")


def _entry_list(text: str) -> tuple[str, ...]:
    from ..analysis.realaigym import ENTRIES

    names = tuple(s.strip() for s in text.split(","))
    bad = [n for n in names if n not in ENTRIES]
    if bad or len(set(names)) != len(names):
        raise argparse.ArgumentTypeError(
            f"bad entry list {text!r} (names from {','.join(ENTRIES)}, each once)"
        )
    return names


def register(subparsers: Any) -> argparse.ArgumentParser:
    """Add the ``realaigym`` parser to ``subparsers`` and return it."""
    p = subparsers.add_parser(
        "realaigym",
        help="RealAIGym: their scores of a trajectory, their leaderboards with our entries",
        description="RealAIGym's acrobot benchmark (dfki-ric-underactuated-lab): their "
        "plant, criteria and Real AI Scores, their simulation-leaderboard and global-policy "
        "protocols, our controllers beside their published rows.",
        epilog="Examples: acrobot realaigym score sim_swingup.csv; "
        "acrobot realaigym leaderboard --version v1 --format md; "
        "acrobot realaigym global --episodes 100",
    )
    sub = p.add_subparsers(dest="action", metavar="ACTION", required=True)
    s = sub.add_parser("score", help="criteria and scores of a trajectory CSV (their format)",
                       description="Every criterion and the Real AI Scores v1 and v2 of a "
                       "trajectory in their CSV format (time strictly increasing at a fixed "
                       "step, every entry finite).")  # fmt: skip
    s.add_argument("file", metavar="FILE.csv", help="trajectory in their CSV format")
    s.add_argument(
        "--plant",
        choices=("v1", "v2"),
        default="v1",
        help="plant for the tip height (same link lengths in both; default v1)",
    )
    s.add_argument("--t-final", type=positive_float, default=10.0, metavar="S",
                   help="record length the swing-up time assumes [s] (10)")  # fmt: skip
    add_output(s, "--plot", "plot", "their time-series figure")
    for name, helptext in (("leaderboard", "simulation leaderboard (swing-up, 10 s)"),
                           ("global", "global-policy test (random resets, 60 s)")):  # fmt: skip
        q = sub.add_parser(name, help=helptext, description=_DESCRIPTIONS[name])
        default = (
            ("ilqr", "spong", "spong-drake") if name == "leaderboard" else ("spong", "spong-drake")
        )
        q.add_argument(
            "--entries",
            type=_entry_list,
            default=default,
            metavar="NAME,...",
            help=f"our entries (default: {','.join(default)}; ilqr: leaderboard only)",
        )
        q.add_argument("--format", choices=_FORMATS, default="text", help="table format")
        q.add_argument("--out", metavar="DIR", help="write tables, trajectories and figures")
        if name == "leaderboard":
            q.add_argument("--version", choices=("v1", "v2"), default="v1",
                           help="leaderboard version: plant and score (default v1)")  # fmt: skip
        else:
            q.add_argument("--episodes", type=positive_int, default=100, metavar="N",
                           help="seeded episodes per entry (100)")  # fmt: skip
            q.add_argument("--seed", type=int, default=0, help="seed of the reset draws (0)")
            q.add_argument(
                "--max-memory", type=byte_size, default=DEFAULT_MAX_MEMORY, metavar="SIZE",
                help="refuse requests whose estimated memory is above SIZE, before any work "
                f"(default: {DEFAULT_MAX_MEMORY / 2**30:.3g}G)",
            )  # fmt: skip
            q.add_argument("--legacy-seed", action="store_true",
                           help="draw as their code after np.random.seed(seed + i)")  # fmt: skip
        plant = "the --version's plant" if name == "leaderboard" else "their v2 plant"
        q.add_argument("--design", action="append", default=[], metavar="FILE.json",
                       help=f"also a design file (acrobot.design) on {plant}, as an entry "
                       "named after the file (repeatable; e.g. "
                       "designs/realaigym/global_mpc.json)")  # fmt: skip
    return p


_DESCRIPTIONS = {
    "leaderboard": "Their simulation-leaderboard protocol (hanging start, 10 s, RK4 at 2 ms, "
    "|τa| <= 6 N m) for our entries, in their table layout, their published rows (cited) "
    "below ours.",
    "global": "Their global-policy test (60 s from hanging, 15 random PID resets, score = "
    "uptime / 60 s) over --episodes seeded episodes per entry, mean and spread beside their "
    "ICRA 2025 rows; bounded by --max-memory and the trajectory-steps of compare.",
}


def _table(header: list[str], rows: list[list[str]], fmt: str) -> str:
    if fmt == "csv":
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(header)
        w.writerows(rows)
        return buf.getvalue()
    if fmt == "md":
        return markdown_table(header, rows) + "\n"
    widths = [max(len(h), *(len(r[i]) for r in rows)) for i, h in enumerate(header)]
    out = ["  ".join(h.ljust(w) for h, w in zip(header, widths, strict=True))]
    out += ["  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)) for r in rows]
    return "\n".join(out) + "\n"


def _note(args: argparse.Namespace, text: str) -> None:
    """A status line: stdout for text tables, stderr when stdout is a Markdown/CSV table."""
    print(text, file=sys.stdout if args.format == "text" else sys.stderr)


def _score(args: argparse.Namespace) -> int:
    from ..analysis import realaigym as rg
    from ..params import AcrobotParams

    traj = rg.read_csv(args.file)
    params = AcrobotParams.realaigym(args.plant)
    c = rg.criteria(params, traj, t_final=args.t_final)
    print(f"acrobot realaigym score: {args.file} ({len(traj.t)} samples, "
          f"t = {traj.t[0]:g} … {traj.t[-1]:g} s)")  # fmt: skip
    units = {"success": "", "swingup_time": "s", "energy": "J", "max_tau": "N m",
             "integ_tau": "N m s", "tau_cost": "N² m² s", "tau_smoothness": "N m",
             "velocity_cost": "rad²/s", "uptime": "s", "number_of_swingups": ""}  # fmt: skip
    for k, v in c.to_dict().items():
        print(f"  {k:<20} {v!s:<22} {units[k]}")
    for version in ("v1", "v2"):
        print(f"  RealAI Score {version:<7} {rg.real_ai_score(c, version)!s:<22} "
              f"(table: {', '.join(rg.table_row(c, version))})")  # fmt: skip
    if args.plot:
        from ..viz.realaigym import plot_timeseries

        with Outputs() as out:
            plot_timeseries(traj, title=Path(args.file).name).savefig(out.path(args.plot), dpi=110)
            print(f"wrote {out.commit()[0]}")
    return 0


def _add_designs(
    ctrls: dict[str, Any], paths: list[str], params: AcrobotParams, plant: str
) -> None:
    """Each design file of ``paths`` as an entry named after the file, on ``params`` (a
    design on another plant is refused), into ``ctrls``."""
    from ..design import load as load_design

    for path in paths:
        design = load_design(path)
        check_design_plant(design, params, path, plant)
        if Path(path).stem in ctrls:
            raise ValueError(f"{path}: entry name {Path(path).stem!r} given twice")
        ctrls[Path(path).stem] = design.controller


def _leaderboard(args: argparse.Namespace) -> int:
    from ..analysis import realaigym as rg
    from ..analysis.realaigym import (
        ENTRIES,
        leaderboard_run,
        leaderboard_table,
        make_entry,
    )
    from ..params import AcrobotParams

    v = args.version
    params = AcrobotParams.realaigym(v)
    out = Path(args.out) if args.out else None
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
    ctrls = {name: make_entry(name, params, v) for name in args.entries}
    _add_designs(ctrls, args.design, params, f"RealAIGym's {v} plant")
    runs = {name: leaderboard_run(params, ctrl, v) for name, ctrl in ctrls.items()}
    header, rows, source = leaderboard_table(v, runs)
    table = _table(header, rows, args.format)
    if args.format == "text":
        print(f"acrobot realaigym leaderboard {v}: AcrobotParams.realaigym({v!r}), hanging "
              "start, 10 s, RK4 dt = 2 ms, |τa| <= 6 N m; sorted by RealAI Score")  # fmt: skip
    print(table, end="")
    if args.format == "text":
        print(f"published rows: {source}")
        print("units: " + rg.UNIT_NOTES["velocity_cost"])
        for name in runs:
            print(f"  {name}: {ENTRIES.get(name, 'design file')}")
    if out is not None:
        from ..viz.realaigym import plot_timeseries

        (out / "leaderboard.md").write_text(_table(header, rows, "md") + f"\nPublished: {source}\n")
        (out / "leaderboard.csv").write_text(_table(header, rows, "csv"))
        for name, run in runs.items():
            d = out / name
            d.mkdir(exist_ok=True)
            (d / "sim_swingup.csv").write_text(rg.to_csv_text(run.trajectory))
            fig = plot_timeseries(run.trajectory, title=f"{name} ({v}, score {run.score:.3f})")
            fig.savefig(d / "timeseries.png", dpi=110)
        _note(args, f"wrote {out}/leaderboard.md, leaderboard.csv, <entry>/sim_swingup.csv, "
              "<entry>/timeseries.png")  # fmt: skip
    return 0


def _global(args: argparse.Namespace) -> int:
    from ..analysis import realaigym as rg
    from ..analysis.realaigym import ENTRIES, global_policy, global_table, make_entry
    from ..params import AcrobotParams

    if args.seed < 0:
        raise ValueError(f"--seed must be >= 0, got {args.seed}")
    from ..analysis.realaigym import GlobalPolicyConfig
    from ..integrate import steps

    cfg = GlobalPolicyConfig()
    n_entries = len(args.entries) + len(args.design)
    check_request(args, states=args.episodes * n_entries, bytes_per_state=BYTES_PER_EPISODE,
                  fixed_bytes=RECORD_BYTES * n_entries,
                  steps_per_state=steps(cfg.t_final, cfg.dt), max_steps=MAX_TOTAL_STEPS,
                  what="episodes")  # fmt: skip
    params = AcrobotParams.realaigym("v2")
    ctrls = {name: make_entry(name, params, "v3") for name in args.entries}
    _add_designs(ctrls, args.design, params, "RealAIGym's v2 plant")
    out = Path(args.out) if args.out else None
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
    results = {
        name: global_policy(params, ctrl, args.episodes, args.seed, legacy=args.legacy_seed)
        for name, ctrl in ctrls.items()
    }
    header, rows, source = global_table(params, results)
    if args.format == "text":
        print(
            "acrobot realaigym global: AcrobotParams.realaigym('v2'), 60 s from hanging, "
            "15 resets (PID + gravity compensation on both joints, 0.2 s) to uniform "
            f"random angles; seed {args.seed}{' (legacy draws)' if args.legacy_seed else ''}"
        )
    print(_table(header, rows, args.format), end="")
    if args.format == "text":
        print(f"published rows (one episode each, np.random.seed(777)): {source}")
        for name, res in results.items():
            n_steps = float(args.episodes * len(res.record.t))  # episode 0's length
            what = ENTRIES.get(name, "design file")
            print(f"  {name}: {what}; {res.diverged.sum()} diverged; "
                  f"{args.episodes / res.seconds:.1f} episodes/s ({n_steps / res.seconds:.3g} "
                  "steps/s)")  # fmt: skip
    if out is not None:
        from ..viz.realaigym import plot_timeseries

        (out / "global.md").write_text(_table(header, rows, "md") + f"\nPublished: {source}\n")
        (out / "global.csv").write_text(_table(header, rows, "csv"))
        for name, res in results.items():
            d = out / name
            d.mkdir(exist_ok=True)
            (d / "sim_swingup.csv").write_text(rg.to_csv_text(res.record))
            fig = plot_timeseries(res.record, title=f"{name}: global policy, episode 0 "
                                  f"(score {res.score[0]:.3f})")  # fmt: skip
            fig.savefig(d / "timeseries.png", dpi=110)
        _note(args, f"wrote {out}/global.md, global.csv, <entry>/sim_swingup.csv, "
              "<entry>/timeseries.png")  # fmt: skip
    return 0


def run(args: argparse.Namespace) -> int:
    """Dispatch to the action."""
    if args.action == "score":
        return _score(args)
    if args.action == "leaderboard":
        return _leaderboard(args)
    return _global(args)
