"""Scenarios: YAML files -> validated, frozen pydantic models (``docs/scenarios.md``).

:mod:`.schema` holds the models, their defaults and :meth:`Scenario.replace` (with :mod:`.fields`
the number types, :mod:`.radio` the ``coverage`` section, :mod:`.mobility` the mobility models,
:mod:`.derived` the radii per altitude); :mod:`.checks` the rules across fields
(:mod:`.radio_checks` those of the radio and motion fields); :mod:`.limits` the memory budget
and numeric limits; :mod:`.yamlfile` the strict YAML reader; :mod:`.loading` bundled names and
:func:`load_scenario`; :mod:`.overrides` the ``--set`` parser and override names;
:mod:`.sources` which file each scenario came from; :mod:`.buildings` the map of
``area.buildings`` and its checks, :mod:`.raycast` the line of sight through its buildings; :mod:`.errors` the one-line
:class:`ScenarioError`; :mod:`.family` (with :mod:`.distributions`, :mod:`.family_support` and
:mod:`.family_overrides`) scenario families, which draw a scenario per episode.
"""

from __future__ import annotations

from .errors import ScenarioError
from .family import ScenarioFamily, family_rng
from .loading import (
    SCENARIO_DIR,
    bundled_families,
    bundled_scenarios,
    load_scenario,
    resolve_scenario_path,
)
from .overrides import parse_overrides
from .schema import (
    Area,
    Cluster,
    CoverageConfig,
    Environment,
    GaussMarkov,
    Mobility,
    ObservationConfig,
    RandomWaypoint,
    RewardConfig,
    Scenario,
    UAVConfig,
    UsersConfig,
)

__all__ = [
    "Area",
    "Cluster",
    "CoverageConfig",
    "Environment",
    "GaussMarkov",
    "Mobility",
    "ObservationConfig",
    "RandomWaypoint",
    "RewardConfig",
    "SCENARIO_DIR",
    "Scenario",
    "ScenarioError",
    "ScenarioFamily",
    "UAVConfig",
    "UsersConfig",
    "bundled_families",
    "bundled_scenarios",
    "family_rng",
    "load_scenario",
    "parse_overrides",
    "resolve_scenario_path",
]
