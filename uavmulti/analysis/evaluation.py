"""Evaluation: run a policy for E episodes and write the results file (:mod:`.results`).

Episode i resets with seed ``seed + i`` (env and policy alike), so every policy meets the same
user draws, and the same scenario, policy, model and seed give the same file, bit for bit, on
one machine and library build. Integer results (users, delays in slots, trajectories) agree
across machines too; float results of a neural network may differ in their last bits between
CPUs (torch picks its kernels by instruction set).

With ``out``, each episode's record is written as it ends to the JSON Lines file beside the
results file (:func:`uavmulti.analysis.results.episodes_path`), under a temporary name renamed
at the end; a run locks its temporaries while it writes them and first removes those of the
same two targets that a killed run left (:func:`uavmulti.io.remove_stale_temporaries`). Runs of at most ``inline_episodes`` episodes also keep the per-episode lists in the
JSON (format 1, unchanged); longer runs keep in memory only the scalars the summary needs
(:data:`~uavmulti.analysis.results.SUMMARY_FIELDS`, 8 bytes each per episode), so their memory
does not grow with the trajectories and curves, and write a format-2 JSON. Without ``out``
everything stays in memory and the returned dict carries ``per_episode``. With altitude levels
each episode also records its ``altitudes`` (metres, per slot and UAV), and a scenario with the
radio or motion options gets its ``scenario_model`` block (:mod:`.results`). On a scenario
family each episode also records its draw (:meth:`CoverageParallelEnv.episode_info`: N, T and K
among them) and the header the family's ranges instead of one draw's sizes.
"""

from __future__ import annotations

import contextlib
import json
from array import array
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..console import progress_bar
from ..envs.coverage import CoverageParallelEnv
from ..io import atomic_path, remove_stale_temporaries, to_jsonable
from ..policies import Policy, make_policy, with_policy_overrides
from ..scenario import Scenario, load_scenario
from ..sim.metrics import avg_delay, first_cover_counts
from .results import (
    INLINE_EPISODES,
    build_results,
    build_streamed_results,
    episodes_path,
    family_ranges,
    scenario_model,
)

__all__ = ["EpisodeResult", "episode_record", "run_episode", "evaluate"]

_KEYS = ("distinct_users", "avg_delay", "fairness", "total_reward", "coverage_curve", "trajectory")


@dataclass
class EpisodeResult:
    seed: int | None
    distinct_users: int
    avg_delay: float  # NaN when nobody was covered
    fairness: float  # F_T
    coverage_curve: list[int]  # distinct users after each slot
    total_reward: float  # summed over slots and UAVs
    trajectory: list[list[tuple[int, int]]]  # start + each slot, half-cell coordinates
    extra: dict[str, Any] = field(default_factory=dict)
    #: with altitude levels: start + each slot, each UAV's altitude in metres; else None
    altitudes: list[list[float]] | None = None
    #: a scenario family's episode: its draw (scenario name, n_clusters, n_users, slots, n_uavs:
    #: :meth:`CoverageParallelEnv.episode_info`); empty for one scenario
    draw: dict[str, Any] = field(default_factory=dict)


def _with_energy(extra: dict[str, Any], fields: dict[str, Any] | None) -> dict[str, Any]:
    """A policy's episode fields, with ``uavs.energy`` the batteries' fields after them
    (:meth:`uavmulti.sim.step.WorldRules.energy_fields`)."""
    return extra if fields is None else {**extra, **fields}


def _with_sinr(extra: dict[str, Any], figures: dict[str, float] | None) -> dict[str, Any]:
    """Under ``coverage.model: sinr``, the episode's rate figures after the other fields."""
    return extra if figures is None else {**extra, **figures}


def run_episode(env: CoverageParallelEnv, policy: Policy, seed: int | None) -> EpisodeResult:
    """One episode of ``policy`` on ``env`` reset with ``seed``."""
    obs, _ = env.reset(seed=seed)
    policy.reset(env, seed)
    total = 0.0
    while env.agents:
        actions = policy.act(env, obs)
        obs, rewards, _, _, _ = env.step(actions)
        total += sum(rewards.values())
    st = env.world
    assert st is not None
    altitudes = None
    if env.rules.n_levels > 1:
        levels = env.scenario.altitude_levels
        altitudes = [[levels[lv] for lv in row] for row in st.levels_trajectory]
    return EpisodeResult(
        seed=seed,
        distinct_users=st.distinct_users,
        avg_delay=avg_delay(first_cover_counts(st.newly)),
        fairness=st.tally.jain,
        coverage_curve=list(st.curve),
        total_reward=total,
        trajectory=[list(p) for p in st.trajectory],
        extra=_with_sinr(
            _with_energy(policy.episode_info(), env.rules.energy_fields(st)),
            env.rules.sinr_figures(st),
        ),
        altitudes=altitudes,
        draw=env.episode_info(),
    )


