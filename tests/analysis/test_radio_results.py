"""The results file of radio scenarios: per-episode ``altitudes`` only with altitude levels, the
``scenario_model`` block only when an option is on, both layouts, checks, and ``plot``."""

from __future__ import annotations

import json
from typing import Any

import pytest
from conftest import _merge

from uavmulti.analysis.evaluation import evaluate, run_episode
from uavmulti.analysis.figures import plot_results
from uavmulti.analysis.results import check_results, load_results, scenario_model
from uavmulti.envs.coverage import CoverageParallelEnv
from uavmulti.policies import make_policy
from uavmulti.scenario import Scenario, load_scenario
from uavmulti.scenario.schema import build_scenario

LEVELS = [60.0, 100.0, 140.0]


def radio(levels: bool = True, **extra: Any) -> Scenario:
    """paper/large_var_k4 with the urban channel (90 dB), at 100 m or on three levels."""
    data = load_scenario("paper/large_var_k4").model_dump(exclude_none=True)
    data["name"] = "test/radio"
    data["coverage"] = {"model": "a2g", "environment": "urban", "max_path_loss_db": 90}
    data["uavs"].pop("coverage_radius", None)
    data["uavs"]["altitude"] = 100
    data["uavs"]["slots"] = 12
    if levels:
        data["uavs"]["altitudes"] = LEVELS
    return build_scenario(_merge(data, extra), "test/radio")


@pytest.fixture(scope="module")
def levels_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("radio") / "r.json"
    scn = radio(uavs={"capacity": 5})
    res = evaluate(scn, "greedy", episodes=3, seed=4, n_uavs=2, out=out)
    return scn, out, res


def test_altitudes_per_episode_follow_the_levels(levels_run):
    scn, out, res = levels_run
    data = json.loads(out.read_text())
    alts = data["per_episode"]["altitudes"]
    assert alts == res["per_episode"]["altitudes"] and len(alts) == 3
    env = CoverageParallelEnv(scn, n_uavs=2)
    for i, ep in enumerate(alts):
        assert len(ep) == scn.uavs.slots + 1 and all(len(row) == 2 for row in ep)
        assert ep[0] == [100.0, 100.0]  # the start altitude
        run_episode(env, make_policy("greedy"), 4 + i)  # the same episode again
        assert ep == [[LEVELS[lv] for lv in row] for row in env.world.levels_trajectory]
    assert any(h != 100.0 for ep in alts for row in ep for h in row)  # greedy changed levels
    lines = [json.loads(x) for x in out.with_name("r.episodes.jsonl").read_text().splitlines()]
    assert [rec["altitudes"] for rec in lines] == alts
    keys = list(lines[0])
    assert keys.index("altitudes") == keys.index("trajectory") + 1


def test_scenario_model_block(levels_run):
    scn, out, _ = levels_run
    data = json.loads(out.read_text())
    keys = list(data)
    assert keys.index("scenario_model") == keys.index("slots") + 1
    model = data["scenario_model"]
    assert model["coverage_model"] == "a2g" and model["environment"] == "urban"
    assert model["los"] == "mean" and model["capacity"] == 5
    assert model["altitudes_m"] == LEVELS and model["start_altitude_m"] == 100.0
    assert model["radii_m"] == list(scn.radii)
    assert model["channel"]["threshold_db"] == 90.0 and model["channel"]["a"] == 9.61
    assert "mobility" not in model


def test_nothing_new_without_the_options(tmp_path):
    """The paper's scenario: no scenario_model, no altitudes (the golden files prove the bytes)."""
    res = evaluate("paper/large_var_k4", "greedy", episodes=2, out=tmp_path / "p.json")
    assert "scenario_model" not in res and "altitudes" not in res["per_episode"]
    line = json.loads((tmp_path / "p.episodes.jsonl").read_text().splitlines()[0])
    assert "altitudes" not in line
    assert scenario_model(load_scenario("multi/k4_two_uavs")) is None


def test_one_altitude_records_the_channel_but_no_altitudes(tmp_path):
    res = evaluate(radio(levels=False), "greedy", episodes=2, out=tmp_path / "a.json")
    assert res["scenario_model"]["altitudes_m"] == [100.0]
    assert "altitudes" not in res["per_episode"]
    wp = {"mobility": {"model": "random_waypoint", "speed": [1.0, 2.0]}}
    data = radio(levels=False).model_dump(exclude_none=True)
    data["uavs"]["coverage_radius"] = 50
    data.pop("coverage")
    data["uavs"].pop("altitude")
    disk_tracks = build_scenario(_merge(data, {"users": wp}), "test/tracks")
    assert scenario_model(disk_tracks) == {"mobility": "random_waypoint"}


def test_streamed_layout_and_plot(tmp_path):
    out = tmp_path / "s.json"
    evaluate(radio(), "greedy", episodes=3, seed=1, out=out, inline_episodes=2)
    data = json.loads(out.read_text())
    assert data["format"] == 2 and "per_episode" not in data and "scenario_model" in data
    loaded = load_results(out)
    assert "altitudes" not in loaded["per_episode"]  # skipped by default, like trajectories
    full = load_results(out, skip=("trajectory",))
    assert len(full["per_episode"]["altitudes"]) == 3
    written = plot_results([out], tmp_path / "fig")
    assert {p.name for p in written} >= {"ccdf.png", "coverage_curve.png", "summary.md"}


def test_plot_a_radio_file_beside_a_paper_file(levels_run, tmp_path):
    _, out, _ = levels_run
    disk = tmp_path / "disk.json"
    evaluate("paper/large_var_k4", "greedy", episodes=2, overrides={"slots": 12}, out=disk)
    written = plot_results([out, disk], tmp_path / "fig")
    assert (tmp_path / "fig" / "summary.md") in written
    assert "test/radio" in (tmp_path / "fig" / "summary.md").read_text()


def test_bad_altitudes_are_refused_in_one_line(levels_run):
    _, out, _ = levels_run
    data = json.loads(out.read_text())
    check_results(data)
    for bad in ([[[100.0, -5.0]]] * 3, [[100.0]] * 3, "x", [[[100.0]]] * 2):
        broken = dict(data, per_episode=dict(data["per_episode"], altitudes=bad))
        with pytest.raises(ValueError, match=r"^r\.json: per_episode\.altitudes: expected"):
            check_results(broken, source="r.json")
    with pytest.raises(ValueError, match=r"^r\.json: scenario_model: expected an object"):
        check_results(dict(data, scenario_model=[1]), source="r.json")
