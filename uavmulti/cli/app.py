"""The ``uavmulti`` command line: validate, evaluate, train, plot, render, sweep.

Every error a user can cause (a bad scenario file, a bad option, an unreadable results file)
ends with one line ``uavmulti: error: ...`` on stderr naming the file or option and exit status
2, never a traceback; Ctrl-C ends with exit status 130, and a reader of stdout that goes away
(``| head``) ends it quietly with status 1. Progress goes to stderr
(:func:`uavmulti.console.progress_bar`: a bar on a terminal, plain lines elsewhere). ``--n-uavs``
on a scenario family must be one of the team sizes it draws
(:func:`~uavmulti.cli.arg_types.check_team_size`). Heavy modules (matplotlib, torch) load only in the
subcommands that need them.

``evaluate`` and ``render`` run a ``dqn`` policy with torch on
:data:`~uavmulti.cli.policy_options.DQN_THREADS` thread(s)
(:func:`~uavmulti.cli.policy_options.torch_threads_for`; put back afterwards): a conv network's
Q-values for a batch of several UAVs can differ in the last bits between thread counts, so
results are reproducible bit for bit only with a fixed count. Other policies never import torch.

``evaluate`` and ``render`` take ``--set KEY=VALUE`` for both the scenario and the policy: a key
with a dot, ``POLICY.OPTION`` (``lookahead.horizon=3``), is a keyword option of the policy
(:func:`uavmulti.policies.make_policy`); any other key (``slots``, ``users__count``) overrides a
scenario field.
"""

from __future__ import annotations

import argparse
import importlib
import json
import math
import os
import re
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any, NoReturn

from ..arg_types import non_negative_int, positive_float, positive_int
from ..console import plural
from ..rl.device import DEVICES
from .arg_types import check_team_size
from .errors import EXIT_INTERRUPTED, EXIT_USAGE, CLIError
from .policy_options import build_policy, split_overrides, torch_threads_for
from .text import describe_scenario, results_table

__all__ = ["main", "build_parser", "parse_overrides", "run"]

PROG = "uavmulti"
#: Exit status when stdout's reader goes away (a closed pipe), as Python's documentation has it.
EXIT_BROKEN_PIPE = 1


class _Parser(argparse.ArgumentParser):
    """argparse, but a usage error is one line naming the subcommand and the option (exit 2):
    ``uavmulti: error: evaluate: --seed: expected a non-negative integer, got -5``."""

    def error(self, message: str) -> NoReturn:
        cmd = self.prog.partition(" ")[2]
        where = f"{cmd}: " if cmd else ""
        message = re.sub(r"^argument ([^:\s]+)(?:/[^:\s]+)*: ", r"\1: ", message)
        self.exit(EXIT_USAGE, f"{PROG}: error: {where}{message} (see `{self.prog} --help`)\n")


def parse_overrides(items: Sequence[str] | None) -> dict[str, Any]:
    """:func:`uavmulti.scenario.parse_overrides`, its errors as :class:`CLIError`."""
    from ..scenario import ScenarioError
    from ..scenario import parse_overrides as parse

    try:
        return parse(items)
    except ScenarioError as exc:
        raise CLIError(str(exc)) from None


def _scenario_with_overrides(name: str, overrides: dict[str, Any]):
    from ..scenario import load_scenario

    scn = load_scenario(name)
    return scn.replace(**overrides) if overrides else scn


# --------------------------------------------------------------------------- validate
def cmd_validate(args: argparse.Namespace) -> int:
    overrides = parse_overrides(args.set)
    for name in args.scenario:
        scn = _scenario_with_overrides(name, overrides)
        # a scenario family (uavmulti.scenario.ScenarioFamily) prints its ranges
        print(scn.summary() if hasattr(scn, "family") else describe_scenario(scn))
    return 0


# --------------------------------------------------------------------------- evaluate
def _episode_inputs(args: argparse.Namespace) -> tuple[Any, dict[str, Any], dict[str, Any]]:
    """``(scenario, scenario overrides, policy options)`` of ``evaluate`` and ``render``; a bad
    name, file, override or model path fails here, before any work."""
    overrides, options = split_overrides(parse_overrides(args.set), args.policy)
    if "n_uavs" in overrides:  # the keyword of the env itself: one way to give it
        raise CLIError(
            "--set n_uavs: give the team size with --n-uavs K (a family's range with "
            "--set family__uavs=[LOW,HIGH])"
        )
    scn = _scenario_with_overrides(args.scenario, {})
    check_team_size(scn.replace(**overrides) if overrides else scn, args.n_uavs)
    if args.model is not None and not Path(args.model).is_file():
        raise CLIError(f"--model {args.model}: no such file")
    return scn, overrides, options