def episode_record(res: EpisodeResult) -> dict[str, Any]:
    """One episode as a record: the per-episode fields in file order (a family's draw after the
    seed, ``altitudes`` after the trajectory, with altitude levels only), then the extras."""
    rec: dict[str, Any] = {"seed": res.seed, **res.draw}
    for k in _KEYS:
        rec[k] = getattr(res, k)
    if res.altitudes is not None:
        rec["altitudes"] = res.altitudes
    rec.update(res.extra)
    return rec


def _record_line(rec: dict[str, Any]) -> str:
    """The JSON line of a record (NaN as null; floats by repr, so they read back bit for bit)."""
    return json.dumps(to_jsonable(rec), separators=(",", ":"), allow_nan=False) + "\n"


class _SummaryColumns:
    """The per-episode scalars :func:`~uavmulti.analysis.results.summarize` reads, packed
    8 bytes a value (1 for flags) instead of one Python object per episode."""

    def __init__(self) -> None:
        self.cols: dict[str, array] = {
            "distinct_users": array("q"),
            "avg_delay": array("d"),
            "fairness": array("d"),
        }

    def add(self, res: EpisodeResult) -> None:
        self.cols["distinct_users"].append(res.distinct_users)
        self.cols["avg_delay"].append(res.avg_delay)
        self.cols["fairness"].append(res.fairness)
        for key, code in (("gap_ratio", "d"), ("gap_ratio_lb", "d"), ("oracle_optimal", "b")):
            if key in res.extra:
                self.cols.setdefault(key, array(code)).append(res.extra[key])
        if res.draw:  # a family's episode: its own N
            self.cols.setdefault("n_users", array("q")).append(res.draw["n_users"])


def _write_results(out: str | Path, results: dict[str, Any]) -> None:
    """:func:`uavmulti.io.write_json`'s bytes, atomically, but encoded straight into the file:
    an indented ``json.dumps`` first builds the whole text from millions of small pieces."""
    with atomic_path(out, lock=True) as tmp, open(tmp, "w", encoding="utf-8") as fh:
        json.dump(to_jsonable(results), fh, indent=1, allow_nan=False)
        fh.write("\n")


def _gap_fields(
    env: CoverageParallelEnv, seed: int, achieved: int, time_limit: float | None
) -> dict[str, Any]:
    """The oracle's best for the episode reset with ``seed`` on ``env`` (re-reset: same draw)."""
    from ..policies.oracle import OraclePolicy  # only with --gap: the solver loads scipy

    env.reset(seed=seed)
    oracle = OraclePolicy(time_limit=time_limit, delay_time_limit=0.0)  # users only, no delay
    oracle.reset(env, seed)  # seeded by the coordinated planner on city-size episodes
    sol = oracle.solution
    assert sol is not None
    best, bound = sol.distinct_users, sol.upper_bound
    return {
        "oracle_distinct_users": best,
        "oracle_upper_bound": bound,
        "oracle_optimal": sol.optimal,
        "gap": best - achieved,
        "gap_ratio": achieved / best if best > 0 else 1.0,
        # against the proven bound: a guaranteed lower estimate of how close the policy is
        "gap_ratio_lb": achieved / bound if bound > 0 else 1.0,
        "bound_gap": bound - achieved,  # users the proven bound leaves possible beyond the policy
        "bound_method": sol.method.split("/")[-1],  # which bound proved it (trivial, lp, ...)
    }


