"""A run folder's evaluation, figures and ``report.md``.

:func:`evaluate_and_report` evaluates the trained ``model.zip`` and the baselines on the same
seeds (``results_<policy>.json``, see :mod:`uavmulti.analysis.results`), draws the ccdf/cdf
figures with :func:`uavmulti.analysis.figures.plot_results` and writes ``report.md``: mean
distinct users (95 % CI), Pr(U = N), mean first-coverage delay per policy (the baselines by
default: greedy, the ``lookahead`` planner with h = 2, random), what the DQN sees (*informed*:
an observation that shows where the users are, ``demand``; *blind*: ``paper``, ``team``,
``map``) and which reward it was trained on, where a baseline beats it, the paper's claim beside
ours (for the ``paper`` preset only: the paper's figures are for its setting), the
hyperparameters and the wall times. The text is a function of its inputs: the same results give
the same report. :func:`plot_learning_curve` draws the paper's Fig. 2 (distinct users per
training episode).

The callers of training (the CLI, the ``train/`` scripts) call both after ``train()``: training
itself never imports this module. Only the configuration is taken from :mod:`uavmulti.rl`.
"""

from __future__ import annotations

import math
import time
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np

from ..console import plural
from ..io import atomic_write_text, new_figure, read_json, save_figure
from ..rl.config import TrainConfig, scenario_overrides
from ..rl.learners import unused_fields
from ..scenario import ScenarioFamily, load_scenario
from .evaluation import evaluate
from .figures import plot_results

__all__ = [
    "LOOKAHEAD_HORIZON",
    "OBSERVATION_KINDS",
    "PAPER_CLAIMS",
    "evaluate_and_report",
    "observation_kind",
    "plot_learning_curve",
    "render_report",
]

#: Horizon of the ``lookahead`` baseline in a run's evaluation.
LOOKAHEAD_HORIZON = 2

#: Observation mode -> (kind, what the DQN sees). *Informed*: the observation shows the users
#: (where those still unserved are); *blind*: it shows the UAV's own trajectory and coverage.
OBSERVATION_KINDS: dict[str, tuple[str, str]] = {
    "demand": ("informed", "where the users not yet covered are"),
    "demand_pyramid": ("informed", "where the users not yet covered are, near and far"),
    "paper": ("blind", "its own positions and the users it covered, not where users are"),
    "team": ("blind", "its own and its teammates' positions and coverage, not where users are"),
    "map": ("blind", "maps of where it and its team have been and covered, not where users are"),
}

#: What the paper reports per scenario (its Figs. 3-8), shown beside our numbers.
PAPER_CLAIMS: dict[str, str] = {
    "large_var_k4": "DQN covers 15-20 % more distinct users than greedy (Fig. 3)",
    "large_var_k8": "DQN covers 15-20 % more distinct users than greedy; both a little worse than K = 4 (Fig. 3)",
    "small_var_k4": "DQN and greedy on par (> 70 users on average); DQN covers all 100 users with probability > 0.4, greedy never (Fig. 5)",
    "small_var_k8": "DQN and greedy on par (> 50 users on average) (Fig. 5)",
    "mobile_k4": "DQN covers significantly more users than greedy; RNN slightly better than CNN, with lower delays (Figs. 7-8)",
    "mobile_k8": "DQN covers significantly more users than greedy; RNN slightly better than CNN (Figs. 7-8)",
}


def observation_kind(mode: str) -> str:
    """One sentence: whether a DQN on observation ``mode`` is informed or blind, and why."""
    kind, sees = OBSERVATION_KINDS.get(mode, ("unclassified", "an observation of another kind"))
    return f"{kind} (observation `{mode}`: {sees})"


#: The trained model's name in the report (its row and results file; its title) by learner.
LEARNERS = {
    "dqn": ("dqn", "DQN", "argmax Q"),
    "ppo": ("ppo", "PPO", "the actor's likeliest action"),
    "maskable_ppo": ("maskable_ppo", "MaskablePPO", "the actor's likeliest legal action"),
    "mappo": ("mappo", "MAPPO", "the actor's likeliest action"),
    "ippo": ("ippo", "IPPO", "the actor's likeliest action"),
    "qmix": ("qmix", "QMIX", "argmax of the agent Q-network"),
    "vdn": ("vdn", "VDN", "argmax of the agent Q-network"),
    "iql": ("iql", "IQL", "argmax Q"),
}


