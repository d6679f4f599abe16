"""Training from a command line: :class:`TrainArgs`, the one way from arguments to a TrainConfig.

``uavmulti train`` and the ``train/`` scripts parse a :class:`TrainArgs` dataclass (the scripts
extend it with their own fields) through :mod:`uavmulti.cli.dataclass_cli`, turn it into a
:class:`~uavmulti.rl.config.TrainConfig` with :func:`config_from_args`, and run
:func:`train_and_report`: train (:func:`uavmulti.rl.train.train_run`), draw the learning
curve, evaluate the model beside the baselines and write ``report.md``
(:func:`uavmulti.analysis.report.evaluate_and_report`).
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..arg_types import non_negative_float, non_negative_int, positive_float, positive_int
from ..rl.config import (
    KEEP_BEST_BY,
    PRESETS,
    TrainConfig,
    bundled_table_default,
    preset,
    replace_config,
    scenario_overrides,
    varying_team,
)
from ..rl.device import DEVICES
from ..rl.greedy import TEAM_DECODES
from ..rl.learners import ALGOS, check_algo
from ..rl.networks import NETWORKS
from ..rl.train import TrainOutcome, train_run
from ..scenario import parse_overrides
from .arg_types import check_team_size
from .dataclass_cli import add_dataclass_arguments, from_namespace
from .errors import EXIT_INTERRUPTED, CLIError

__all__ = [
    "NET_CHOICES",
    "TrainArgs",
    "add_train_arguments",
    "config_from_args",
    "cmd_train",
    "run_script",
    "train_and_report",
]

#: The network names a ``--net`` flag accepts.
NET_CHOICES: list[str] = sorted(NETWORKS)


class _ByPreset:
    """``{by.FIELD}`` in a help text: the field's value per preset, presets that agree named
    together (``0 for default and paper, 30,000 for generalist``; ``200 for every preset``)."""

    def __init__(self, configs: dict[str, TrainConfig]) -> None:
        self._configs = configs

    def __getattr__(self, name: str) -> str:
        groups: dict[str, list[str]] = {}
        for preset_name, cfg in self._configs.items():
            groups.setdefault(_value_text(getattr(cfg, name)), []).append(preset_name)
        if len(groups) == 1:
            return f"{next(iter(groups))} for every preset"
        return ", ".join(f"{v} for {' and '.join(names)}" for v, names in groups.items())


def _value_text(value: Any) -> str:
    if isinstance(value, bool) or not isinstance(value, int | float):
        return str(value)
    return f"{value:,}" if isinstance(value, int) else f"{value:g}"


def preset_help_values() -> dict[str, Any]:
    """What the help texts of :class:`TrainArgs` quote: each preset's configuration by name
    (``{generalist.pretrain_steps:,}``) and ``by`` (``{by.n_envs}``, see :class:`_ByPreset`),
    read from :data:`~uavmulti.rl.config.PRESETS` when the parser is built."""
    configs = {name: preset(name) for name in PRESETS}
    return {**configs, "by": _ByPreset(configs)}


#: The dataclass defaults (what every preset starts from): the arguments that no preset changes
#: default to them.
_BASE = TrainConfig()

#: What the ``--algo`` help quotes.
_ALGO_HELP = {"done": ", ".join(ALGOS)}

#: Field metadata of a help text that quotes the presets.
_QUOTES = {"help_values": preset_help_values}


@dataclass
class TrainArgs:
    """The command-line arguments of a training run (None: the preset's or the scenario's)."""

    scenario: str = _BASE.scenario
    """bundled scenario name (paper/large_var_k4) or YAML file"""
    algo: str = field(default=_BASE.algo, metadata={"help_values": lambda: _ALGO_HELP})
    """learner, one network shared by every UAV: {done} (maskable_ppo, PPO choosing among the legal moves only, needs the maskable extra: pip install "uavmulti[maskable]"; mappo, ippo, qmix, vdn and iql need the marl extra: pip install "uavmulti[marl]")"""
    preset: str = field(default=_BASE.preset, metadata={"choices": sorted(PRESETS), **_QUOTES})
    """hyperparameter preset: default (ours, measured), paper (the paper's CNN, lr {paper.lr:g}, {paper.episodes} episodes) or generalist (an informed DQN on the {generalist.obs} observation that learns from a planner first — the look-ahead, or the coordinated planner on a family whose lattice varies (docs/generalist.md): {generalist.demo_episodes} planner episodes per team size, {generalist.pretrain_steps:,} pre-training steps, {generalist.dagger_rounds} DAgger rounds; then {generalist.timesteps:,} transitions on every team size of a family)"""
    net: str | None = field(default=None, metadata={"choices": NET_CHOICES, **_QUOTES})
    """network: mlp, cnn (the paper's), rnn (GRU over the history) or map (CNN over map grids); default: the preset's, {by.net}"""
    episodes: int | None = field(default=None, metadata={"type": positive_int, **_QUOTES})
    """training episodes (default: the preset's, {default.episodes:,} for default, {paper.episodes:,} for paper; the generalist counts transitions, see --timesteps)"""
    timesteps: int | None = field(default=None, metadata={"type": positive_int, **_QUOTES})
    """training budget in transitions over all UAVs and env copies instead of episodes (for scenario families, whose T varies; the generalist's: {generalist.timesteps:,}); --episodes without it replaces a preset's"""
    seed: int = field(default=_BASE.seed, metadata={"type": non_negative_int})
    """seed of the network, replay sampling and training envs (part of the run folder's name)"""
    n_uavs: int | None = field(default=None, metadata={"type": positive_int})
    """number of UAVs, one network shared by all (default: the scenario's uavs.count; for a scenario family one of the team sizes it draws)"""
    obs: str | None = field(default=None, metadata=_QUOTES)
    """observation mode: paper, team (paper rows + the others' relative positions + the UAV's index), map, demand (informed: where the unserved users are) or demand_pyramid (informed, one shape on every world); default: the scenario's, {generalist.obs} for generalist"""
    n_envs: int | None = field(default=None, metadata={"type": positive_int, **_QUOTES})
    """env copies stepped together (default: the preset's, {by.n_envs})"""
    lr: float | None = field(default=None, metadata={"type": positive_float, **_QUOTES})
    """initial learning rate (default: the preset's, {by.lr})"""
    eval_episodes: int | None = field(default=None, metadata={"type": non_negative_int, **_QUOTES})
    """evaluation episodes per policy after training (seeds eval_seed..; 0: no evaluation; default: the preset's, {by.eval_episodes})"""
    eval_seed: int | None = field(default=None, metadata={"type": non_negative_int, **_QUOTES})
    """first evaluation seed (episode i uses eval_seed + i, the same for every policy; default: the preset's, {by.eval_seed})"""
    out: str | None = None
    """run folder (default runs_dir/<scenario>__<algo>-<net>__<seed>)"""
    runs_dir: str = _BASE.runs_dir
    """parent folder of the run folders named automatically"""
    resume: bool = _BASE.resume
    """continue from the run folder's last checkpoint (exactly; a finished run is left as it is)"""
    set: list[str] = field(default_factory=list, metadata={"metavar": "FIELD=VALUE"})
    """scenario override, e.g. --set slots=20 (repeatable)"""
    progress: bool = _BASE.progress
    """report progress on stderr: a bar on a terminal, plain lines in a pipe or a log"""
    demo_episodes: int | None = field(default=None, metadata={"type": non_negative_int, **_QUOTES})
    """planner (demo_expert) episodes per team size to learn from first (0: none; default: the preset's, {by.demo_episodes})"""
    pretrain_steps: int | None = field(default=None, metadata={"type": non_negative_int, **_QUOTES})
    """gradient steps on the demonstrations alone before the DQN's own training, and again after each DAgger round (default: the preset's, {by.pretrain_steps})"""
    demo_weight: float | None = field(
        default=None, metadata={"type": non_negative_float, **_QUOTES}
    )
    """weight of the demonstrations' loss (TD and large margin) beside the replay's TD loss in the DQN's own training: lower lets the DQN leave the planner's choices sooner (default: the preset's, {by.demo_weight})"""
    demo_also: str | None = field(default=None, metadata=_QUOTES)
    """more scenarios or families, comma-separated, the planner also demonstrates on (at their own team sizes, in every DAgger round), e.g. families/paper_like so that a model of a city family keeps the paper's 1 km world; '' for none (default: the preset's, {by.demo_also})"""
    demo_also_probes: int | None = field(
        default=None, metadata={"type": non_negative_int, **_QUOTES}
    )
    """probe episodes on each of --demo-also beside the probes on the training scenario, so that the weights kept serve those worlds too (best judged with --keep-best-by share; default: the preset's, {by.demo_also_probes})"""
    keep_best_by: str | None = field(
        default=None, metadata={"choices": list(KEEP_BEST_BY), **_QUOTES}
    )
    """what makes a probe the best so far, whose weights are kept: users (mean distinct users over its episodes) or share (mean share of each episode's users covered: every episode counts alike) (default: the preset's, {by.keep_best_by})"""
    team_decode: str | None = field(
        default=None, metadata={"choices": list(TEAM_DECODES), **_QUOTES}
    )
    """how the run reads the team's Q-values where it flies the network itself (the DAgger rounds, the probes, the report): argmax (each UAV its own) or distinct (no two UAVs to one hover point in a slot); recorded in the model, whose dqn policy then decodes so by default (default: the preset's, {by.team_decode})"""
    device: str = field(default=_BASE.device, metadata={"choices": list(DEVICES)})
    """torch device of training: auto (a CUDA GPU when torch sees one, else the CPU), cpu or cuda (an error without a GPU); results on the CPU are reproducible bit for bit on the same machine and library build"""
    ppo_n_steps: int | None = field(default=None, metadata={"type": positive_int})
    """PPO: vector steps per rollout (default: 4 episodes of the scenario's T, so every rollout starts at a clean point for checkpoints)"""
    ppo_epochs: int = field(default=_BASE.ppo_epochs, metadata={"type": positive_int})
    """PPO: passes over each rollout"""
    ppo_lr: float = field(default=_BASE.ppo_lr, metadata={"type": positive_float})
    """PPO: Adam learning rate (constant)"""
    ent_coef: float = field(default=_BASE.ent_coef, metadata={"type": non_negative_float})
    """PPO: weight of the entropy bonus"""
    bundled_table: bool | None = field(default=None, metadata=_QUOTES)
    """end the report with a table over every bundled scenario: the model beside greedy, greedy-seq, the look-ahead planner and the oracle (minutes of evaluation); default: on for a generalist run with the preset's full budget ({generalist.timesteps:,} transitions, {generalist.demo_episodes} planner episodes per team size, {generalist.pretrain_steps:,} pre-training steps), off for a smaller try and for the other presets"""


def add_train_arguments(parser: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """The arguments of ``uavmulti train SCENARIO ...`` (:class:`TrainArgs`, scenario positional)."""
    return add_dataclass_arguments(parser, TrainArgs, positional=("scenario",))


def config_from_args(
    args: TrainArgs | argparse.Namespace,
    overrides: dict[str, Any] | None = None,
    **changes: Any,
) -> TrainConfig:
    """The :class:`TrainConfig` of the arguments: the preset with the arguments given applied.

    ``overrides`` are added to the ``--set`` overrides; ``changes`` are further TrainConfig
    fields (e.g. ``baselines``; None values are ignored). Bad values: a one-line ValueError
    (a :class:`~uavmulti.cli.errors.CLIError` for a team size the scenario family never draws).
    Nothing is written.
    """
    if isinstance(args, argparse.Namespace):
        args = from_namespace(TrainArgs, args)
    over = {**parse_overrides(args.set), **(overrides or {})}
    values: dict[str, Any] = {
        "algo": check_algo(args.algo, "--algo"),
        "ppo_n_steps": args.ppo_n_steps,
        "ppo_epochs": args.ppo_epochs,
        "ppo_lr": args.ppo_lr,
        "ent_coef": args.ent_coef,
        "scenario": args.scenario,
        "net": args.net,
        "episodes": args.episodes,
        "timesteps": args.timesteps,
        "seed": args.seed,
        "n_uavs": args.n_uavs,
        "obs": args.obs,
        "n_envs": args.n_envs,
        "lr": args.lr,
        "eval_episodes": args.eval_episodes,
        "eval_seed": args.eval_seed,
        "out": args.out,
        "runs_dir": args.runs_dir,
        "resume": args.resume,
        "overrides": over or None,
        "progress": args.progress,
        "device": args.device,
        "demo_episodes": args.demo_episodes,
        "pretrain_steps": args.pretrain_steps,
        "demo_weight": args.demo_weight,
        "team_decode": args.team_decode,
        "keep_best_by": args.keep_best_by,
        "demo_also": None if args.demo_also is None else _names(args.demo_also),
        "demo_also_probes": args.demo_also_probes,
    }
    cfg = preset(args.preset, **{**values, **changes})
    if cfg.n_uavs is not None:
        from ..scenario import load_scenario

        check_team_size(load_scenario(cfg.scenario).replace(**scenario_overrides(cfg)), cfg.n_uavs)
    if (team := varying_team(cfg)) is not None:
        print(
            f"note: {cfg.scenario} draws {team[0]}–{team[1]} UAVs per episode; training with "
            f"{team[0]} (choose with --n-uavs; the model runs on every team size in the family)",
            file=sys.stderr,
        )
        cfg = replace_config(cfg, n_uavs=team[0])
    return cfg


def _names(text: str) -> list[str]:
    """The names of a comma-separated list (blanks around them dropped; '' for none)."""
    return [n.strip() for n in text.split(",") if n.strip()]


def train_and_report(cfg: TrainConfig, bundled_table: bool | None = None) -> TrainOutcome:
    """Train per ``cfg``, draw ``learning_curve.png``, then (unless the run was interrupted or
    ``eval_episodes`` is 0) evaluate and write ``report.md``. A resumed run that had finished
    is only evaluated if its report is missing. ``bundled_table``: end the report with the
    table over every bundled scenario (None: :func:`~uavmulti.rl.config.bundled_table_default`,
    on for a generalist run with the preset's full budget only).

    torch runs on ``cfg.threads`` threads for the evaluation too (the count before is put back).
    """
    from ..rl.device import torch_threads

    with torch_threads(cfg.threads):
        return _train_and_report(cfg, bundled_table)


def _train_and_report(cfg: TrainConfig, bundled_table: bool | None) -> TrainOutcome:
    from ..analysis.report import evaluate_and_report, plot_learning_curve

    out = train_run(cfg)
    run = out.run
    if out.status != "already_finished":
        plot_learning_curve(out.curve, run / "learning_curve.png", title=out.title)
    if out.status == "interrupted" or out.config.eval_episodes == 0:
        return out
    if out.status == "finished" or not (run / "report.md").is_file():
        evaluate_and_report(run, out.config, train_wall_s=out.train_wall_s)
        if bundled_table is None:
            bundled_table = bundled_table_default(out.config)
        if bundled_table:
            _report_across(run, out.config)
    return out


def _report_across(run: Path, cfg: TrainConfig) -> None:
    """The report gets one table over every bundled scenario the model is accepted on (inside
    the family it was trained on): the model beside
    greedy, greedy-seq, the look-ahead planner (h = 2) and the oracle (on at most 20 of the
    episodes), written to ``run/across/`` and appended to ``report.md``."""
    from ..analysis.across import generalist_specs
    from ..analysis.across_files import across_markdown, run_across
    from ..io import atomic_write_text
    from ..policies.dqn import trained_family
    from ..rl.loader import read_metadata
    from ..scenario import bundled_scenarios, load_scenario

    # the scenarios the model is accepted on: inside its family (a model of one scenario: all)
    family = trained_family(read_metadata(run / "model.zip"), run / "model.zip")
    names = [
        n
        for n in bundled_scenarios()
        if family is None or family.contains(load_scenario(n)) is None
    ]
    table = run_across(
        names,
        generalist_specs(run / "model.zip"),
        run / "across",
        title="Every bundled scenario inside its family",
        episodes=cfg.eval_episodes,
        seed=cfg.eval_seed,
        oracle_episodes=min(20, cfg.eval_episodes),
    )
    report = run / "report.md"
    text = report.read_text(encoding="utf-8") if report.is_file() else ""
    body = across_markdown(table, "Every bundled scenario inside its family", level=2)
    atomic_write_text(report, text.rstrip() + "\n\n" + body.rstrip() + "\n")


def cmd_train(args: argparse.Namespace) -> int:
    """``uavmulti train``: train, report, print where the run folder is; the exit status
    (0, or 130 when Ctrl-C stopped the run with a checkpoint)."""
    out = train_and_report(config_from_args(args), bundled_table=args.bundled_table)
    report = out.run / "report.md"
    print(f"run folder: {out.run}" + (f"\nreport: {report}" if report.is_file() else ""))
    return EXIT_INTERRUPTED if out.status == "interrupted" else 0


def run_script(body: Callable[[], int]) -> int:
    """Run a ``train/`` script's work and return its exit status: ``body()``'s, 2 after a
    one-line ``error: ...`` for bad input (a ValueError, ScenarioError included, or a
    :class:`~uavmulti.cli.errors.CLIError`), 130 after a
    second Ctrl-C or one during the evaluation (the model and the last checkpoint are kept)."""
    try:
        return body()
    except (ValueError, CLIError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(
            "interrupted: the model and the last checkpoint are kept; rerun with --resume",
            file=sys.stderr,
        )
        return EXIT_INTERRUPTED
