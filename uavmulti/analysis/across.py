"""Several policies on several scenarios: one table, its files and figures.

:func:`evaluate_across` evaluates every policy on every scenario with
:func:`uavmulti.analysis.evaluation.evaluate` (E episodes, seeds S .. S + E − 1, the same seeds
for every policy), and the oracle, when asked, on the first E_o of those seeds (it takes
seconds per episode), and returns the table as a JSON-ready dict: a function of the inputs,
apart from its ``timing`` (seconds per cell). :mod:`uavmulti.analysis.across_files` writes it
(``across.md``, ``across.csv``, ``across.json``, figures).

Per scenario and policy the table gives the mean distinct users with its 95 % Student-t
half-width (:func:`~uavmulti.analysis.metrics.mean_ci95`), Pr(U = N) with its 95 % Wilson
interval (:func:`~uavmulti.analysis.metrics.wilson_ci95`), the mean first-coverage delay with
its half-width (episodes in which nobody was covered are left out and counted), the ratio of
mean users to those of ``greedy``, ``greedy-seq`` and the first ``lookahead`` on the same
episodes, and, where the oracle ran, the mean per-episode ratio U / U_oracle over its episodes
and the ratio of the mean delays on those episodes.

A policy is given as ``(name, options)``, the options handed to
:func:`uavmulti.policies.make_policy` (``("lookahead", {"horizon": 2})``,
``("dqn", {"model": "runs/gen/model.zip"})``), optionally with a label as a third item. A DQN's
label says whether it is *informed* or *blind* (its model's observation mode, see
:data:`uavmulti.analysis.report.OBSERVATION_KINDS`); a generalist (a model trained on a family)
is evaluated on each scenario with its own observation mode
(:meth:`uavmulti.policies.dqn.DQNPolicy.env_overrides`: the only scenario setting changed). A model that refuses a scenario
(one trained on a family, on a scenario outside it: :mod:`uavmulti.policies.dqn`) gives a row
with the refusal's one-line message instead of numbers.
"""

from __future__ import annotations

import contextlib
import hashlib
import math
import sys
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from .. import __version__
from ..policies import make_policy
from ..scenario import Scenario, load_scenario
from .evaluation import evaluate
from .metrics import format_mean_ci, mean_ci95, wilson_ci95
from .report import OBSERVATION_KINDS

__all__ = [
    "ACROSS_FORMAT",
    "REFERENCES",
    "PolicySpec",
    "ORACLE",
    "evaluate_across",
    "generalist_specs",
    "policy_specs",
    "table_rows",
]

#: Version of the ``across.json`` layout.
ACROSS_FORMAT = 1
#: Policies every row is compared with (the first spec of each name): column key -> name.
REFERENCES: dict[str, str] = {
    "x_greedy": "greedy",
    "x_greedy_seq": "greedy-seq",
    "x_lookahead": "lookahead",
}
ORACLE = "oracle"


@dataclass(frozen=True)
class PolicySpec:
    """A policy to evaluate: its registered ``name``, its ``options`` and its table ``label``."""

    name: str
    options: dict[str, Any] = field(default_factory=dict)
    label: str = ""
    obs_mode: str | None = None  # a DQN's observation mode (from its model), else None
    model_sha256: str | None = None  # a DQN's model file, as read when the spec was made


def _jsonable_options(options: Mapping[str, Any]) -> dict[str, Any]:
    return {
        k: v if isinstance(v, (int, float, str, bool, type(None))) else str(v)
        for k, v in options.items()
    }


def _label(name: str, options: Mapping[str, Any], obs_mode: str | None) -> str:
    if name == "dqn":
        kind = OBSERVATION_KINDS.get(str(obs_mode), ("unclassified",))[0]
        other = ", any scenario" if options.get("allow_other_scenario") else ""
        return f"dqn ({kind}{other})"
    if name == "lookahead":
        return f"lookahead h={options.get('horizon', 2)}"
    extra = ", ".join(f"{k}={v}" for k, v in sorted(_jsonable_options(options).items()))
    return f"{name} ({extra})" if extra else name


def policy_specs(specs: Sequence[Any]) -> list[PolicySpec]:
    """:class:`PolicySpec` objects from ``(name, options[, label])`` items (or specs); a DQN's
    model metadata is read here, so a missing or bad model file fails before any work."""
    out: list[PolicySpec] = []
    for item in specs:
        if isinstance(item, PolicySpec):
            out.append(item)
            continue
        name, options, *rest = (item, {}) if isinstance(item, str) else tuple(item)
        options = dict(options)
        obs_mode = sha = None
        if name == "dqn":
            from ..rl.loader import read_metadata

            if options.get("model") is None:
                raise ValueError("policy 'dqn': needs a model file (options {'model': path})")
            obs_mode = str(read_metadata(options["model"]).get("obs_mode"))
            sha = _sha256(options["model"])
        label = str(rest[0]) if rest else _label(name, options, obs_mode)
        out.append(PolicySpec(name, options, label, obs_mode, sha))
    labels = [s.label for s in out]
    for i, s in enumerate(out):  # two specs with one label: number them
        if labels.count(s.label) > 1:
            out[i] = replace(s, label=f"{s.label} #{i + 1}")
    return out