def evaluate(
    scenario: Scenario | str,
    policy: Policy | str,
    episodes: int = 100,
    seed: int = 0,
    n_uavs: int | None = None,
    out: str | Path | None = None,
    progress: bool = False,
    policy_kwargs: dict[str, Any] | None = None,
    overrides: dict[str, Any] | None = None,
    on_episode: Callable[[int, EpisodeResult], None] | None = None,
    gap: bool = False,
    oracle_time_limit: float | None = None,
    inline_episodes: int = INLINE_EPISODES,
) -> dict[str, Any]:
    """Evaluate ``policy`` on ``episodes`` episodes (seeds ``seed + i``); return (and write) results.

    The env is the scenario with ``overrides`` on top of what the policy needs
    (:meth:`~uavmulti.policies.Policy.env_overrides`: a generalist's observation mode).

    ``gap=True`` also solves each episode's user draw with the oracle (:mod:`uavmulti.oracle.solve`) and
    adds per episode ``oracle_distinct_users``, ``oracle_upper_bound``, ``oracle_optimal``, ``gap``
    (oracle − policy), ``gap_ratio`` (policy / oracle's best trajectory; 1 when the oracle covers
    nobody either), ``gap_ratio_lb`` (policy / proven upper bound, never above the true
    ratio), ``bound_gap`` (proven upper bound − policy) and ``bound_method`` (which bound proved
    it: :mod:`uavmulti.oracle.solve`), and their summary. Where the oracle is proved optimal both ratios coincide.

    ``out``: the results file; the episodes stream into its ``.episodes.jsonl`` as they end.
    Up to ``inline_episodes`` episodes the JSON (and the returned dict) also carries
    ``per_episode`` (format 1); beyond, neither does (format 2: read the lines with
    :func:`uavmulti.analysis.results.load_results` or ``iter_episodes``).

    ``progress``: report the episodes done on stderr, a bar on a terminal and plain lines in a
    pipe or a log (:func:`uavmulti.console.progress_bar`).
    """
    if episodes < 1:
        raise ValueError(f"episodes: expected a positive number, got {episodes}")
    scn = load_scenario(scenario)
    pol = make_policy(policy, **(policy_kwargs or {})) if isinstance(policy, str) else policy
    # what the policy needs (a generalist's observation) under the caller's overrides
    applied = with_policy_overrides(pol, scn, overrides)
    env = CoverageParallelEnv(scn, n_uavs=n_uavs, **applied)
    inline = out is None or episodes <= inline_episodes
    keys = (*_KEYS, "altitudes") if env.rules.n_levels > 1 else _KEYS
    draw = tuple(env.episode_info())  # a family's per-episode sizes, right after the seed
    per: dict[str, list[Any]] = {k: [] for k in ("seed", *draw, *keys)}
    columns = _SummaryColumns()
    with contextlib.ExitStack() as stack:
        bar = None
        if progress:  # closed before anything else is printed, even after an error
            bar = progress_bar(episodes, f"{pol.name} on {scn.name}", "episode", leave=False)
            stack.callback(bar.close)
        lines = None
        if out is not None:
            for target in (Path(out), episodes_path(out)):  # what a killed run into out left
                remove_stale_temporaries(target)
            tmp = stack.enter_context(atomic_path(episodes_path(out), lock=True))
            lines = stack.enter_context(open(tmp, "w", encoding="utf-8"))
        for i in range(episodes):
            res = run_episode(env, pol, seed + i)
            if gap:
                res.extra.update(_gap_fields(env, seed + i, res.distinct_users, oracle_time_limit))
            if lines is not None:
                lines.write(_record_line(episode_record(res)))
            if inline:
                per["seed"].append(seed + i)
                for k, v in res.draw.items():
                    per.setdefault(k, []).append(v)
                for k in keys:
                    per[k].append(getattr(res, k))
                for k, v in res.extra.items():
                    per.setdefault(k, []).append(v)
            else:
                columns.add(res)
            if on_episode is not None:
                on_episode(i, res)
            if bar is not None:
                bar.update(1)
    # the JSON Lines file is complete under its final name; now the results file
    # a family's header has the ranges its episodes are drawn from, a scenario's its sizes
    sizes: dict[str, Any] = (
        {"family": family_ranges(env.family)}
        if env.family is not None
        else {"n_uavs": env.n_uavs, "n_users": env.n_users, "slots": env.slots}
    )
    ident = dict(
        scenario=scn.name,
        policy=pol.name,
        policy_info=pol.describe(),
        **sizes,
        seed=seed,
        overrides=applied or overrides,
        model=scenario_model(env.scenario),
    )
    if inline:
        results = build_results(**ident, per_episode=per)
    else:
        assert out is not None
        results = build_streamed_results(
            **ident, episodes_file=episodes_path(out).name, columns=columns.cols
        )
    if out is not None:
        _write_results(out, results)
    return results
