"""Limits of a scenario: the memory one episode needs, the range of every number, file limits.

Nothing here is a fixed cap on a size. A scenario is refused when one episode would need more
memory than a budget, or when a number would break float64 arithmetic; the few hard limits are
on things that have no meaning beyond them (the YAML nesting depth, the file size).

Limits of scenario files
------------------------

**Memory budget.** Every scenario is checked, when it is loaded or changed by an override
(``--set``, ``--n-uavs``, ``Scenario.replace``, env keyword arguments), against an estimate of
the memory one episode needs (env, world state, observations, one greedy or random episode and
its results). Over the budget, it is refused with a line naming the fields that drive the
largest part and the estimate. The budget is **2048 MiB**; set ``UAVMULTI_MEMORY_BUDGET_MB``
(a positive number of MiB) to raise or lower it. The interpreter and libraries (≈ 0.3 GB with
torch) come on top; the oracle needs, for mobile users, another ≈ (T+1)·P·⌈N/64⌉·8 bytes.

The estimate, with N = ``users.count``, T = ``uavs.slots``, K = ``uavs.count``,
c = ``area.cells_per_side``, n = 2c, G = (n+1)² grid nodes, P = 2c(c+1)+1 hover points,
H = ``observation.history``, R the coverage radius (of each altitude level for the
air-to-ground channel), r = R / (l/2) in half cells, B = N/8 + 32 bytes (one set of users as a
Python int), is the sum of these parts, in bytes:

================  ==========================================================================
part              estimate
================  ==========================================================================
lattice tables    1000·G + 120·P  (per grid node: its moves, out-of-area flags and refusals)
users             150·N  (draws, positions, clusters, velocities)
coverage table    stationary users: 45·N·C + 72·N·h + 8·G + min(G, N·h)·B, where
                  C = (2⌈r⌉+2)² nodes are tested per user and h = min(C, G, π(r+½)²) are hit;
                  one table per altitude level, at that level's radius (R_LoS with buildings)
moving coverage   drifting users without jitter, per altitude level: 80·N·S²
                  + 20·N·h'·(T+1) + N·h'·(130 + B/2) + min(G, 9·K·(T+1))·(T+1)·(8 + B);
                  S = min(n+1, ⌈(v·T + 2R)/(l/2)⌉ + 2) is the side, in nodes, of the box a
                  user sweeps at the fastest cluster speed v; h' = min(S², G, A + p + 1) the
                  nodes within R + 1 m of its path,
                  A and p the area and half perimeter, in half cells, of that strip along a
                  path of length min(v·T, √2·(L + 2R))
jitter            36·N·(T+1) + 600·N  (the cumulative random walk of every user)
tables per slot   users on tracks (``random_waypoint``, ``gauss_markov``), ``los: random``,
                  moving users among buildings (``area.buildings``), or jitter:
                  a table per slot and level, (T+1)·Σ_levels (8·G + min(G, N·h)·B), plus
                  one table's building, at the widest radius (R_LoS for ``los: random``);
                  plus 48·N·(T+1) for the tracks, (56 + 8·L)·N·(T+1) for the LoS draws
                  and the per-user radii of L levels
episode record    min(T, N)·B + (T+1)·(160 + 64·K) + (⌈log2(T+1)⌉ + K + 2)·B + 16·N
                  (new users per slot, trajectory, coverage curve, the counts, the results)
observations      paper 20·K·(H+T) + 50·H; team 4·K·(H+T)·F + 14·H·F with F = 2K+4;
                  map 12·K·C'·G + 40·G + 10·C'·G (C' = 5 channels, 6 with the prior),
                  plus 36 000·G to integrate the hotspot prior
================  ==========================================================================

The constants were measured with ``tracemalloc``; ``tests/scenario/test_limits.py`` checks on
fifteen kinds of scenario (the radio and motion models among them) that the estimate is at
least the measured peak of building the env and playing one greedy episode (it is 1 to 8 times
that peak; more where a bound is loose, e.g. "mobile" clusters of speed 0). The bundled
1 km scenarios need under 1 % of the budget, the ``city/`` worlds under 40 %.

Time follows the same sizes, so the memory budget bounds it too. Measured here (one core): a
greedy step costs about 55 µs per UAV (10⁵ slots: 6 s an episode), and building the coverage
table grows a little faster than N (0.5 s for 10⁵ users, 4 s for 3·10⁵). The longest episodes
the default budget admits (T·K near 10⁷ steps, or about 10⁶ users) take minutes, not hours; a
scenario such as 10⁷ users for 10⁵ slots is refused by its estimate (the episode record alone
is 10⁵ sets of 1.25 MB).

**Numbers.** Every number is finite (no ``.inf``, ``.nan``); a boolean or a quoted string
where a number is expected is refused. Every length (area side, half cell l/2, coverage radius,
cluster σ, the farthest a user can get: a cluster mean plus 40σ when ``out_of_area: keep``,
plus speed·T and 40·jitter·√T) lies in [1e-75, 1e75] m, so that squares of lengths and of
their ratios stay finite, normal float64; the farthest a user can get is also below 2⁵³ half
cells, so that positions in half cells are exact. Reward coefficients have magnitude ≤ 1e75.
Sizes (``users.count``, ``uavs.count``, ``uavs.slots``, ``area.cells_per_side``,
``observation.history``) are integers from 1 to 2⁶³ − 1 (an integral float such as ``2.0`` is
accepted). A ``name`` has no control characters and is not made of dots and slashes only.

**Truncated mixture.** With ``out_of_area: resample`` (the default), users outside the area
are redrawn, at most :data:`MAX_RESAMPLE_ROUNDS` rounds. The mixture must put enough of its mass
p inside the area that N·(1 − p)^rounds ≤ 1e-6 (about p ≥ 1.8 % for 100 users); otherwise the
scenario is refused (use ``clip`` or ``keep``, or move the clusters).

**Files.** A scenario file is at most **128 KiB** (:data:`MAX_FILE_BYTES`) of UTF-8 YAML, nested
at most :data:`MAX_DEPTH` levels; YAML aliases, merge keys, duplicate keys and tags other than
the plain YAML types (``!!python/...``, ``!!binary``, ``!!set``, ...) are refused.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from typing import Any

from .errors import FieldRuleError, ScenarioError

#: A :class:`~uavmulti.scenario.schema.Scenario` (not imported: the schema imports this module).
Scenario = Any

__all__ = [
    "DEFAULT_MEMORY_BUDGET_MB",
    "MAX_DEPTH",
    "MAX_FILE_BYTES",
    "MAX_RESAMPLE_ROUNDS",
    "MEMORY_BUDGET_ENV",
    "MemoryPart",
    "check_memory",
    "check_numbers",
    "episode_memory",
    "memory_budget",
    "min_inside_mass",
]

MEMORY_BUDGET_ENV = "UAVMULTI_MEMORY_BUDGET_MB"
DEFAULT_MEMORY_BUDGET_MB = 2048
#: The largest scenario file read (bytes): bundled files are about 1 KB, and 128 KiB holds some
#: 2000 clusters; the densest file of this size parses in about 2 s (pure-Python YAML).
MAX_FILE_BYTES = 128 << 10
#: The deepest YAML nesting accepted (a scenario file needs 5 levels).
MAX_DEPTH = 32
#: Redraw rounds of ``out_of_area: resample`` before the sampler gives up.
MAX_RESAMPLE_ROUNDS = 1000
#: The accepted chance that the sampler gives up in an episode (see :func:`min_inside_mass`).
RESAMPLE_FAILURE_ODDS = 1e-6
#: Every length lies in [MIN_LENGTH, MAX_LENGTH] metres (squares and ratios stay finite).
MIN_LENGTH, MAX_LENGTH = 1e-75, 1e75
#: The farthest a user can be from the origin, in half cells (positions stay exact).
MAX_HALF_CELLS = 2.0**53
#: Standard deviations counted as "the farthest a Gaussian draw gets" (P(|z| > 40) < 1e-300).
REACH_SIGMAS = 40.0

_MIB = 1 << 20


@dataclass(frozen=True)
class MemoryPart:
    """One part of the memory estimate: its name, bytes, and the fields that drive it."""

    name: str
    bytes: float
    fields: tuple[str, ...]


def memory_budget() -> int:
    """The memory budget of one episode, bytes (``UAVMULTI_MEMORY_BUDGET_MB`` or 2048 MiB)."""
    raw = os.environ.get(MEMORY_BUDGET_ENV, "").strip()
    if not raw:
        return DEFAULT_MEMORY_BUDGET_MB * _MIB
    try:
        mb = float(raw)
    except ValueError:
        mb = float("nan")
    if not (math.isfinite(mb) and mb > 0):
        raise ScenarioError(
            f"{MEMORY_BUDGET_ENV}={raw!r}: expected a positive number of MiB (default "
            f"{DEFAULT_MEMORY_BUDGET_MB})"
        )
    return int(mb * _MIB)


def _fmt_bytes(b: float) -> str:
    units = (("EiB", 1 << 60), ("PiB", 1 << 50), ("TiB", 1 << 40), ("GiB", 1 << 30))
    for unit, size in (*units, ("MiB", 1 << 20), ("KiB", 1 << 10)):
        if b >= size:
            return f"{b / size:.3g} {unit}"
    return f"{b:.0f} B"


def _drift(scn: Scenario) -> Any:
    """The drift mobility section (None when absent or another model)."""
    m = scn.users.mobility
    return m if m is not None and m.model == "drift" else None


def _jitter(scn: Scenario) -> float:
    m = _drift(scn)
    return m.jitter_std if m is not None else 0.0


def _max_speed(scn: Scenario) -> float:
    """The fastest cluster-mean speed (m/slot) of drift mobility (0 for the other models)."""
    u = scn.users
    m = _drift(scn)
    default = m.speed if m is not None else 0.0
    speeds = [math.hypot(*c.velocity) if c.velocity is not None else default for c in u.clusters]
    return max(speeds)


def _table(N: int, G: int, r: float, B: float) -> tuple[float, float]:
    """(building, keeping) one coverage table of N users at radius r half cells."""
    box = (2 * math.ceil(r) + 2) ** 2
    hit = min(box, G, math.pi * (r + 0.5) ** 2)
    return 45.0 * N * box + 72.0 * N * hit, 8.0 * G + min(G, N * hit) * B


def _per_slot(scn: Scenario) -> bool:
    """Whether the coverage is built per slot (users on tracks, a LoS draw per slot, moving
    users among buildings, or users with a random walk, whose slots are memoised as they are
    asked for)."""
    m = scn.users.mobility
    tracks = m is not None and m.model != "drift"
    shaded = scn.los_model == "buildings" and scn.users.moving
    return tracks or shaded or scn.coverage.los == "random" or _jitter(scn) > 0.0


def _coverage_parts(
    scn: Scenario, N: int, T: int, K: int, G: int, n: int, half: float, B: float
) -> list[MemoryPart]:
    """The coverage part of the estimate: one static table, moving-coverage events, the jitter
    walk, or a table per slot (one set per altitude level)."""
    u = scn.users
    radii = scn.radii
    jitter = _jitter(scn)
    levels = ("uavs.altitudes",) if len(radii) > 1 else ()
    if scn.channel is not None:
        levels = (*levels, "coverage.max_path_loss_db")
    parts = []
    if _per_slot(scn):
        los = scn.los_radii
        widest = [max(pair) for pair in los] if los is not None else list(radii)
        kept = [_table(N, G, r / half, B)[1] for r in widest]
        build = max(_table(N, G, r / half, B)[0] for r in widest)
        L = len(radii)
        slots = (T + 1) * math.fsum(kept) + build
        fields = ("users.count", "uavs.slots", *levels, "area.cells_per_side")
        if scn.coverage.los == "random":
            slots += (56.0 + 8.0 * L) * N * (T + 1)
            fields = (*fields, "coverage.los")
        if u.mobility is not None and u.mobility.model != "drift":
            slots += 48.0 * N * (T + 1)
            fields = (*fields, "users.mobility")
        parts.append(MemoryPart("coverage tables per slot", slots, fields))
        if jitter > 0.0:
            parts.append(MemoryPart("jitter", 36.0 * N * (T + 1) + 600.0 * N, fields[:2]))
        return parts
    if not u.moving:
        table = 0.0
        los = scn.los_radii  # buildings: the table reaches R_LoS
        for R in radii if los is None else [max(pair) for pair in los]:
            build, keep = _table(N, G, R / half, B)
            table += build + keep
        fields = ("users.count", "uavs.coverage_radius", *levels, "area.cells_per_side")
        return [MemoryPart("coverage table", table, fields)]
    if jitter > 0.0:
        return [MemoryPart("jitter", 36.0 * N * (T + 1) + 600.0 * N, ("users.count", "uavs.slots"))]
    events = 0.0
    for R in radii:
        # the length of a user's path near the area (the nodes tested are those of the grid)
        length = min(_max_speed(scn) * T, math.sqrt(2.0) * (scn.area.side + 2 * R))
        span = min(n + 1, math.ceil((_max_speed(scn) * T + 2 * R) / half) + 2)
        reach = (R + 1.0) / half  # the nodes tested lie within R + 1 m of the path
        area = 2 * reach * length / half + math.pi * reach * reach
        near = min(span * span, G, area + (length / half + math.pi * reach) + 1)
        lines = min(G, 9 * K * (T + 1))
        events += (
            80.0 * N * span * span
            + N * near * (T + 1) * 20.0
            + N * near * (130 + B / 2)
            + lines * (T + 1) * (8 + B)
        )
    fields = ("users.count", "uavs.slots", "users.mobility", "uavs.coverage_radius", *levels)
    return [MemoryPart("moving coverage", events, fields)]


def episode_memory(scn: Scenario) -> list[MemoryPart]:
    """The estimate of the memory one episode of ``scn`` needs, by part (module docstring)."""
    u, a, o = scn.users, scn.uavs, scn.observation
    N, T, K, H = u.count, a.slots, a.count, o.history
    c = scn.area.cells_per_side
    n = 2 * c
    G = (n + 1) ** 2
    P = 2 * c * (c + 1) + 1
    half = scn.area.side / n
    B = N / 8 + 32
    parts = [
        MemoryPart("lattice tables", 1000.0 * G + 120.0 * P, ("area.cells_per_side",)),
        MemoryPart("users", 150.0 * N, ("users.count",)),
    ]
    parts += _coverage_parts(scn, N, T, K, G, n, half, B)
    record = (
        min(T, N) * B
        + (T + 1) * (160 + 64.0 * K)
        + (math.ceil(math.log2(T + 1)) + K + 2) * B
        + 16.0 * N
    )
    parts.append(MemoryPart("episode record", record, ("uavs.slots", "uavs.count", "users.count")))
    if o.mode == "paper":
        obs = 20.0 * K * (H + T) + 50.0 * H
        fields = ("observation.history", "uavs.slots", "uavs.count")
    elif o.mode == "team":
        f = 2 * K + 4
        obs = 4.0 * K * (H + T) * f + 14.0 * H * f
        fields = ("uavs.count", "observation.history", "uavs.slots")
    else:
        ch = 6 if o.hotspot_prior else 5
        obs = 12.0 * K * ch * G + 40.0 * G + 10.0 * ch * G
        obs += 36_000.0 * G if o.hotspot_prior else 0.0
        fields = ("area.cells_per_side", "uavs.count")
    parts.append(MemoryPart(f"{o.mode} observations", obs, fields))
    return parts


def _is_default(scn: Scenario, path: str) -> bool:
    """Whether the field ``path`` (``users.count``) holds its schema default."""
    obj: object = scn
    value: object = scn
    for name in path.split("."):
        fields = getattr(type(obj), "model_fields", {})
        if name not in fields:
            return False
        default, value = fields[name].default, getattr(obj, name)
        obj = value
    return bool(value == default)


def check_memory(scn: Scenario) -> None:
    """Raise :class:`FieldRuleError` (``fields: ...``) when an episode would exceed the budget."""
    parts = episode_memory(scn)
    total = math.fsum(p.bytes for p in parts)
    try:
        budget = memory_budget()
    except ScenarioError as exc:  # a bad variable: named after the scenario's source
        raise FieldRuleError(str(exc)) from None
    if total <= budget:
        return
    big = max(parts, key=lambda p: p.bytes)
    changed = [f for f in big.fields if not _is_default(scn, f)]
    raise FieldRuleError(
        f"{', '.join(changed or big.fields)}: one episode would need about {_fmt_bytes(total)} of memory "
        f"({big.name}: {_fmt_bytes(big.bytes)}), over the budget of {_fmt_bytes(budget)}; "
        f"use smaller sizes, or raise the budget with {MEMORY_BUDGET_ENV}"
    )


def _length(field: str, value: float) -> None:
    if not (MIN_LENGTH <= value <= MAX_LENGTH):
        raise FieldRuleError(
            f"{field}: {value:g} m is outside [{MIN_LENGTH:g}, {MAX_LENGTH:g}] m, the lengths for "
            "which squared distances stay finite float64 numbers"
        )


def check_numbers(scn: Scenario) -> None:
    """Raise :class:`FieldRuleError` when a number would break the float64 arithmetic of an episode."""
    side, c = scn.area.side, scn.area.cells_per_side
    _length("area.side", side)
    _length("area.side / (2·area.cells_per_side) (the half cell)", side / (2 * c))
    _length("uavs.coverage_radius", scn.coverage_radius)
    u, T = scn.users, scn.uavs.slots
    jitter = _jitter(scn)
    travel = _max_speed(scn) * T + REACH_SIGMAS * jitter * math.sqrt(T)
    for i, cl in enumerate(u.clusters):
        sigma = max(cl.sigma)
        if sigma > MAX_LENGTH:
            _length(f"users.clusters[{i}] (σ)", sigma)
        spread = REACH_SIGMAS * sigma if u.out_of_area == "keep" else 0.0
        reach = max(abs(cl.mean[0]), abs(cl.mean[1])) + spread + travel
        limit = min(MAX_LENGTH, MAX_HALF_CELLS * side / (2 * c))
        if not reach <= limit:
            parts = ["the cluster mean"] + (["40σ (out_of_area: keep)"] if spread else [])
            parts += ["speed·T"] if travel and _max_speed(scn) else []
            parts += ["40·jitter·√T"] if jitter else []
            where = f"users.clusters[{i}]" + (", users.mobility" if u.mobility is not None else "")
            raise FieldRuleError(
                f"{where}: users can get {reach:g} m from the origin ({' + '.join(parts)}), "
                f"beyond {limit:g} m, where positions in half cells lose their precision"
            )
    for name in ("new_point_bonus", "out_of_area_penalty", "overlap_penalty"):
        v = getattr(scn.reward, name)
        if abs(v) > MAX_LENGTH:
            raise FieldRuleError(f"reward.{name}: magnitude {abs(v):g} is above {MAX_LENGTH:g}")


def min_inside_mass(n_users: int) -> float:
    """The least mass inside the area for ``out_of_area: resample``: the p for which
    ``n_users · (1 − p)^MAX_RESAMPLE_ROUNDS`` equals :data:`RESAMPLE_FAILURE_ODDS`."""
    log_q = math.log(RESAMPLE_FAILURE_ODDS / n_users) / MAX_RESAMPLE_ROUNDS
    return -math.expm1(log_q)
