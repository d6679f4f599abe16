"""What the command line prints: the one-line scenario summary and the short results table."""

from __future__ import annotations

from typing import Any

from ..analysis.metrics import format_mean_ci
from ..analysis.results import sizes_text
from ..console import plural

__all__ = ["describe_scenario", "results_table"]


def _motion(scn: Any) -> str:
    u = scn.users
    if not u.moving:
        return "stationary users"
    mob = u.mobility
    if mob is not None and mob.model == "random_waypoint":
        (v0, v1), (p0, p1) = mob.speed, mob.pause
        pause = f"{p0} slot" if p0 == p1 == 1 else f"{p0}–{p1} slots"
        return f"random-waypoint users ({v0:g}–{v1:g} m/slot, pause {pause})"
    if mob is not None and mob.model == "gauss_markov":
        return (
            f"Gauss–Markov users (α = {mob.alpha:g}, {mob.speed:g} m/slot at "
            f"{mob.direction:.3f} rad, noise {mob.speed_std:g} m/slot and "
            f"{mob.direction_std:g} rad)"
        )
    if mob is not None and all(c.velocity is None for c in u.clusters):
        motion = f"mobile users ({mob.speed:g} m/slot at {mob.direction:.3f} rad"
        return motion + (f", jitter {mob.jitter_std:g} m/slot)" if mob.jitter_std else ")")
    return "mobile users (per-cluster velocities)"


def _metres(values: Any) -> str:
    return " / ".join(f"{v:.4g}" for v in values) + " m"


def _radius(scn: Any) -> str:
    """``R = 50 m``; for the air-to-ground channel its settings and the radius per altitude."""
    cov, levels = scn.coverage, scn.altitude_levels
    if not cov.uses_channel:
        alt = f" at altitude {levels[0]:g} m" if levels else ""
        return f"R = {scn.coverage_radius:g} m{alt}"
    env = cov.environment
    name = (
        env
        if isinstance(env, str)
        else (f"a = {env.a:g}, b = {env.b:g}, η = {env.eta_los_db:g}/{env.eta_nlos_db:g} dB")
    )
    text = (
        f"{cov.model} channel ({name}, {cov.frequency_hz / 1e9:g} GHz, threshold "
        f"{cov.threshold_db:g} dB, LoS {scn.los_model}): R = {_metres(scn.radii)} at "
        f"{_metres(levels)} altitude"
    )
    if len(levels) > 1:
        text += f" (start {levels[scn.start_level]:g} m, actions 9 climb, 10 descend)"
    if scn.los_radii is not None:
        text += f", LoS / NLoS R = {', '.join(f'{a:.4g}/{b:.4g}' for a, b in scn.los_radii)} m"
    if scn.buildings is not None:
        fp = scn.buildings
        text += f", {len(fp)} buildings up to {fp.tallest:g} m ({scn.area.buildings.file})"
    return text


def describe_scenario(scn: Any) -> str:
    """The one-line summary ``validate`` prints for a scenario (the radio and motion settings
    only where they are not the defaults)."""
    u, a = scn.users, scn.uavs
    if isinstance(a.start, str):
        start = f"start {a.start}"
    else:
        start = "start " + " ".join(f"({x:g}, {y:g})" for x, y in a.start)
    cap = f", capacity {plural(scn.capacity, 'user')} per UAV" if scn.capacity is not None else ""
    return (
        f"{scn.name}: {plural(a.count, 'UAV')}, {plural(u.count, 'user')}, "
        f"{plural(len(u.clusters), 'cluster')}, {plural(a.slots, 'slot')}, {_radius(scn)}{cap}, "
        f"{scn.area.side:g} m × {scn.area.side:g} m "
        f"in {scn.area.cells_per_side}×{scn.area.cells_per_side} cells, {start}, {_motion(scn)}, "
        f"observation {scn.observation.mode}"
    )


_fmt = format_mean_ci


def results_table(results: dict[str, Any]) -> str:
    """The short text table ``evaluate`` prints."""
    s = results["summary"]
    e = results["episodes"]
    seeds = (
        f"seed {results['seed']}"
        if e == 1
        else f"seeds {results['seed']}..{results['seed'] + e - 1}"
    )
    family = "family" in results  # each episode its own draw: the sizes are ranges
    k = sizes_text(results, "n_uavs") if family else ""
    team = (
        f"{k} UAV{'' if k == '1' else 's'} per episode"
        if family
        else plural(results["n_uavs"], "UAV")
    )
    of = (
        f"{sizes_text(results, 'n_users')} (each episode's own N)" if family else results["n_users"]
    )
    lines = [
        f"{results['policy']} on {results['scenario']}: {team}, {plural(e, 'episode')} ({seeds})",
        f"  distinct users   {_fmt(s['distinct_users_mean'], s['distinct_users_ci95'])}  of {of} (95 % CI)",
        f"  Pr(U = N)        {s['p_all_users']:.3f}",
        f"  mean delay       {_fmt(s['avg_delay_mean'], s.get('avg_delay_ci95'))} slots"
        f"  ({s.get('avg_delay_undefined', 0)} undefined)",
        f"  fairness F_T     {_fmt(s.get('fairness_mean'), s.get('fairness_ci95'), 3)}",
    ]
    if "covered_fraction_mean" in s:
        frac = _fmt(s["covered_fraction_mean"], s["covered_fraction_ci95"], 3)
        lines.insert(3, f"  covered U / N    {frac} (95 % CI)")
    if "gap_ratio_mean" in s:
        lines.append(f"  U / U_oracle     {_fmt(s['gap_ratio_mean'], s.get('gap_ratio_ci95'), 3)}")
    if "gap_ratio_lb_mean" in s:  # against the proven bound: never above the true ratio
        lb = _fmt(s["gap_ratio_lb_mean"], s.get("gap_ratio_lb_ci95"), 3)
        lines.append(f"  U / bound        {lb}")
    return "\n".join(lines)