def _sha256(path: str | Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def generalist_specs(
    model: str | Path | None, horizon: int = 2, allow_other_scenario: bool = False
) -> list[tuple[str, dict[str, Any]]]:
    """The comparison of a generalist model: the DQN (when ``model``), greedy, greedy-seq and
    the lookahead planner with ``horizon``. ``allow_other_scenario``: the DQN runs on scenarios
    outside its family too (labelled ``any scenario``; only the observation must fit)."""
    opts: dict[str, Any] = {"model": str(model)}
    if allow_other_scenario:
        opts["allow_other_scenario"] = True
    specs: list[tuple[str, dict[str, Any]]] = [("dqn", opts)] if model else []
    return [*specs, ("greedy", {}), ("greedy-seq", {}), ("lookahead", {"horizon": horizon})]


# ----------------------------------------------------------------------------- evaluation
def _load(scenario: Scenario | str) -> Scenario:
    scn = load_scenario(scenario)
    if not isinstance(scn, Scenario):
        raise ValueError(f"{scn.name}: a scenario family; the table needs scenarios")
    return scn


@contextlib.contextmanager
def _threads(spec: PolicySpec) -> Iterator[None]:
    """A DQN on one torch thread (its Q-values are then the same bit for bit on every run on
    one machine and library build; another CPU may differ in the last bits)."""
    if spec.name != "dqn":
        yield
        return
    from ..rl.device import torch_threads

    with torch_threads(1):
        yield


def _cell(
    scn: Scenario, spec: PolicySpec, episodes: int, seed: int, n_uavs: int | None
) -> dict[str, Any]:
    if spec.model_sha256 is not None and _sha256(spec.options["model"]) != spec.model_sha256:
        raise ValueError(f"model {spec.options['model']}: the file changed during the evaluation")
    with _threads(spec):
        policy = make_policy(spec.name, **spec.options)
        try:  # a generalist gets its observation on any scenario (Policy.env_overrides)
            res = evaluate(scn, policy, episodes=episodes, seed=seed, n_uavs=n_uavs)
        except ValueError as exc:
            if spec.name != "dqn" or not str(exc).startswith("model "):
                raise
            return {"scenario": scn.name, "policy": spec.label, "refused": str(exc)}
    per = res["per_episode"]
    kept = {k: per[k] for k in ("seed", "distinct_users", "avg_delay") if k in per}
    if "optimal" in per:
        kept["optimal"] = per["optimal"]
    return {
        "scenario": scn.name,
        "policy": spec.label,
        "n_uavs": res["n_uavs"],
        "n_users": res["n_users"],
        "slots": res["slots"],
        "overrides": res.get("overrides"),  # the policy's (a generalist's observation) or None
        "per_episode": kept,
    }


def _stderr(line: str) -> None:
    print(line, file=sys.stderr, flush=True)


def evaluate_across(
    scenarios: Sequence[Scenario | str],
    policies: Sequence[Any],
    episodes: int = 200,
    seed: int = 7_000_000,
    oracle_episodes: int = 0,
    n_uavs: int | None = None,
    log: Callable[[str], None] | None = _stderr,
) -> dict[str, Any]:
    """Every policy on every scenario (module docstring); the table as a JSON-ready dict.

    ``oracle_episodes`` > 0 adds the ``oracle`` on the first ``oracle_episodes`` seeds
    (at most ``episodes``). ``log`` gets one line per finished cell (default: stderr).
    The dict's ``timing`` (seconds per cell) is the only part that depends on the machine.
    """
    if episodes < 1:
        raise ValueError(f"episodes: expected a positive number, got {episodes}")
    if not 0 <= oracle_episodes <= episodes:
        raise ValueError(f"oracle_episodes: expected 0 to {episodes}, got {oracle_episodes}")
    specs = policy_specs(policies)
    if not specs:
        raise ValueError("no policies given")
    scns = [_load(s) for s in scenarios]
    if not scns:
        raise ValueError("no scenarios given")
    runs = [(spec, episodes) for spec in specs]
    if oracle_episodes:
        runs.append((PolicySpec(ORACLE, {}, ORACLE), oracle_episodes))
    cells, timing = [], []
    total = len(scns) * len(runs)
    for scn in scns:
        for spec, eps in runs:
            wall, cpu = time.perf_counter(), time.process_time()
            cell = _cell(scn, spec, eps, seed, n_uavs)
            wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
            cells.append(cell)
            timing.append(
                {"scenario": scn.name, "policy": spec.label, "wall_s": wall, "cpu_s": cpu}
            )
            if log is not None:
                log(f"[{len(cells)}/{total}] {_progress(cell, eps)} ({cpu:.1f} s CPU)")
    table = {
        "format": ACROSS_FORMAT,
        "kind": "uavmulti-across",
        "uavmulti_version": __version__,
        "episodes": episodes,
        "seed": seed,
        "oracle_episodes": oracle_episodes,
        "n_uavs": n_uavs,
        "policies": [_spec_record(s) for s, _ in runs],
        "scenarios": [s.name for s in scns],
        "rows": [],
        "cells": cells,
    }
    table["rows"] = table_rows(table)
    table["timing"] = timing
    return table


def _spec_record(spec: PolicySpec) -> dict[str, Any]:
    rec = {"label": spec.label, "name": spec.name, "options": _jsonable_options(spec.options)}
    if spec.obs_mode is not None:
        kind, sees = OBSERVATION_KINDS.get(spec.obs_mode, ("unclassified", "another observation"))
        rec.update(obs_mode=spec.obs_mode, observation=f"{kind}: {sees}")
    if spec.model_sha256 is not None:
        rec["model_sha256"] = spec.model_sha256
    return rec


def _progress(cell: Mapping[str, Any], episodes: int) -> str:
    head = f"{cell['scenario']} · {cell['policy']}"
    if "refused" in cell:
        return f"{head}: refused ({cell['refused']})"
    per = cell["per_episode"]
    m, h = mean_ci95(per["distinct_users"])
    d, dh = mean_ci95(_delays(per["avg_delay"]))
    p = sum(u == cell["n_users"] for u in per["distinct_users"]) / episodes
    return (
        f"{head}: users {format_mean_ci(m, h)} of {cell['n_users']}, Pr(U = N) {p:.3f}, "
        f"delay {format_mean_ci(d, dh)} ({episodes} episodes)"
    )


# ----------------------------------------------------------------------------- the table
def _delays(values: Sequence[float | None]) -> list[float]:
    return [math.nan if v is None else float(v) for v in values]


def _ratio(a: float, b: float) -> float:
    return a / b if b > 0 and not math.isnan(a) else math.nan


def _stats(cell: Mapping[str, Any]) -> dict[str, Any]:
    per = cell["per_episode"]
    du, n = per["distinct_users"], cell["n_users"]
    delays = _delays(per["avg_delay"])
    m, h = mean_ci95(du)
    d, dh = mean_ci95(delays)
    hits = sum(1 for u in du if u == n)
    lo, hi = wilson_ci95(hits, len(du))
    return {
        "users_mean": m,
        "users_ci95": h,
        "p_all": hits / len(du),
        "p_all_lo": lo,
        "p_all_hi": hi,
        "delay_mean": d,
        "delay_ci95": dh,
        "delay_undefined": sum(1 for x in delays if math.isnan(x)),
    }


def _oracle_gap(cell: Mapping[str, Any], oracle: Mapping[str, Any]) -> dict[str, Any]:
    """U / U_oracle per episode (1 where the oracle covers nobody) and the delays' ratio, over
    the oracle's episodes."""
    mine, best = cell["per_episode"], oracle["per_episode"]
    k = len(best["distinct_users"])
    ratios = [
        u / b if b > 0 else 1.0
        for u, b in zip(mine["distinct_users"][:k], best["distinct_users"], strict=True)
    ]
    g, gh = mean_ci95(ratios)
    d_mine, _ = mean_ci95(_delays(mine["avg_delay"][:k]))
    d_best, _ = mean_ci95(_delays(best["avg_delay"]))
    return {
        "oracle_episodes": k,
        "oracle_ratio_mean": g,
        "oracle_ratio_ci95": gh,
        "delay_vs_oracle": _ratio(d_mine, d_best),
    }


def table_rows(table: Mapping[str, Any]) -> list[dict[str, Any]]:
    """One row per cell (scenario-major, policies in the given order), from the cells alone."""
    by_name = {p["label"]: p["name"] for p in table["policies"]}
    rows = []
    for scen in table["scenarios"]:
        here = [c for c in table["cells"] if c["scenario"] == scen]
        ok = {c["policy"]: c for c in here if "refused" not in c}
        refs = {}
        for key, name in REFERENCES.items():
            label = next((p["label"] for p in table["policies"] if p["name"] == name), None)
            refs[key] = ok.get(label) if label else None
        oracle = next(
            (c for c in here if by_name[c["policy"]] == ORACLE and c in ok.values()), None
        )
        for c in here:
            row: dict[str, Any] = {
                "scenario": scen,
                "policy": c["policy"],
                "name": by_name[c["policy"]],
            }
            if "refused" in c:
                rows.append({**row, "refused": c["refused"]})
                continue
            st = _stats(c)
            row.update(
                n_uavs=c["n_uavs"],
                n_users=c["n_users"],
                episodes=len(c["per_episode"]["distinct_users"]),
            )
            row.update(st)
            is_oracle = row["name"] == ORACLE
            for key, ref in refs.items():
                row[key] = (
                    math.nan
                    if ref is None or is_oracle
                    else _ratio(st["users_mean"], _stats(ref)["users_mean"])
                )
            if oracle is not None and not is_oracle:
                row.update(_oracle_gap(c, oracle))
            if is_oracle and "optimal" in c["per_episode"]:
                row["oracle_proved"] = sum(1 for f in c["per_episode"]["optimal"] if f)
            row["refused"] = None
            rows.append(row)
    return rows
