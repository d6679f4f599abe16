"""The radio and motion fields of a scenario: the ``coverage`` section, altitudes, capacity and the
mobility models. Every rule a user can break is one line naming the file and the field (by the
loader and by ``uavmulti validate``, exit 2, no traceback); the defaults leave every bundled
scenario as it was; the derived values follow the channel; overrides reach the new fields."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import pytest

from uavmulti import ScenarioError, bundled_scenarios, load_scenario
from uavmulti.channel import Channel, ground_radius
from uavmulti.cli import app as cli
from uavmulti.cli.text import describe_scenario
from uavmulti.scenario import Scenario
from uavmulti.scenario.limits import episode_memory

CLUSTER = "    - {weight: 1.0, mean: [500, 500], variance: 100}\n"
BASE = "name: t\nusers:\n  clusters:\n" + CLUSTER
A2G = BASE + "coverage: {model: a2g}\n"


def mobile(mobility: str, cluster: str = CLUSTER) -> str:
    return f"name: t\nusers:\n  mobility: {mobility}\n  clusters:\n{cluster}"


def write(tmp_path: Path, text: str) -> Path:
    p = tmp_path / "s.yaml"
    p.write_text(text, encoding="utf-8")
    return p


# (file text, the field the message must name, a phrase of the message)
REFUSED: dict[str, tuple[str, str, str]] = {
    "disk_with_altitudes": (
        BASE + "uavs: {altitudes: [60, 100]}\n",
        "uavs.altitudes",
        "only with coverage.model: a2g",
    ),
    "a2g_without_altitude": (A2G, "uavs.altitude", "needs the UAVs' altitude"),
    "a2g_with_disk_radius": (
        A2G + "uavs: {altitude: 100, coverage_radius: 50}\n",
        "uavs.coverage_radius",
        "not with coverage.model: a2g (the radius follows from the channel and the altitude; "
        "remove it)",
    ),
    "unknown_environment": (
        BASE + "coverage: {model: a2g, environment: rural}\nuavs: {altitude: 100}\n",
        "coverage.environment",
        "'urban'",
    ),
    "environment_missing_parameter": (
        BASE + "coverage: {model: a2g, environment: {a: 1, b: 0.1, eta_los_db: 1}}\n"
        "uavs: {altitude: 100}\n",
        "coverage.environment.eta_nlos_db",
        "required field is missing",
    ),
    "environment_unknown_parameter": (
        BASE + "coverage: {model: a2g, environment: {a: 1, b: 0.1, eta_los_db: 1, "
        "eta_nlos_db: 2, c: 3}}\nuavs: {altitude: 100}\n",
        "coverage.environment.c",
        "expected one of: a, b, eta_los_db, eta_nlos_db",
    ),
    "environment_nlos_below_los": (
        BASE + "coverage: {model: a2g, environment: {a: 1, b: 0.1, eta_los_db: 5, "
        "eta_nlos_db: 2}}\nuavs: {altitude: 100}\n",
        "coverage.environment",
        "must be at least eta_los_db",
    ),
    "negative_altitude": (A2G + "uavs: {altitude: -5}\n", "uavs.altitude", "greater than 0"),
    "zero_altitude": (A2G + "uavs: {altitude: 0}\n", "uavs.altitude", "greater than 0"),
    "negative_altitude_in_list": (
        A2G + "uavs: {altitudes: [-10, 100]}\n",
        "uavs.altitudes[0]",
        "greater than 0",
    ),
    "altitudes_not_increasing": (
        A2G + "uavs: {altitudes: [100, 60]}\n",
        "uavs.altitudes",
        "strictly increasing",
    ),
    "one_altitude_in_list": (
        A2G + "uavs: {altitudes: [100]}\n",
        "uavs.altitudes",
        "at least two",
    ),
    "start_altitude_not_listed": (
        A2G + "uavs: {altitude: 120, altitudes: [60, 100, 140]}\n",
        "uavs.altitude",
        "not one of uavs.altitudes [60, 100, 140]",
    ),
    "threshold_below_loss_at_altitude": (
        BASE + "coverage: {model: a2g, max_path_loss_db: 70}\nuavs: {altitude: 100}\n",
        "uavs.altitude, coverage.max_path_loss_db",
        "at 100 m nobody can be covered",
    ),
    "threshold_too_low_at_top_level": (
        A2G + "uavs: {altitudes: [60, 100, 4000]}\n",
        "uavs.altitudes[2]",
        "at 4000 m nobody can be covered",
    ),
    "random_los_uses_the_los_loss": (
        BASE + "coverage: {model: a2g, max_path_loss_db: 90, los: random}\nuavs: {altitude: 500}\n",
        "uavs.altitude",
        "the LoS path loss directly below a UAV is 93.45 dB",
    ),
    "budget_too_low": (
        BASE + "coverage: {model: a2g, tx_power_dbm: 0, noise_dbm: -60, min_snr_db: 5}\n"
        "uavs: {altitude: 100}\n",
        "uavs.altitude, the link budget (tx_power_dbm − noise_dbm − min_snr_db)",
        "above the threshold of 55 dB",
    ),
    "budget_partial": (
        BASE + "coverage: {model: a2g, tx_power_dbm: 20, min_snr_db: 5}\nuavs: {altitude: 100}\n",
        "coverage.noise_dbm",
        "needs all three",
    ),
    "budget_and_max_path_loss": (
        BASE + "coverage: {model: a2g, max_path_loss_db: 100, tx_power_dbm: 20, "
        "noise_dbm: -90, min_snr_db: 10}\nuavs: {altitude: 100}\n",
        "coverage.max_path_loss_db",
        "not both",
    ),
    "threshold_beyond_lengths": (
        BASE + "coverage: {model: a2g, max_path_loss_db: 1e6}\nuavs: {altitude: 100}\n",
        "coverage.max_path_loss_db",
        "beyond 1e+75 m",
    ),
    "channel_field_with_disk": (
        BASE + "coverage: {environment: suburban}\n",
        "coverage.environment",
        "only with coverage.model: a2g",
    ),
    "random_los_with_disk": (
        BASE + "coverage: {los: random}\n",
        "coverage.los",
        "only with coverage.model: a2g",
    ),
    "unknown_coverage_model": (
        BASE + "coverage: {model: cone}\n",
        "coverage.model",
        "'disk', 'a2g' or 'sinr'",
    ),
    "bad_los": (
        BASE + "coverage: {model: a2g, los: sometimes}\nuavs: {altitude: 100}\n",
        "coverage.los",
        "'mean' or 'random'",
    ),
    "zero_frequency": (
        BASE + "coverage: {model: a2g, frequency_hz: 0}\nuavs: {altitude: 100}\n",
        "coverage.frequency_hz",
        "greater than 0",
    ),
    "capacity_zero": (BASE + "uavs: {capacity: 0}\n", "uavs.capacity", "greater than 0"),
    "capacity_fraction": (BASE + "uavs: {capacity: 2.5}\n", "uavs.capacity", "valid integer"),
    "capacity_boolean": (BASE + "uavs: {capacity: true}\n", "uavs.capacity", "boolean"),
    "velocity_with_random_waypoint": (
        mobile(
            "{model: random_waypoint}",
            "    - {weight: 1.0, mean: [500, 500], variance: 100, velocity: [1, 0]}\n",
        ),
        "users.clusters[0].velocity",
        "only with users.mobility.model: drift",
    ),
    "velocity_with_gauss_markov": (
        mobile(
            "{model: gauss_markov}",
            "    - {weight: 1.0, mean: [500, 500], variance: 100, velocity: [1, 0]}\n",
        ),
        "users.clusters[0].velocity",
        "only with users.mobility.model: drift",
    ),
    "waypoint_speed_min_above_max": (
        mobile("{model: random_waypoint, speed: [2, 1]}"),
        "users.mobility.speed",
        "min ≤ max",
    ),
    "waypoint_speed_zero": (
        mobile("{model: random_waypoint, speed: [0, 1]}"),
        "users.mobility.speed[0]",
        "greater than 0",
    ),
    "waypoint_speed_one_number": (
        mobile("{model: random_waypoint, speed: 1}"),
        "users.mobility.speed",
        "valid tuple",
    ),
    "waypoint_pause_negative": (
        mobile("{model: random_waypoint, pause: [-1, 2]}"),
        "users.mobility.pause[0]",
        "greater than or equal to 0",
    ),
    "waypoint_pause_fraction": (
        mobile("{model: random_waypoint, pause: [0, 1.5]}"),
        "users.mobility.pause[1]",
        "valid integer",
    ),
    "waypoint_pause_min_above_max": (
        mobile("{model: random_waypoint, pause: [3, 1]}"),
        "users.mobility.pause",
        "min ≤ max",
    ),
    "gauss_markov_alpha_above_one": (
        mobile("{model: gauss_markov, alpha: 1.5}"),
        "users.mobility.alpha",
        "less than or equal to 1",
    ),
    "gauss_markov_alpha_negative": (
        mobile("{model: gauss_markov, alpha: -0.1}"),
        "users.mobility.alpha",
        "greater than or equal to 0",
    ),
    "gauss_markov_negative_std": (
        mobile("{model: gauss_markov, speed_std: -1}"),
        "users.mobility.speed_std",
        "greater than or equal to 0",
    ),
    "unknown_mobility_model": (
        mobile("{model: brownian}"),
        "users.mobility",
        "expected one of 'drift', 'random_waypoint', 'gauss_markov'",
    ),
    "drift_field_with_gauss_markov": (
        mobile("{model: gauss_markov, jitter_std: 1}"),
        "users.mobility.jitter_std",
        "expected one of: model, alpha, speed, direction, speed_std, direction_std",
    ),
    "waypoint_unknown_field": (
        mobile("{model: random_waypoint, direction: 1}"),
        "users.mobility.direction",
        "expected one of: model, speed, pause",
    ),
    "per_slot_tables_over_budget": (
        "name: t\ncoverage: {model: a2g, los: random}\n"
        "uavs: {altitudes: [60, 100, 140], slots: 20000}\nusers:\n  count: 20000\n"
        "  clusters:\n" + CLUSTER,
        "users.count, uavs.slots, uavs.altitudes",
        "coverage tables per slot",
    ),
    "tracks_over_budget": (
        "name: t\nuavs: {slots: 100000}\nusers:\n  count: 100000\n"
        "  mobility: {model: gauss_markov}\n  clusters:\n" + CLUSTER,
        "users.count, uavs.slots",
        "one episode would need about",
    ),
}


@pytest.mark.parametrize("case", sorted(REFUSED))
def test_refused_in_one_line_naming_file_and_field(tmp_path, capsys, case):
    assert_refused(tmp_path, capsys, *REFUSED[case])


def assert_refused(tmp_path: Path, capsys: Any, text: str, field: str, phrase: str) -> None:
    """The file ``text`` is refused in one line starting with the file and ``field`` and holding
    ``phrase``, by the loader and by ``uavmulti validate`` (exit 2, the same line)."""
    path = write(tmp_path, text)
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    msg = str(info.value)
    assert "\n" not in msg
    assert msg.startswith(f"{path}: {field}"), msg
    assert phrase in msg, msg
    # the command line: exit 2, the same line, no traceback
    capsys.readouterr()
    assert cli.main(["validate", str(path)]) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err
    assert err.strip() == f"uavmulti: error: {msg}"


#: the bundled scenarios without the channel, capacity or radio mobility models
RADIO = [n for n in bundled_scenarios() if n.startswith("radio/")]
RADIO += ["city/a2g_3km_k12", "city/buildings_3km_k12"]
PAPER_WORLD = [n for n in bundled_scenarios() if n not in RADIO]


def test_only_radio_scenarios_use_the_radio_fields():
    for name in bundled_scenarios():
        scn = load_scenario(name)
        radio = (
            scn.coverage.model != "disk"
            or scn.altitude_levels != ()
            or scn.capacity is not None
            or (scn.users.mobility is not None and scn.users.mobility.model != "drift")
        )
        assert radio == (name in RADIO), name


@pytest.mark.parametrize("name", PAPER_WORLD)
def test_bundled_scenarios_keep_the_defaults(name):
    scn = load_scenario(name)
    assert scn.coverage.model == "disk" and scn.channel is None
    assert scn.n_levels == 1 and scn.n_actions == 9 and scn.start_level == 0
    assert scn.altitude_levels == ()
    assert scn.radii == (scn.coverage_radius,)
    assert scn.los_radii is None and scn.capacity is None
    m = scn.users.mobility
    assert m is None or m.model == "drift"
    # the summary line has none of the new settings
    line = describe_scenario(scn)
    assert "a2g" not in line and "capacity" not in line and "altitude" not in line


def test_drift_files_read_as_before(tmp_path):
    # `model` is optional: a drift section written before the other models reads the same
    old = load_scenario(write(tmp_path, mobile("{speed: 2, direction: 0.5, jitter_std: 1}")))
    new = load_scenario(
        write(tmp_path, mobile("{model: drift, speed: 2, direction: 0.5, jitter_std: 1}"))
    )
    assert old == new and old.users.mobility.model == "drift"
    assert (old.users.mobility.speed, old.users.mobility.jitter_std) == (2.0, 1.0)
    assert old.users.moving


def scenario(**sections: Any) -> Scenario:
    data: dict[str, Any] = {
        "name": "t/radio",
        "users": {"clusters": [{"weight": 1.0, "mean": [500, 500], "std": 10}]},
    }
    for section, fields in sections.items():
        data.setdefault(section, {}).update(fields)
    return Scenario.model_validate(data)


def test_a2g_derived_values():
    scn = scenario(
        coverage={"model": "a2g", "environment": "urban", "max_path_loss_db": 100},
        uavs={"altitude": 100, "altitudes": [60, 100, 140], "capacity": 20},
    )
    ch = Channel(9.61, 0.16, 1.0, 20.0, 2.0e9, 100.0)
    assert scn.channel == ch
    assert scn.altitude_levels == (60.0, 100.0, 140.0)
    assert (scn.start_level, scn.n_levels, scn.n_actions, scn.capacity) == (1, 3, 11, 20)
    assert scn.radii == tuple(ground_radius(h, ch) for h in (60.0, 100.0, 140.0))
    assert abs(scn.radii[1] - 261.0) <= 1.0
    assert scn.coverage_radius == scn.radii[1]
    assert scn.radii[0] < scn.radii[1] < scn.radii[2]  # below the optimal altitude
    assert scn.los_radii is None
    # without `altitude`, the UAVs start at the lowest level
    low = scn.replace(altitude=None)
    assert low.start_level == 0 and low.coverage_radius == scn.radii[0]


def test_random_los_radii_and_link_budget():
    scn = scenario(
        coverage={
            "model": "a2g",
            "environment": "dense_urban",
            "los": "random",
            "tx_power_dbm": 20,
            "noise_dbm": -90,
            "min_snr_db": 10,
        },
        uavs={"altitude": 100},
    )
    ch = scn.channel
    assert ch is not None and ch.threshold_db == 100.0
    assert scn.los_radii == ((ground_radius(100, ch, "los"), ground_radius(100, ch, "nlos")),)
    r_los, r_nlos = scn.los_radii[0]
    assert r_los > scn.radii[0] > r_nlos == 0.0  # dense urban NLoS covers nobody at 100 dB


def test_custom_environment_and_one_fixed_altitude():
    env = {"a": 9.61, "b": 0.16, "eta_los_db": 1.0, "eta_nlos_db": 20.0}
    custom = scenario(coverage={"model": "a2g", "environment": env}, uavs={"altitude": 100})
    preset = scenario(coverage={"model": "a2g"}, uavs={"altitude": 100})
    assert custom.channel == preset.channel and custom.radii == preset.radii
    assert (custom.n_levels, custom.n_actions) == (1, 9)
    # the disk model with an altitude: one level, the disk's radius
    disk = scenario(uavs={"altitude": 80})
    assert disk.altitude_levels == (80.0,) and disk.radii == (50.0,) and disk.n_actions == 9


def test_overrides_reach_the_new_fields():
    scn = scenario(coverage={"model": "a2g"}, uavs={"altitudes": [60, 100, 140]})
    assert scn.replace(altitude=140).start_level == 2
    assert scn.replace(capacity=5).capacity == 5
    assert scn.replace(coverage__los="random").los_radii is not None
    thr = scn.replace(coverage__max_path_loss_db=110)
    assert thr.channel is not None and thr.channel.threshold_db == 110.0
    assert all(a > b for a, b in zip(thr.radii, scn.radii, strict=True))
    with pytest.raises(ScenarioError, match="uavs.altitude: the start altitude 120 m"):
        scn.replace(altitude=120)
    with pytest.raises(ScenarioError, match="uavs.capacity: Input should be greater than 0"):
        scn.replace(capacity=0)
    disk = scenario()
    moved = disk.replace(
        users__mobility={"model": "random_waypoint", "speed": [0.5, 1.5], "pause": [0, 5]}
    )
    assert moved.users.mobility.model == "random_waypoint" and moved.users.moving
    assert moved.users.mobility.speed == (0.5, 1.5) and moved.users.mobility.pause == (0, 5)
    with pytest.raises(ScenarioError, match="coverage.environment: only with coverage.model"):
        disk.replace(coverage__environment="suburban")
    a2g = disk.replace(coverage__model="a2g", altitude=100)
    assert abs(a2g.coverage_radius - 261.0) <= 1.0
    # replace() round-trips the mobility union and the coverage section
    assert Scenario.model_validate(moved.model_dump()) == moved
    assert Scenario.model_validate(a2g.model_dump(mode="json")) == a2g


def test_parse_overrides_names(capsys, tmp_path):
    path = write(tmp_path, A2G + "uavs: {altitudes: [60, 100, 140]}\n")
    capsys.readouterr()
    assert cli.main(["validate", str(path), "--set", "altitude=100", "--set", "capacity=3"]) == 0
    out = capsys.readouterr().out
    assert "start 100 m" in out and "capacity 3 users per UAV" in out


def test_validate_prints_the_radio_settings(capsys, tmp_path):
    text = (
        "name: t\ncoverage: {model: a2g, los: random}\n"
        "uavs: {altitudes: [60, 100, 140], capacity: 20}\nusers:\n"
        "  mobility: {model: random_waypoint, speed: [0.5, 1.5], pause: [0, 5]}\n"
        "  clusters:\n" + CLUSTER
    )
    path = write(tmp_path, text)
    capsys.readouterr()
    assert cli.main(["validate", str(path)]) == 0
    out = capsys.readouterr().out.strip()
    assert len(out.splitlines()) == 1
    for phrase in (
        "a2g channel (urban, 2 GHz, threshold 100 dB, LoS random)",
        "R = 197.4 / 261.2 / 321 m at 60 / 100 / 140 m altitude",
        "start 60 m, actions 9 climb, 10 descend",
        "capacity 20 users per UAV",
        "random-waypoint users (0.5–1.5 m/slot, pause 0–5 slots)",
    ):
        assert phrase in out, (phrase, out)
    gm = write(tmp_path, mobile("{model: gauss_markov, alpha: 0.5}"))
    assert cli.main(["validate", str(gm)]) == 0
    assert "Gauss–Markov users (α = 0.5" in capsys.readouterr().out


def test_memory_estimate_counts_tables_per_slot_and_level():
    def part(scn: Scenario, name: str) -> float:
        return next(p.bytes for p in episode_memory(scn) if p.name == name)

    one = scenario(coverage={"model": "a2g"}, uavs={"altitude": 100})
    three = scenario(coverage={"model": "a2g"}, uavs={"altitudes": [60, 100, 140]})
    assert part(three, "coverage table") > part(one, "coverage table")
    rnd = scenario(coverage={"model": "a2g", "los": "random"}, uavs={"altitude": 100})
    per_slot = part(rnd, "coverage tables per slot")
    longer = rnd.replace(slots=rnd.uavs.slots * 2)
    grid = (2 * rnd.area.cells_per_side + 1) ** 2
    # at least one more table (a list of grid nodes) per added slot
    assert part(longer, "coverage tables per slot") > per_slot + rnd.uavs.slots * 8 * grid
    track = scenario(users={"mobility": {"model": "random_waypoint"}})
    assert part(track, "coverage tables per slot") > 0
    assert all(p.name != "moving coverage" for p in episode_memory(track))


def test_families_hold_only_the_paper_radio():
    fam = load_scenario("families/paper_like")
    scn = fam.draw(0)
    assert fam.contains(scn) is None
    assert "coverage.model" in fam.contains(scn.replace(coverage__model="a2g", altitude=100))
    assert "uavs.capacity" in fam.contains(scn.replace(capacity=3))
    still = [{**c.model_dump(), "velocity": None} for c in scn.users.clusters]
    moved = scn.replace(users__mobility={"model": "gauss_markov"}, users__clusters=still)
    assert "users.mobility.model" in fam.contains(moved)


def test_altitude_bounds_are_lengths():
    with pytest.raises(ValueError, match=r"uavs.altitudes\[1\]: 1e\+80 m is outside"):
        scenario(coverage={"model": "a2g"}, uavs={"altitudes": [100, 1e80]})
    # a threshold that covers far: radii are finite, sorted by altitude below the optimum
    far = scenario(
        coverage={"model": "a2g", "max_path_loss_db": 125}, uavs={"altitudes": [10, 1e4]}
    )
    assert all(math.isfinite(r) and r > 0 for r in far.radii)


def test_altitude_bounds_are_inclusive():
    """The lengths' range [1e-75, 1e75] m includes its ends: an altitude of exactly 1e-75 m is
    accepted (its ground radius is finite), one just below is refused."""
    low = scenario(coverage={"model": "a2g"}, uavs={"altitudes": [1e-75, 100]})
    assert low.uavs.altitudes == [1e-75, 100] and all(math.isfinite(r) for r in low.radii)
    with pytest.raises(ValueError, match=r"uavs.altitudes\[0\]: 9.9e-76 m is outside"):
        scenario(coverage={"model": "a2g"}, uavs={"altitudes": [9.9e-76, 100]})


DOCS = Path(__file__).resolve().parents[2] / "docs"


def yaml_blocks(doc: str) -> list[str]:
    text = (DOCS / doc).read_text(encoding="utf-8")
    return [b.split("```", 1)[0] for b in text.split("```yaml\n")[1:]]


def test_the_documented_examples_load(tmp_path):
    radio = load_scenario(write(tmp_path, "name: doc\n" + yaml_blocks("radio.md")[0]))
    assert radio.n_actions == 11 and radio.capacity == 20 and radio.start_level == 1
    assert radio.users.mobility.model == "random_waypoint"
    # the file of every default in scenarios.md is the paper's default scenario
    full = load_scenario(write(tmp_path, yaml_blocks("scenarios.md")[0]))
    assert full == load_scenario("paper/large_var_k4").replace(description=full.description)