def cmd_evaluate(args: argparse.Namespace) -> int:
    from ..analysis.evaluation import evaluate

    _check_out(args.out, (".json",))
    scn, overrides, options = _episode_inputs(args)
    with torch_threads_for(args.policy):
        policy = build_policy(args, options)  # evaluate adds what it needs (Policy.env_overrides)
        results = evaluate(
            scn,
            policy,
            episodes=args.episodes,
            seed=args.seed,
            n_uavs=args.n_uavs,
            out=args.out,
            progress=not args.no_progress,
            overrides=overrides or None,
            gap=args.gap,
            oracle_time_limit=args.oracle_time_limit,
        )
    print(results_table(results))
    print(f"wrote {args.out}")
    return 0


def _check_out(out: str, suffixes: tuple[str, ...]) -> None:
    p = Path(out)
    if p.suffix.lower() not in suffixes:
        raise CLIError(f"--out {out}: expected a {' or '.join(suffixes)} file name")
    if p.is_dir():
        raise CLIError(f"--out {out}: is a folder")


# --------------------------------------------------------------------------- plot
def cmd_plot(args: argparse.Namespace) -> int:
    from ..analysis.figures import plot_results

    written = plot_results(args.results, args.out)
    for p in written:
        print(f"wrote {p}")
    return 0


# --------------------------------------------------------------------------- render
def cmd_render(args: argparse.Namespace) -> int:
    from ..analysis.evaluation import run_episode
    from ..envs.coverage import CoverageParallelEnv
    from ..policies import with_policy_overrides

    _check_out(args.out, (".png", ".gif"))
    scn, overrides, options = _episode_inputs(args)
    with torch_threads_for(args.policy):
        policy = build_policy(args, options)
        # what the policy needs (a generalist's observation) under --set
        env = CoverageParallelEnv(
            scn, n_uavs=args.n_uavs, **with_policy_overrides(policy, scn, overrides)
        )
        res = run_episode(env, policy, args.seed)
    k = env.n_uavs
    head = f"{env.scenario.name} · {policy.name} · {plural(k, 'UAV')} · seed {args.seed}"
    from ..envs import rendering

    if args.out.lower().endswith(".gif"):
        rendering.save_episode_gif(
            env, args.out, title=head + "\n{users}/{n_users} users, slot {t}/{slots}", fps=args.fps
        )
    else:
        title = f"{head}\n{res.distinct_users}/{env.n_users} distinct users in {env.slots} slots"
        rendering.save_episode_png(env, args.out, title=title)
    delay = "n/a" if math.isnan(res.avg_delay) else f"{res.avg_delay:.2f}"
    print(
        f"{policy.name} on {env.scenario.name}, seed {args.seed}: {res.distinct_users}/{env.n_users} "
        f"distinct users, mean delay {delay} slots"
    )
    print(f"wrote {args.out}")
    return 0


# --------------------------------------------------------------------------- train
def _add_train(sub: argparse._SubParsersAction, wanted: bool) -> None:
    """The ``train`` subcommand from :mod:`uavmulti.cli.train_args` (imported only when asked for:
    it loads torch and SB3)."""
    helptext = (
        "train a policy: DQN, PPO or MaskablePPO (stable-baselines3 through SuperSuit), or"
        " MAPPO, IPPO, QMIX, VDN or IQL (BenchMARL)"
    )
    if not wanted:
        p = sub.add_parser("train", help=helptext, description=helptext)
        p.add_argument("rest", nargs=argparse.REMAINDER, help=argparse.SUPPRESS)
        p.set_defaults(func=_train_unavailable, train_error=None)
        return
    try:
        training = importlib.import_module("uavmulti.cli.train_args")
    except ModuleNotFoundError as exc:
        if not (exc.name or "").startswith("uavmulti"):
            raise
        p = sub.add_parser(
            "train", help=helptext, description=helptext + " (not available in this version)"
        )
        p.add_argument("rest", nargs=argparse.REMAINDER, help=argparse.SUPPRESS)
        p.set_defaults(func=_train_unavailable, train_error=f"{exc.name} is missing")
        return
    p = sub.add_parser(
        "train",
        help=helptext,
        description=helptext + "; writes a run folder with model.zip, checkpoints, the learning "
        "curve, evaluation results and report.md.",
    )
    training.add_train_arguments(p)
    p.set_defaults(func=training.cmd_train)