def _beats(
    name: str, base: dict[str, Any], dqn: dict[str, Any], all_users: str, learner: str = "DQN"
) -> str | None:
    """Where baseline ``name`` does better than the model (users, ``all_users`` = Pr(U = N),
    delay), or None."""
    wins = []
    pairs = (
        ("distinct users", "distinct_users_mean", 1, 1),
        (all_users, "p_all_users", 2, 1),
        ("mean first-coverage delay", "avg_delay_mean", 1, -1),
    )
    for label, key, nd, sign in pairs:
        b, d = base.get(key), dqn.get(key)
        if b is None or d is None or math.isnan(b) or math.isnan(d):
            continue
        if sign * (b - d) > 0:
            wins.append(f"{label} ({_fmt(b, nd)} vs {_fmt(d, nd)})")
    if not wins:
        return None
    return f"**{name} beats the {learner}** on {', '.join(wins)}."


def paper_claim(scenario: str) -> str:
    return PAPER_CLAIMS.get(
        scenario.rsplit("/", 1)[-1], "(no claim in the paper for this scenario)"
    )


def plot_learning_curve(
    curve: list[dict[str, Any]], path: str | Path, title: str = "", window: int = 20
) -> Path:
    """Distinct users per training episode with a moving average (the paper's Fig. 2); atomic PNG."""
    fig = new_figure(6.4, 4.0)
    ax = fig.add_subplot()
    if curve:
        ep = np.array([r["episode"] for r in curve])
        u = np.array([r["distinct_users"] for r in curve], dtype=float)
        ax.plot(ep, u, lw=0.6, alpha=0.45, color="tab:blue", label="per episode (ε-greedy)")
        if len(u) >= window:
            ma = np.convolve(u, np.ones(window) / window, mode="valid")
            ax.plot(ep[window - 1 :], ma, lw=1.8, color="tab:blue", label=f"moving mean ({window})")
    ax.set_xlabel("training episode")
    ax.set_ylabel("distinct users covered")
    ax.set_title(title or "learning curve")
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right", fontsize=8)
    fig.tight_layout()
    return save_figure(fig, path)


def _counted(n: Any, word: str) -> str:
    """``plural(n, word)``; ``n/a`` for a count the run did not record."""
    return plural(n, word) if isinstance(n, int) else f"n/a {word}s"


def _sizes(cfg: TrainConfig, res: dict[str, Any]) -> tuple[str, str]:
    """``(sizes, Pr label)`` of the report's header: the scenario's team, users and slots and
    ``Pr(U = 100)``; for a scenario family, whose every episode draws its own, the ranges it
    draws from (with the run's team size and overrides) and ``Pr(U = N)``."""
    scn = load_scenario(cfg.scenario)
    if not isinstance(scn, ScenarioFamily):
        n = res["n_users"]
        sizes = (
            f"{plural(res['n_uavs'], 'UAV')}, {plural(n, 'user')}, {plural(res['slots'], 'slot')}"
        )
        return sizes, f"Pr(U = {n})"
    team = {"n_uavs": cfg.n_uavs} if cfg.n_uavs is not None else {}
    f = scn.replace(**{**team, **scenario_overrides(cfg)}).family
    sizes = (
        f"a scenario family, each episode drawn from it: {f.uavs.counted('UAV')}, "
        f"{f.users.counted('user')}, {f.slots.counted('slot')}"
    )
    return sizes, "Pr(U = N)"


def _fmt(x: float | None, nd: int = 1) -> str:
    return "n/a" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.{nd}f}"


def _results_table(results: dict[str, dict[str, Any]]) -> list[str]:
    """One row per policy: distinct users, Pr(U = N), first-coverage delay, fairness."""
    lines = [
        "| policy | distinct users (mean ± 95 % CI) | Pr(U = N) | mean first-coverage delay (slots) | fairness |",
        "|---|---|---|---|---|",
    ]
    for name, res in results.items():
        s = res["summary"]
        und = s.get("avg_delay_undefined", 0)
        delay = _fmt(s["avg_delay_mean"]) + (f" ({und} undefined)" if und else "")
        lines.append(
            f"| {name} | {_fmt(s['distinct_users_mean'])} ± {_fmt(s['distinct_users_ci95'])} | "
            f"{_fmt(s['p_all_users'], 2)} | {delay} | {_fmt(s['fairness_mean'], 3)} |"
        )
    return lines


