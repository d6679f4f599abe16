"""The ``uavmulti sweep`` and ``uavmulti sweep-readme`` subcommands.

``uavmulti sweep SWEEP.yaml --out DIR [--backend local|ray] [--workers N] [--address ADDR]``
checks the whole sweep file first (a one-line error, exit 2, before any cell starts), then runs
the unfinished cells, one progress line per finished cell on stderr, and ends with the table
and the aggregate (summary, figures, reproduction). Rerunning the same command resumes:
finished cells are never recomputed. Ctrl-C or SIGTERM stops (exit 130) keeping every finished
cell; a second run into a folder in use is refused. ``--allow-large`` lets a sweep whose
episode files would pass 20 GiB run (:mod:`.check`). Exit
0 when every cell is done, 1 when some cell failed (each named on stderr). ``--aggregate-only``
runs no cell: it rewrites the table and the aggregate from the finished cells.

``uavmulti sweep-readme RESULTS README.md [--from DIR] [--name NAME] [--check]`` writes the
tables of the results folder RESULTS into README.md between its ``<!-- sweep:NAME:begin -->``
and ``<!-- sweep:NAME:end -->`` lines (NAME: RESULTS's folder name); ``--from`` first copies a
finished sweep's small files (tables, reproduction, figures) into RESULTS; ``--check`` writes
nothing and exits 1 when the block differs (:mod:`.readme`). Both subcommands are added by
:func:`add_sweep_command`. Errors are ValueErrors, which the command line prints as one line.
"""

from __future__ import annotations

import argparse
import os
import sys

from ..arg_types import positive_int

__all__ = ["add_sweep_command", "run_sweep_command", "run_sweep_readme_command"]

HELP = "run a sweep file: scenarios × team sizes × policies × seeds, resumable"


def add_sweep_command(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Add ``sweep`` and ``sweep-readme`` to the subcommands ``sub``; the ``sweep`` parser."""
    p = sub.add_parser(
        "sweep",
        help=HELP,
        description=HELP + ". Writes DIR/cells/<id>/ per cell (results.json, cell.json, "
        "model.zip where trained), DIR/table.csv, DIR/summary.md, DIR/figures/ and, for the "
        "paper's sweep, DIR/reproduction.md.",
    )
    p.add_argument("sweep", metavar="SWEEP.yaml", help="the sweep file")
    p.add_argument("--out", required=True, metavar="DIR", help="folder of the sweep's results")
    p.add_argument(
        "--backend",
        choices=("local", "ray"),
        default="local",
        help="local: a process pool on this machine (default); ray: Ray tasks",
    )
    p.add_argument(
        "--workers",
        type=positive_int,
        default=None,
        metavar="N",
        help="worker processes (local) or CPUs of a local Ray instance (default: the CPUs here)",
    )
    p.add_argument(
        "--address",
        default=None,
        metavar="ADDR",
        help="an existing Ray cluster (auto, or host:port); only with --backend ray",
    )
    p.add_argument(
        "--allow-large",
        action="store_true",
        help="run a sweep whose episode files would pass the bound (20 GiB; the estimate is "
        "printed first)",
    )
    p.add_argument(
        "--aggregate-only",
        action="store_true",
        help="run no cell: rewrite table.csv, summary.md, figures/ and reproduction.md from "
        "the finished cells",
    )
    p.set_defaults(func=run_sweep_command)
    _add_readme_command(sub)
    return p


def _add_readme_command(sub: argparse._SubParsersAction) -> None:
    text = "write a sweep's result tables into a README between marker lines"
    p = sub.add_parser(
        "sweep-readme",
        help=text,
        description=text + ": the block between <!-- sweep:NAME:begin --> and "
        "<!-- sweep:NAME:end --> is generated from RESULTS (table.csv, summary.md, "
        "reproduction.md, figures/).",
    )
    p.add_argument("results", metavar="RESULTS", help="the results folder (docs/results/paper)")
    p.add_argument("readme", metavar="README.md", help="the file with the marker lines")
    p.add_argument(
        "--from",
        dest="source",
        default=None,
        metavar="DIR",
        help="first copy the tables and figures of the finished sweep DIR into RESULTS",
    )
    p.add_argument("--name", default=None, help="the markers' name (default: RESULTS's name)")
    p.add_argument(
        "--check", action="store_true", help="write nothing; exit 1 when the block differs"
    )
    p.set_defaults(func=run_sweep_readme_command)


def run_sweep_readme_command(args: argparse.Namespace) -> int:
    """Run ``uavmulti sweep-readme``: 0 when written or up to date, 1 when ``--check`` finds
    the block out of date."""
    from pathlib import Path

    from .readme import collect, update_readme

    results, readme = Path(args.results), Path(args.readme)
    name = args.name or results.resolve().name
    if args.source and args.check:
        raise ValueError("sweep-readme: --check compares, --from writes: give one of them")
    if args.source:
        n = len(collect(Path(args.source), results))
        print(f"copied {n} files into {results}")
    changed = update_readme(results, readme, name, check=args.check)
    if args.check:
        if changed:
            print(f"{readme}: the {name} block differs from what {results} gives", file=sys.stderr)
            return 1
        print(f"{readme}: the {name} block is up to date")
        return 0
    print(f"{readme}: the {name} block {'rewritten' if changed else 'already up to date'}")
    return 0


def run_sweep_command(args: argparse.Namespace) -> int:
    """Run ``uavmulti sweep``; the exit status (module docstring)."""
    from . import runner
    from .spec import load_sweep

    if args.address and args.backend != "ray":
        raise ValueError("sweep: --address is for --backend ray")
    sweep = load_sweep(args.sweep)
    if args.aggregate_only:
        n = runner.aggregate_sweep(sweep, args.out)
        print(f"{n} finished cells aggregated")
        _say_files(args.out)
        return 0
    workers = args.workers or max(1, len(os.sched_getaffinity(0)))
    outcome = runner.run_sweep(
        sweep,
        args.out,
        args.backend,
        workers,
        args.address,
        log=runner.progress,
        allow_large=args.allow_large,
    )
    for cell_id, error in outcome.failed.items():
        print(f"uavmulti: cell {cell_id} failed: {error}", file=sys.stderr)
    _say_files(args.out)
    return 0 if outcome.complete else 1


def _say_files(out: str) -> None:
    print(f"table: {os.path.join(out, 'table.csv')}")
    print(f"summary: {os.path.join(out, 'summary.md')}")
    if os.path.isdir(os.path.join(out, "figures")):
        print(f"figures: {os.path.join(out, 'figures')}")
    if os.path.isfile(os.path.join(out, "reproduction.md")):
        print(f"reproduction: {os.path.join(out, 'reproduction.md')}")
