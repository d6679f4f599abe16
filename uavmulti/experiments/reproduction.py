"""``reproduction.md``: each of the paper's claims beside our numbers, with intervals across seeds.

What is claimed is in :mod:`.paper_claims`, how each claim is tested in :mod:`.claims`. The file has a table of the
distinct users per paper scenario and policy (mean across seeds with its interval), then
``## Claims`` (about ``dqn-paper``, the paper's DQN, and the baselines) and the same claims with
``dqn-default``. A claim whose cells the sweep does not define is left out; one whose cells have
not finished is listed as pending. A sweep that defines no claim of ``dqn-paper`` (any sweep
without that label and a baseline on the paper's scenarios) gets no ``reproduction.md``, and
no error.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

from ..io import atomic_write_text
from .celldata import CellData
from .cells import Cell
from .claims import (
    DQNS,
    LABELS,
    PRIMARY,
    SCENARIOS,
    Claim,
    Data,
    Estimate,
    Need,
    claim_data,
    mean_estimate,
    verdict,
)
from .paper_claims import paper_claims
from .stats import BOOTSTRAP

__all__ = ["reproduction_markdown", "write_reproduction"]


def _ours(est: Estimate | None, digits: int) -> str:
    if est is None:
        return "—"
    if est.exact:
        return est.note
    f = f"{{:.{digits}f}}"
    if math.isnan(est.value):
        return "n/a"
    if math.isnan(est.low):
        return f.format(est.value)
    return f"{f.format(est.value)} [{f.format(est.low)}, {f.format(est.high)}]"


def _claims_table(claims: Sequence[Claim], data: Data) -> list[str]:
    lines = [
        "| Fig. | scenario | the paper | we test | ours [95 % CI] | seeds | verdict |",
        "|---|---|---|---|---|---|---|",
    ]
    for c in claims:
        est = c.compute(data)
        seeds = "—" if est is None else str(est.seeds)
        lines.append(
            f"| {c.figure} | {c.scenario} | {c.paper} | {c.test} | {_ours(est, c.digits)} | "
            f"{seeds} | {verdict(est, c.claimed)} |"
        )
    return lines


def _users_table(defined: set[Need], data: Data) -> list[str]:
    scns = [s for s in SCENARIOS if any((s, lab) in defined for lab in LABELS)]
    labs = [lab for lab in LABELS if any((s, lab) in defined for s in scns)]
    lines = ["| scenario | " + " | ".join(labs) + " |", "|---" * (len(labs) + 1) + "|"]
    for s in scns:
        row = []
        for lab in labs:
            if (s, lab) not in defined:
                row.append("")
                continue
            row.append(_ours(mean_estimate(data, s, lab), 1))
        lines.append(f"| {s} | " + " | ".join(row) + " |")
    return lines


def _users_note(data: Sequence[CellData]) -> str:
    n = sorted({d.n_users for d in data})
    if not n:
        return ""
    return f" of the {'/'.join(map(str, n))} users of a scenario"


def reproduction_markdown(name: str, cells: Sequence[Cell], data: Sequence[CellData]) -> str | None:
    """The text of ``reproduction.md`` for the sweep ``name`` of ``cells`` (finished: ``data``);
    None when the sweep defines the cells of no claim."""
    defined = {(c.scenario_name, c.label) for c in cells if c.n_uavs == 1}
    if not any((s, PRIMARY) in defined for s in SCENARIOS):
        return None
    sections = []
    for i, dqn in enumerate(DQNS):
        scns = [s for s in SCENARIOS if {(s, dqn), (s, "oracle")} <= defined]
        claims = paper_claims(dqn, baselines=i == 0, scenarios=scns)
        claims = [c for c in claims if set(c.needs) <= defined]
        if claims:
            sections.append((dqn, claims))
    if not sections or sections[0][0] != PRIMARY:
        return None
    table = claim_data(data)
    seeds = sorted({c.seed for c in cells})
    episodes = sorted({c.episodes for c in cells})
    head = [
        f"# The paper's claims beside ours — sweep {name}",
        "",
        f"{len(data)} of {len(cells)} cells finished; training seeds "
        f"{', '.join(map(str, seeds))}; {'/'.join(map(str, episodes))} evaluation episodes per "
        "cell; one UAV.",
        "",
        "Per cell: the mean over its evaluation episodes. Per claim: a statistic of those means "
        "across seeds (a ratio or a difference of two policies, or one policy's mean) with a "
        f"95 % percentile bootstrap interval over seeds ({BOOTSTRAP} resamples, a fixed "
        "generator); two policies of one seed meet the same episodes, so their seeds are "
        "resampled together, two scenarios independently. **holds**: the whole interval lies "
        "in what the paper claims; **does not hold**: it lies wholly outside; "
        "**inconclusive**: it straddles the edge. Where the paper gives no number (at par, not "
        "too far, optimal) the claim says how we read it. The paper's Figs. 3–8 are beside our "
        "`figures/` (ccdf, delay cdf, learning curves per scenario).",
        "",
        "## Distinct users per scenario",
        "",
        f"Mean across seeds [95 % bootstrap interval]{_users_note(data)}.",
        "",
        *_users_table(defined, table),
        "",
    ]
    body: list[str] = []
    for dqn, claims in sections:
        title = "## Claims" if dqn == "dqn-paper" else f"## The same claims with `{dqn}`"
        body += [title, "", f"The DQN: {DQNS[dqn]}.", "", *_claims_table(claims, table), ""]
    return "\n".join(head + body)


def write_reproduction(
    path: Path, name: str, cells: Sequence[Cell], data: Sequence[CellData]
) -> bool:
    """Write :func:`reproduction_markdown` to ``path`` atomically; False (nothing written)
    when the sweep has none of the claims' cells."""
    text = reproduction_markdown(name, cells, data)
    if text is None:
        return False
    atomic_write_text(path, text)
    return True