def _verdict(
    cfg: TrainConfig, scn: str, results: dict[str, dict[str, Any]], all_users: str
) -> list[str]:
    """The model against greedy and against each other policy it beats; the paper's claim."""
    key, label, _ = LEARNERS[cfg.algo]
    lines = []
    if key in results and "greedy" in results:
        d = results[key]["summary"]["distinct_users_mean"]
        g = results["greedy"]["summary"]["distinct_users_mean"]
        rel = 100.0 * (d - g) / g if g else math.nan
        lines.append(
            f"**Ours:** {label} covers {_fmt(abs(rel))} % {'more' if rel >= 0 else 'fewer'} distinct users than greedy "
            f"({_fmt(d)} vs {_fmt(g)}); {all_users} {_fmt(results[key]['summary']['p_all_users'], 2)} "
            f"vs {_fmt(results['greedy']['summary']['p_all_users'], 2)}."
        )
    if key in results:
        dqn = results[key]["summary"]
        wins = [
            _beats(name, res["summary"], dqn, all_users, label)
            for name, res in results.items()
            if name != key
        ]
        lines += [w for w in wins if w]
    if cfg.preset == "paper":
        lines.append(f"**Paper:** {paper_claim(scn)}.")
    return lines


def _training(
    cfg: TrainConfig, results: dict[str, dict[str, Any]], train_info: dict[str, Any]
) -> list[str]:
    """What the model sees and was trained on; its best probe."""
    key, label, _ = LEARNERS[cfg.algo]
    mode = (results.get(key, {}).get("policy_info") or {}).get("obs_mode") or cfg.obs
    reward = train_info.get("train_reward") or {"name": cfg.reward}
    why = f": {reward['description']}" if reward.get("description") else ""
    lines = [
        f"**The {label} is {observation_kind(str(mode))}**; trained on the reward "
        f"`{reward['name']}`{why} (evaluated on the scenario's own metrics).",
        "",
    ]
    bp = train_info.get("best_probe")
    if bp:
        lines.append(
            f"Best probe during training ({_probe_episodes(cfg)}, seeds from {cfg.probe_seed}): "
            f"{_fmt(bp['distinct_users'])} users at transition {bp['timesteps']} "
            f"(episode {bp['episode']}); weights kept: {train_info.get('kept_best')}."
        )
        lines.append("")
    return lines


def _wall_time(train_info: dict[str, Any], timings: dict[str, float]) -> list[str]:
    lines = [
        "## Wall time",
        "",
        f"- training: {_fmt(timings.get('train_s'))} s "
        f"({_counted(train_info.get('episodes_done'), 'episode')}, "
        f"{_counted(train_info.get('timesteps'), 'transition')})",
    ]
    for k, v in timings.items():
        if k.startswith("eval_"):
            lines.append(f"- evaluation of {k[5:]}: {_fmt(v)} s")
    return lines


def _files(run: Path, results: dict[str, dict[str, Any]], figures: list[str]) -> list[str]:
    folders = [("checkpoints", "`checkpoints/`"), ("tb", "`tb/` (TensorBoard)")]
    kept = [text for name, text in folders if (run / name).is_dir()]  # not every learner keeps them
    lines = [
        "## Files",
        "",
        "- " + ", ".join(["`model.zip` (with `uavmulti.json`)", *kept]),
        "- `learning_curve.csv`, `learning_curve.png` (distinct users per training episode, Fig. 2)",
    ]
    lines += [f"- `results_{n}.json`" for n in results]
    lines += [
        f"- `{Path(f).relative_to(run) if Path(f).is_relative_to(run) else f}`" for f in figures
    ]
    return lines


def _hyperparameters(cfg: TrainConfig) -> list[str]:
    lines = ["## Hyperparameters", "", "| field | value |", "|---|---|"]
    unused = set(unused_fields(cfg.algo))  # the other learner's settings
    lines += [f"| {k} | `{v}` |" for k, v in asdict(cfg).items() if k not in unused]
    return lines


