"""A DQN trained on a scenario family (a generalist) runs on every scenario inside the family.

It records the family without the team size the run fixed (``--n-uavs``), so it is accepted for
every team size in the family's range; evaluating it on a scenario with another observation
mode gives the env the model's observation; a scenario outside the family is refused in one
line.
"""

from __future__ import annotations

import json
import zipfile

import pytest

from uavmulti.cli import app as cli
from uavmulti.policies import make_policy
from uavmulti.scenario import load_scenario


@pytest.fixture(scope="module")
def generalist(tmp_path_factory):
    out = tmp_path_factory.mktemp("gen") / "run"
    argv = ["train", "families/mixed", "--preset", "generalist", "--n-uavs", "1"]
    argv += ["--timesteps", "600", "--eval-episodes", "0", "--out", str(out), "--no-progress"]
    argv += ["--demo-episodes", "2", "--pretrain-steps", "10"]
    assert cli.main(argv) == 0
    return out / "model.zip"


def _meta(model):
    with zipfile.ZipFile(model) as z:
        return json.loads(z.read("uavmulti.json"))


@pytest.mark.slow
def test_the_recorded_family_keeps_its_team_range(generalist):
    meta = _meta(generalist)
    assert meta["n_uavs"] == 1
    assert meta["family"]["family"]["uavs"]["uniform"] == [1, 4]
    assert meta["obs_mode"] == "demand"


@pytest.mark.slow
def test_env_overrides_give_the_models_observation(generalist):
    policy = make_policy("dqn", model=str(generalist))
    assert policy.env_overrides(load_scenario("paper/large_var_k4")) == {"obs": "demand"}
    demand = load_scenario("paper/large_var_k4").replace(obs="demand")
    assert policy.env_overrides(demand) == {}


@pytest.mark.slow
@pytest.mark.parametrize("scenario", ["paper/large_var_k4", "multi/k8_four_uavs"])
def test_evaluate_runs_the_generalist_inside_its_family(generalist, scenario, tmp_path, capsys):
    out = tmp_path / "r.json"
    argv = ["evaluate", scenario, "--policy", "dqn", "--model", str(generalist)]
    assert cli.main([*argv, "--episodes", "2", "--out", str(out), "--no-progress"]) == 0
    res = json.loads(out.read_text())
    assert res["scenario"] == scenario and len(res["per_episode"]["distinct_users"]) == 2


@pytest.mark.slow
def test_a_scenario_outside_the_family_is_refused_in_one_line(generalist, tmp_path, capsys):
    scn = tmp_path / "other_lattice.yaml"
    scn.write_text(
        "name: other_lattice\narea: {side: 1000, cells_per_side: 8}\n"
        "users: {clusters: [{weight: 1, mean: [500, 600], std: 20}]}\n"
    )
    out = tmp_path / "r.json"
    argv = ["evaluate", str(scn), "--policy", "dqn", "--model", str(generalist)]
    assert cli.main([*argv, "--episodes", "1", "--out", str(out), "--no-progress"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("uavmulti: error:")
    assert "families/mixed" in err[0] and not out.exists()


@pytest.mark.slow
def test_the_python_api_gives_a_generalist_its_observation_and_set_wins(generalist):
    from uavmulti.analysis.evaluation import evaluate

    policy = make_policy("dqn", model=str(generalist))
    res = evaluate("paper/large_var_k4", policy, episodes=1)  # no obs given: the model's
    assert res["overrides"] == {"obs": "demand"}
    with pytest.raises(ValueError, match="model "):  # the caller's overrides win
        evaluate("paper/large_var_k4", policy, episodes=1, overrides={"obs": "paper"})


def test_a_policy_without_a_model_needs_no_overrides() -> None:
    scn = load_scenario("paper/large_var_k4")
    assert make_policy("greedy").env_overrides(scn) == {}
    assert make_policy("random").env_overrides(scn) == {}
