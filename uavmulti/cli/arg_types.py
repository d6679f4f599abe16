"""The check of ``--n-uavs`` against a scenario family: :func:`check_team_size`, the one place.

The argparse types every parser shares (``positive_int`` and the others) live a layer down, in
:mod:`uavmulti.arg_types`, so that the sweep's parser below ``cli/`` uses them too.
"""

from __future__ import annotations

from typing import Any

from .errors import CLIError

__all__ = ["check_team_size"]


def check_team_size(scenario: Any, n_uavs: int | None, option: str = "--n-uavs") -> None:
    """Refuse a team size that a scenario family never draws (a one-line
    :class:`~uavmulti.cli.errors.CLIError` naming ``option`` and the family's range). A single
    scenario takes any team size >= 1, and so does a family when ``n_uavs`` is None."""
    from ..scenario import ScenarioFamily

    if n_uavs is None or not isinstance(scenario, ScenarioFamily):
        return
    team = scenario.family.uavs
    if team.why_not(n_uavs) is not None:
        raise CLIError(
            f"{option} {n_uavs}: the scenario family {scenario.name} draws {team.describe()} "
            "UAVs; give one of those team sizes"
        )
