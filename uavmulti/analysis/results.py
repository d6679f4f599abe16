"""The results file: its format versions, building, summarising, reading and checking it.

A results file (``uavmulti evaluate --out r.json``, ``docs/model.md``) is a JSON object with the
run's identity (``format``, ``uavmulti_version``, ``scenario``, ``policy``, ``policy_info``,
``n_uavs``, ``n_users``, ``slots``, ``episodes``, ``seed``, and ``overrides`` when the scenario
was changed) and ``summary`` (:func:`summarize`: means with 95 % Student-t half-widths). Beside
it, ``evaluate`` streams one JSON line per episode, as the episode ends, into
``r.episodes.jsonl`` (:func:`episodes_path`): the fields of the per-episode lists below, one
object per line (``seed``, ``distinct_users``, ``avg_delay`` — ``null`` when undefined —,
``fairness``, ``total_reward``, ``coverage_curve``, ``trajectory`` and the policy's extras).

Scenarios with the radio and motion options (``docs/model.md``) add what a reader needs to tell
such a run from the paper's, and only then, so that a file of a scenario without them has exactly
the bytes it always had: ``scenario_model`` (:func:`scenario_model`, after ``slots``) with
``coverage_model``, the channel, ``los``, the altitudes and ground radii for the air-to-ground
channel, ``capacity`` when a UAV's capacity is limited, ``mobility`` for users on tracks; and
with altitude levels the per-episode ``altitudes`` (after ``trajectory``): per slot (start
first) each UAV's altitude in metres.

A scenario family's file (each episode draws its own scenario) has instead of ``n_uavs``,
``n_users`` and ``slots`` the ``family`` block of their ranges (:func:`family_ranges`), and per
episode, after ``seed``, the draw's ``scenario``, ``n_clusters``, ``n_users``, ``slots`` and
``n_uavs``; its summary counts Pr(U = N) against each episode's own N and adds the covered
share U / N (:func:`summarize`), and the checks bound each episode by its own sizes.

Two layouts, told apart by ``format``:

- **format 1** (runs of at most :data:`INLINE_EPISODES` episodes, and every file written before
  streaming): ``per_episode`` holds one equal-length list per metric inside the JSON, exactly as
  before; the ``.episodes.jsonl`` beside it repeats the same values line by line.
- **format 2** (longer runs): no ``per_episode`` in the JSON; instead ``episodes_file`` names the
  JSON Lines file (relative to the JSON's folder) and ``distinct_users_counts`` gives, for
  n = 0..N, the number of episodes that covered exactly n users (the ccdf without reading the
  lines). The ``summary`` is the very same :func:`summarize` of the same episodes, bit for bit:
  evaluation keeps only the scalars it needs (8 bytes per value) while everything else streams.

:func:`load_results` reads both formats: for format 2 it fills ``per_episode`` from the lines
(all fields but ``trajectory`` unless asked for), so figures and tables use either kind alike.
Both files are written atomically (temporary name, then rename): a killed evaluation leaves
neither a half JSON nor a half JSON Lines file under the final names.

- :func:`results_header` builds the fields every results file starts with;
  :func:`build_results` / :func:`build_streamed_results` assemble the dict that
  :func:`uavmulti.analysis.evaluation.evaluate` writes (format 1 / format 2) around it;
- :func:`summarize` computes its ``summary`` block (the one summary of per-episode lists used by
  the results file, the tables and the scaling study);
- :func:`iter_episodes` / :func:`read_episodes` read a JSON Lines file line by line / as lists,
  :func:`read_streamed_episodes` a format-2 file's (:mod:`.episodes_file`);
- :func:`load_results` / :func:`check_results` read and validate a file or dict for the figures,
  with a one-line error naming the file and the field.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Collection, Mapping
from pathlib import Path
from typing import Any

from .. import __version__
from ..io import open_regular
from ..scenario import bundled_families, bundled_scenarios, load_scenario
from .episodes_file import episodes_path, iter_episodes, read_episodes, read_streamed_episodes
from .metrics import mean_ci95
from .results_checks import (
    SIZE_FIELDS,
    check_family_sizes,
    check_header,
    check_per_episode,
    size_range,
)

__all__ = [
    "FAMILY_REQUIRED_FIELDS",
    "FORMAT_INLINE",
    "FORMAT_STREAMED",
    "INLINE_EPISODES",
    "read_results_json",
    "RESULTS_FORMAT",
    "REQUIRED_FIELDS",
    "SUMMARY_FIELDS",
    "build_results",
    "build_streamed_results",
    "check_results",
    "episodes_path",
    "family_ranges",
    "read_streamed_episodes",
    "results_header",
    "sizes_text",
    "iter_episodes",
    "load_results",
    "read_episodes",
    "scenario_model",
    "summarize",
]

#: Layout with ``per_episode`` lists inside the JSON.
FORMAT_INLINE = 1
#: Layout with the per-episode records only in the JSON Lines file beside the JSON.
FORMAT_STREAMED = 2
#: The newest results-file layout this version writes and reads.
RESULTS_FORMAT = FORMAT_STREAMED
#: Runs of at most this many episodes keep ``per_episode`` inside the JSON (format 1).
INLINE_EPISODES = 1000
#: The per-episode fields that :func:`summarize` reads (the rest never has to stay in memory).
SUMMARY_FIELDS: tuple[str, ...] = (
    "distinct_users",
    "avg_delay",
    "fairness",
    "gap_ratio",
    "gap_ratio_lb",
    "oracle_optimal",
    "n_users",
)

#: Fields a results file must have for the figures and tables (dotted paths into the JSON).
REQUIRED_FIELDS: tuple[str, ...] = (
    "scenario",
    "policy",
    "n_uavs",
    "episodes",
    "per_episode.distinct_users",
    "per_episode.avg_delay",
    "per_episode.fairness",
)
#: The same for a scenario family's file: its ranges, and each episode's own sizes.
FAMILY_REQUIRED_FIELDS: tuple[str, ...] = (
    *(f for f in REQUIRED_FIELDS if f != "n_uavs"),
    "family",
    *(f"per_episode.{f}" for f in SIZE_FIELDS),
)


def scenario_model(scenario: Any) -> dict[str, Any] | None:
    """The ``scenario_model`` block of a results file for a :class:`uavmulti.Scenario`: only the
    radio and motion options that differ from the paper's (disk coverage, one fixed altitude, no
    capacity, cluster drift); ``None`` when there is none (the file then has no such block).

    ``coverage_model`` ``"a2g"`` comes with ``environment`` (a preset's name, or its parameters),
    ``channel`` (a, b, eta_los_db, eta_nlos_db, frequency_hz, threshold_db), ``los``,
    ``altitudes_m``, ``start_altitude_m`` and ``radii_m`` (the mean-loss ground radius per
    level), with buildings ``los: buildings`` and ``buildings`` (the map's ``file`` as written,
    ``count``, ``tallest_m``); ``"sinr"`` also with ``sinr`` (tx_power_dbm, noise_dbm over one UAV's bandwidth,
    bandwidth_hz, reuse, and min_sinr_db or min_rate_bps); then ``capacity`` (users per UAV and slot) and ``mobility`` (the users' model name).
    """
    out: dict[str, Any] = {}
    cov = scenario.coverage
    if cov.model != "disk":
        env = cov.environment
        out["coverage_model"] = cov.model
        out["environment"] = env if isinstance(env, str) else env.model_dump()
        ch = scenario.channel
        out["channel"] = {k: float(v) for k, v in ch._asdict().items()}
        out["los"] = scenario.los_model  # mean | random | buildings
        if scenario.buildings is not None:
            fp = scenario.buildings
            out["buildings"] = {
                "file": scenario.area.buildings.file,
                "count": len(fp),
                "tallest_m": fp.tallest,
            }
        levels = scenario.altitude_levels
        out["altitudes_m"] = list(levels)
        out["start_altitude_m"] = levels[scenario.start_level]
        out["radii_m"] = list(scenario.radii)
        if cov.model == "sinr":
            crit = "min_sinr_db" if cov.min_sinr_db is not None else "min_rate_bps"
            out["sinr"] = {
                "tx_power_dbm": float(cov.tx_power_dbm),
                "noise_dbm": cov.noise_total_dbm,
                "bandwidth_hz": float(cov.bandwidth_hz),
                "reuse": cov.reuse,
                crit: float(getattr(cov, crit)),
            }
    if scenario.capacity is not None:
        out["capacity"] = scenario.capacity
    mobility = scenario.users.mobility
    model = getattr(mobility, "model", "drift") if mobility is not None else "drift"
    if model != "drift":
        out["mobility"] = model
    return out or None


def summarize(per_episode: Mapping[str, Any], n_users: int | None = None) -> dict[str, Any]:
    """The summary block of a results file from its per-episode lists.

    Means and 95 % half-widths by :func:`~uavmulti.analysis.metrics.mean_ci95`; undefined delays
    (``null``/NaN) are left out of the delay's mean and counted in ``avg_delay_undefined``.
    ``p_all_users`` is the share of episodes that covered all their users: against ``n_users``,
    or, where ``per_episode`` has its own ``n_users`` per episode (a scenario family's file), each
    episode against its own N; such a summary also has ``covered_fraction_mean`` and
    ``covered_fraction_ci95``, of the covered share U / N of each episode's users.
    """
    du = per_episode["distinct_users"]
    own = per_episode.get("n_users")
    if own is None and n_users is None:
        raise ValueError("summarize: n_users: needed where the episodes do not carry their own")
    ns = own if own is not None else [n_users] * len(du)
    delays = per_episode["avg_delay"]  # mean_ci95 leaves out None and NaN alike
    m_u, ci_u = mean_ci95(du)
    m_d, ci_d = mean_ci95(delays)
    m_f, ci_f = mean_ci95(per_episode["fairness"])
    all_users = sum(1 for u, n in zip(du, ns, strict=True) if u == n)
    out = {
        "distinct_users_mean": m_u,
        "distinct_users_ci95": ci_u,
        "avg_delay_mean": m_d,
        "avg_delay_ci95": ci_d,
        "avg_delay_undefined": sum(1 for d in delays if d is None or math.isnan(d)),
        "fairness_mean": m_f,
        "fairness_ci95": ci_f,
        "p_all_users": all_users / len(du) if len(du) else math.nan,
    }
    if own is not None:
        fractions = [u / n for u, n in zip(du, own, strict=True)]
        out["covered_fraction_mean"], out["covered_fraction_ci95"] = mean_ci95(fractions)
    for key in ("gap_ratio", "gap_ratio_lb"):
        if key in per_episode:
            out[f"{key}_mean"], out[f"{key}_ci95"] = mean_ci95(per_episode[key])
    if "oracle_optimal" in per_episode:
        flags = per_episode["oracle_optimal"]
        out["oracle_proved_fraction"] = sum(1 for f in flags if f) / len(flags)
    return out


def family_ranges(family: Any) -> dict[str, dict[str, int]]:
    """The ``family`` block of a results file for a :class:`uavmulti.scenario.ScenarioFamily`:
    the range ``{"min": .., "max": ..}`` its draws' ``n_uavs``, ``n_users`` and ``slots`` lie in."""
    dists = {
        "n_uavs": family.family.uavs,
        "n_users": family.family.users,
        "slots": family.family.slots,
    }
    return {k: {"min": d.low, "max": d.high} for k, d in dists.items()}


def results_header(
    fmt: int,
    *,
    scenario: str,
    policy: str,
    policy_info: Any,
    n_uavs: int | None = None,
    n_users: int | None = None,
    slots: int | None = None,
    family: Mapping[str, Any] | None = None,
    model: Mapping[str, Any] | None = None,
) -> dict[str, Any]:
    """The first fields of a results file, in file order: the format, the version, the run's
    identity, its sizes (a scenario's ``n_uavs``, ``n_users``, ``slots``, or a family's
    ``family`` block of ranges, :func:`family_ranges`) and ``scenario_model`` when there is one."""
    results: dict[str, Any] = {
        "format": fmt,
        "uavmulti_version": __version__,
        "scenario": scenario,
        "policy": policy,
        "policy_info": policy_info,
    }
    if family is not None:
        results["family"] = {k: dict(v) for k, v in family.items()}
    else:
        results |= {"n_uavs": n_uavs, "n_users": n_users, "slots": slots}
    if model:
        results["scenario_model"] = dict(model)
    return results


def build_results(
    *,
    seed: int,
    per_episode: dict[str, list[Any]],
    overrides: Mapping[str, Any] | None = None,
    **header: Any,
) -> dict[str, Any]:
    """The results dict of one evaluation, keys in file order (the same run gives the same bytes):
    :func:`results_header` of ``header``, then ``episodes``, ``seed``, ``per_episode``,
    ``summary`` and ``overrides``.

    ``per_episode["avg_delay"]`` may hold NaN for an undefined delay: it becomes ``None``.
    A family's ``per_episode`` carries each episode's ``n_users``, ``slots`` and ``n_uavs``.
    """
    per = dict(per_episode)
    per["avg_delay"] = [None if d is None or math.isnan(d) else d for d in per["avg_delay"]]
    results = results_header(FORMAT_INLINE, **header)
    results |= {
        "episodes": len(per["distinct_users"]),
        "seed": seed,
        "per_episode": per,
        "summary": summarize(per, header.get("n_users")),
    }
    if overrides:
        results["overrides"] = dict(overrides)
    return results


def build_streamed_results(
    *,
    seed: int,
    episodes_file: str,
    columns: Mapping[str, Any],
    overrides: Mapping[str, Any] | None = None,
    **header: Any,
) -> dict[str, Any]:
    """The format-2 results dict: ``columns`` holds the :data:`SUMMARY_FIELDS` per episode
    (any sequences; an undefined delay NaN or ``None``; a family's also ``n_users``),
    ``episodes_file`` the JSON Lines name; ``header`` as for :func:`build_results`.

    ``summary`` is :func:`summarize` of these columns, so it equals the format-1 summary of the
    same episodes bit for bit. ``distinct_users_counts`` counts the episodes per U = 0..N (a
    family's: up to its largest N).
    """
    results = results_header(FORMAT_STREAMED, **header)
    du = columns["distinct_users"]
    n_max = header["family"]["n_users"]["max"] if "family" in results else header["n_users"]
    counts = [0] * (n_max + 1)
    for u in du:
        counts[u] += 1
    results |= {
        "episodes": len(du),
        "seed": seed,
        "episodes_file": episodes_file,
        "distinct_users_counts": counts,
        "summary": summarize(columns, header.get("n_users")),
    }
    if overrides:
        results["overrides"] = dict(overrides)
    return results


def _is_number_or_null(v: Any) -> bool:
    return v is None or (isinstance(v, (int, float)) and not isinstance(v, bool))


def _is_altitude_path(a: Any) -> bool:
    return isinstance(a, list) and all(
        isinstance(row, list)
        and all(_is_number_or_null(h) and h is not None and h > 0 for h in row)
        for row in a
    )


def _get(data: Mapping[str, Any], dotted: str) -> Any:
    node: Any = data
    for part in dotted.split("."):
        if not isinstance(node, Mapping) or part not in node:
            raise KeyError(dotted)
        node = node[part]
    return node


def read_results_json(p: Path) -> dict[str, Any]:
    """A results file's JSON object, of a format this uavmulti reads; ``ValueError`` (or
    ``FileNotFoundError``) naming the file otherwise. Nothing else is checked here."""
    try:
        with open_regular(p, "results file") as fh:
            text = fh.read().decode("utf-8")
    except FileNotFoundError:
        raise FileNotFoundError(f"{p}: no such results file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ValueError(f"{p}: cannot read results file ({exc.__class__.__name__})") from None
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ValueError(f"{p}: not a JSON results file (line {exc.lineno}: {exc.msg})") from None
    except (ValueError, RecursionError) as exc:  # a number of too many digits, deep nesting
        what = " ".join(str(exc).split())[:200] or exc.__class__.__name__
        raise ValueError(f"{p}: not a JSON results file ({what})") from None
    if not isinstance(data, dict):
        raise ValueError(f"{p}: not a results file (expected a JSON object)")
    fmt = data.get("format", FORMAT_INLINE)
    if fmt not in (FORMAT_INLINE, FORMAT_STREAMED):
        raise ValueError(
            f"{p}: format: {fmt!r} is not a results format this uavmulti reads "
            f"({FORMAT_INLINE} or {FORMAT_STREAMED})"
        )
    return data


def load_results(
    path: str | os.PathLike[str],
    skip: Collection[str] = ("trajectory", "altitudes"),
    keep: Collection[str] | None = None,
) -> dict[str, Any]:
    """Read and check a results file; ``ValueError`` naming the file and the field otherwise.

    The result carries ``_path`` (the file name) besides the file's own fields, and, for a
    scenario, ``n_users`` (from the file, else from the bundled scenario of that name). A
    format-2 file gets its ``per_episode`` lists from its JSON Lines file
    (:func:`read_streamed_episodes`, leaving out ``skip``; with ``keep`` only those fields).
    """
    p = Path(path)
    data = read_results_json(p)
    fmt = data.get("format", FORMAT_INLINE)
    if fmt == FORMAT_STREAMED and "per_episode" not in data:
        data["per_episode"] = read_streamed_episodes(p, data, skip=skip, keep=keep)
    return check_results(data, source=str(p))


def check_results(data: Mapping[str, Any], source: str = "results") -> dict[str, Any]:
    """Validate a results dict (as :func:`load_results` does) and return a copy with ``n_users``
    (a scenario's; a family's file has its sizes per episode and its ranges in ``family``).

    A format-2 dict without ``per_episode`` (what ``evaluate`` returns for a streamed run) is
    refused with a pointer to :func:`load_results`, which reads its lines."""
    if "per_episode" not in data and "episodes_file" in data:
        raise ValueError(
            f"{source}: per_episode: not in a format-2 results dict; "
            f"read the file with load_results (its lines are in {data['episodes_file']!r})"
        )
    family = "family" in data
    required = FAMILY_REQUIRED_FIELDS if family else REQUIRED_FIELDS
    for f in required:
        try:
            _get(data, f)
        except KeyError:
            raise ValueError(f"{source}: missing field {f!r}") from None
    check_header(data, source)
    per = data["per_episode"]
    if not isinstance(per, Mapping) or not isinstance(per["distinct_users"], list):
        raise ValueError(f"{source}: per_episode: expected an object of per-episode lists")
    n = len(per["distinct_users"])
    if n == 0:
        raise ValueError(f"{source}: per_episode.distinct_users is empty")
    if n != data["episodes"]:
        raise ValueError(
            f"{source}: per_episode.distinct_users: {n} episodes, the file says {data['episodes']}"
        )
    for f in ("avg_delay", "fairness", "coverage_curve", "gap_ratio", "gap_ratio_lb", "altitudes"):
        if f in per and (not isinstance(per[f], list) or len(per[f]) != n):
            raise ValueError(
                f"{source}: per_episode.{f}: expected a list of {n} values like distinct_users"
            )
    if "altitudes" in per and not all(_is_altitude_path(a) for a in per["altitudes"]):
        raise ValueError(
            f"{source}: per_episode.altitudes: expected per episode a list of slots, each a list "
            f"of positive altitudes (metres, one per UAV)"
        )
    model = data.get("scenario_model")
    if model is not None and not isinstance(model, Mapping):
        raise ValueError(f"{source}: scenario_model: expected an object, got {model!r}")
    out = dict(data)
    out["_path"] = source
    if family:
        check_family_sizes(per, data, source)
        check_per_episode(per, per["n_users"], per["slots"], source)
        return out
    name = data["scenario"]
    if "n_users" not in out:
        # only a bundled name: a results file never makes its reader open a file it names
        if name not in bundled_scenarios():
            raise ValueError(
                f"{source}: missing field 'n_users' (and scenario {name!r} is not a bundled name)"
            )
        out["n_users"] = load_scenario(name).users.count
    if not isinstance(out["n_users"], int) or out["n_users"] < 1:
        raise ValueError(f"{source}: n_users: expected a positive integer, got {out['n_users']!r}")
    if name in bundled_families():
        raise ValueError(
            f"{source}: scenario: {name!r} is a scenario family, and this file holds one draw's "
            "sizes in its header, not each episode's (written by an older uavmulti); "
            "evaluate it again"
        )
    check_per_episode(per, out["n_users"], data.get("slots"), source)
    return out


def sizes_text(results: Mapping[str, Any], field: str) -> str:
    """A size of a checked results dict as text: a scenario's one value (``"75"``), a family's
    range over its draws (``"50–150"``, or one value where the family fixes it)."""
    lo, hi = size_range(results, field)
    return str(lo) if lo == hi else f"{lo}–{hi}"