def render_report(
    run: Path,
    cfg: TrainConfig,
    results: dict[str, dict[str, Any]],
    train_info: dict[str, Any],
    timings: dict[str, float],
    figures: list[str],
) -> str:
    """The text of ``report.md``: the evaluation, the verdict, the training, wall time, files
    and hyperparameters."""
    any_res = next(iter(results.values()))
    scn = any_res["scenario"]
    sizes, all_users = _sizes(cfg, any_res)
    first, e = any_res["seed"], any_res["episodes"]
    _, label, acts = LEARNERS[cfg.algo]
    if cfg.algo == "dqn" and cfg.team_decode == "distinct":
        acts = "argmax Q, the team decoded so that no two UAVs go to one hover point"
    lines = [
        f"# {label} on `{scn}` — {cfg.algo}-{cfg.net}, preset `{cfg.preset}`, seed {cfg.seed}",
        "",
        f"{sizes[0].upper()}{sizes[1:]}. Evaluation: {plural(e, 'episode')}, "
        f"{f'seed {first}' if e == 1 else f'seeds {first}..{first + e - 1}'} "
        f"(the same user draws for every policy); deterministic {label} ({acts}).",
        "",
        *_results_table(results),
        "",
        *_verdict(cfg, scn, results, all_users),
        "",
        *_training(cfg, results, train_info),
        *_wall_time(train_info, timings),
        "",
        *_files(run, results, figures),
        "",
        *_hyperparameters(cfg),
        "",
    ]
    return "\n".join(lines)


def _plots(paths: list[Path], out_dir: Path) -> tuple[list[str], str | None]:
    try:
        files = plot_results([str(p) for p in paths], str(out_dir))
    except Exception as exc:  # a plotting failure must not lose the evaluation
        return [], f"plot_results failed: {type(exc).__name__}: {exc}"
    return [str(f) for f in files], None


def evaluate_and_report(run: Path, cfg: TrainConfig, train_wall_s: float | None = None) -> Path:
    """Evaluate ``run/model.zip`` and ``cfg.baselines`` on ``cfg.eval_episodes`` episodes from
    ``cfg.eval_seed``; write the results files, figures and ``report.md``; return its path."""
    run = Path(run)
    over = scenario_overrides(cfg) or None
    results: dict[str, dict[str, Any]] = {}
    timings: dict[str, float] = {}
    paths: list[Path] = []
    model = LEARNERS[cfg.algo][0]
    for name in [model, *cfg.baselines]:
        t0 = time.perf_counter()
        kw = {"model": str(run / "model.zip")} if name == model else None
        if name == "lookahead":
            kw = {"horizon": LOOKAHEAD_HORIZON}
        out = run / f"results_{name}.json"
        # a model of another learner than the DQN runs as ``learned``
        policy = "learned" if name == model and name != "dqn" else name
        results[name] = evaluate(
            cfg.scenario,
            policy,
            episodes=cfg.eval_episodes,
            seed=cfg.eval_seed,
            n_uavs=cfg.n_uavs,
            out=out,
            progress=cfg.progress,
            policy_kwargs=kw,
            overrides=over,
        )
        timings[f"eval_{name}"] = time.perf_counter() - t0
        paths.append(out)
    info_path = run / "train_info.json"
    train_info = read_json(info_path) if info_path.is_file() else {}
    timings["train_s"] = (
        train_wall_s if train_wall_s is not None else train_info.get("train_wall_s", math.nan)
    )
    figures, note = _plots(paths, run / "figures")
    text = render_report(run, cfg, results, train_info, timings, figures)
    if note:
        text += f"\nNote: {note}.\n"
    report = run / "report.md"
    atomic_write_text(report, text)
    return report


def _probe_episodes(cfg: Any) -> str:
    """``16 episodes``, or ``16 episodes and 8 on each of families/paper_like``."""
    said = plural(cfg.probe_episodes, "episode")
    if cfg.demo_also and cfg.demo_also_probes:
        said += f" and {cfg.demo_also_probes} on each of {', '.join(cfg.demo_also)}"
    return said