def _train_unavailable(args: argparse.Namespace) -> int:
    why = getattr(args, "train_error", None) or "uavmulti.cli.train_args is missing"
    raise CLIError(f"train: training is not available in this version ({why})")


# --------------------------------------------------------------------------- parser
def _policy_names() -> list[str]:
    from ..policies import policy_names

    return policy_names()


def _command_of(argv: Sequence[str]) -> str | None:
    for a in argv:
        if not a.startswith("-"):
            return a
    return None


def _episode_parser(
    sub: argparse._SubParsersAction,
    name: str,
    helptext: str,
    description: str,
    policies: list[str],
    seed_help: str,
    episodes: bool,
) -> argparse.ArgumentParser:
    """The parser of ``evaluate`` or ``render`` with the arguments both take: what to run, with
    which policy."""
    p = sub.add_parser(name, help=helptext, description=description)
    p.add_argument("scenario", metavar="SCENARIO", help="a YAML file or a bundled name")
    p.add_argument(
        "--policy",
        required=True,
        choices=policies,
        metavar="P",
        help=f"one of {', '.join(policies)}",
    )
    if episodes:
        p.add_argument("--episodes", type=positive_int, default=100, help="episodes (default 100)")
    p.add_argument("--seed", type=non_negative_int, default=0, help=seed_help)
    p.add_argument(
        "--n-uavs", type=positive_int, default=None, metavar="K", help="override uavs.count"
    )
    p.add_argument(
        "--model", default=None, metavar="FILE", help="model file (policy dqn or learned)"
    )
    p.add_argument(
        "--allow-other-scenario",
        action="store_true",
        help="evaluate a dqn model on a scenario other than the one it was trained on",
    )
    p.add_argument(
        "--oracle-time-limit",
        type=positive_float,
        default=None,
        metavar="SEC",
        help="optional wall-clock cap per episode for the oracle (with --gap or --policy oracle); "
        "results are then not reproducible (default: deterministic work budgets)",
    )
    p.add_argument(
        "--device",
        choices=list(DEVICES),
        default=None,
        help="torch device of a dqn policy: cpu (the default; results reproducible bit for "
        "bit), auto (a CUDA GPU when torch sees one) or cuda",
    )
    p.add_argument(
        "--set",
        action="append",
        metavar="KEY=VALUE",
        help="override a scenario field (slots=20, users__count=50) or set an option of the "
        "policy as POLICY.OPTION=VALUE (lookahead.horizon=3; an option of another policy or an "
        "unknown one is an error); repeatable",
    )
    return p


def build_parser(argv: Sequence[str] = ()) -> argparse.ArgumentParser:
    """The argument parser; ``argv`` decides whether the (heavy) ``train`` options are loaded."""
    from .. import __version__

    parser = _Parser(
        prog=PROG,
        description="UAV-mounted base stations covering ground users: scenarios, baselines, DQN, oracle.",
        epilog="Scenarios are YAML files or bundled names such as paper/large_var_k4 "
        "(`uavmulti validate --list`).",
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True
    policies = _policy_names()

    # validate
    p = sub.add_parser(
        "validate",
        help="check scenario files and print a one-line summary of each",
        description="Check scenario files (paths or bundled names); print one line each.",
    )
    p.add_argument("scenario", nargs="*", metavar="SCENARIO", help="a YAML file or a bundled name")
    p.add_argument("--list", action="store_true", help="list the bundled scenario names and exit")
    p.add_argument(
        "--set", action="append", metavar="KEY=VALUE", help="override a scenario field (repeatable)"
    )
    p.set_defaults(func=cmd_validate)

    # evaluate
    p = _episode_parser(
        sub,
        "evaluate",
        "run a policy for E episodes and write a results file (format: docs/model.md)",
        "Run a policy on episodes with seeds seed..seed+E-1 and write the results JSON (its "
        "format: docs/model.md); prints a short table.",
        policies,
        seed_help="episode i uses seed SEED+i (default 0)",
        episodes=True,
    )
    p.add_argument(
        "--gap",
        action="store_true",
        help="also solve each episode with the oracle and report the gap",
    )
    p.add_argument("--out", required=True, metavar="FILE.json", help="results file to write")
    p.add_argument(
        "--no-progress",
        action="store_true",
        help="no progress report (a bar on a terminal, a line per tenth of the episodes in a "
        "pipe or a log)",
    )
    p.set_defaults(func=cmd_evaluate)

    # train
    _add_train(sub, wanted=_command_of(argv) == "train")

    # plot
    p = sub.add_parser(
        "plot",
        help="draw the ccdf, delay cdf, coverage curve (and gap) of results files",
        description="Figures like the paper's Figs. 3-8, one line per results file, "
        "and summary.md.",
    )
    p.add_argument("results", nargs="+", metavar="RESULTS.json", help="results files of `evaluate`")
    p.add_argument("--out", required=True, metavar="DIR", help="folder for the PNGs and summary.md")
    p.set_defaults(func=cmd_plot)

    # render
    p = _episode_parser(
        sub,
        "render",
        "draw one episode (Fig. 1 style) as a PNG, or animate it as a GIF",
        "Run one episode and draw the area, hover points, users, coverage circles and "
        "trajectories; a .gif output animates slot by slot.",
        policies,
        seed_help="episode seed (default 0)",
        episodes=False,
    )
    p.add_argument("--fps", type=positive_int, default=4, help="GIF frames per second (default 4)")
    p.add_argument("--out", required=True, metavar="FILE.png|FILE.gif", help="image to write")
    p.set_defaults(func=cmd_render)

    # sweep
    from ..experiments.command import add_sweep_command

    add_sweep_command(sub)
    return parser


def _run(args: argparse.Namespace) -> int:
    if args.command == "validate":
        if args.list:
            from ..scenario import bundled_scenarios

            print("\n".join(bundled_scenarios()))
            return 0
        if not args.scenario:
            raise CLIError("validate: give at least one SCENARIO (or --list)")
    return int(args.func(args) or 0)


def _one_line(exc: BaseException) -> str:
    msg = str(exc) or exc.__class__.__name__
    if isinstance(exc, OSError) and exc.filename is not None and str(exc.filename) not in msg:
        msg = f"{exc.filename}: {msg}"
    elif isinstance(exc, OSError) and exc.strerror and exc.filename is not None:
        msg = f"{exc.filename}: {exc.strerror}"
    return " ".join(msg.split())


def _stdout_closed() -> int:
    """The reader of stdout went away (``uavmulti validate --list | head -1``): stop quietly.
    Python's documented way: point stdout at devnull, so the flush at exit cannot fail again."""
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, sys.stdout.fileno())
    return EXIT_BROKEN_PIPE


def main(argv: Sequence[str] | None = None) -> int:
    """Run the CLI; return the exit status (0 ok, 2 user error, 130 interrupted, 1 when the
    reader of stdout went away)."""
    argv = list(sys.argv[1:] if argv is None else argv)
    try:
        parser = build_parser(argv)
        args = parser.parse_args(argv)
        code = _run(args)
        sys.stdout.flush()  # a closed pipe fails here, inside the handlers, not at exit
        return code
    except BrokenPipeError:
        return _stdout_closed()
    except SystemExit as exc:  # argparse (--help, usage errors)
        code = exc.code
        return code if isinstance(code, int) else (0 if code is None else EXIT_USAGE)
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except (CLIError, ValueError, OSError, json.JSONDecodeError, RuntimeError) as exc:
        if os.environ.get("UAVMULTI_DEBUG"):
            raise
        print(f"{PROG}: error: {_one_line(exc)}", file=sys.stderr)
        return EXIT_USAGE
    except Exception as exc:  # a bug, not a user error: still one line, but say so
        if os.environ.get("UAVMULTI_DEBUG"):
            raise
        print(
            f"{PROG}: internal error: {exc.__class__.__name__}: {_one_line(exc)} "
            "(set UAVMULTI_DEBUG=1 for the traceback)",
            file=sys.stderr,
        )
        return 1


def run() -> None:
    """The ``uavmulti`` command (and ``python -m uavmulti``): :func:`main`, then exit with its
    status. After an interrupt (130) everything the command keeps is already written (each file
    atomically), and the process exits at once without the interpreter's final joins: a sweep's
    stopped process pool can leave a thread of :mod:`concurrent.futures` that never ends, and
    waiting for it at exit would hang the command after it said "interrupted"."""
    code = main()
    if code == EXIT_INTERRUPTED:
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(code)
    raise SystemExit(code)
