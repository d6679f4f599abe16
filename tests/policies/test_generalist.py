"""The bundled models (``--policy generalist``, ``--policy city-generalist``): each file is what
its card says, the card's command made it, and it still gives the card's scores.

Scores are compared with a tolerance: on another CPU torch picks other float kernels, the
Q-values differ in the last bits and a near-tie between two actions can flip in an episode or
two; the users of every other episode must be the card's exactly."""

from __future__ import annotations

import hashlib
import json
from dataclasses import asdict, fields
from pathlib import Path
from typing import Any

import pytest

from uavmulti import load_scenario, parallel_env
from uavmulti.analysis.evaluation import evaluate
from uavmulti.policies import make_policy
from uavmulti.policies.generalist import BUNDLED_MODEL, BUNDLED_MODELS, bundled_model_path
from uavmulti.rl.config import TrainConfig
from uavmulti.rl.device import torch_threads
from uavmulti.rl.learners import LearnerSettings
from uavmulti.rl.loader import read_metadata

ROOT = Path(__file__).resolve().parents[2]
CARDS = {
    name: json.loads((ROOT / "uavmulti" / "models" / model.card).read_text())
    for name, model in BUNDLED_MODELS.items()
}
CARD = CARDS["generalist"]
#: What each card's command must be (the test reads it back through the CLI's parser).
COMMANDS = {
    "generalist": "uavmulti train families/mixed --preset generalist --seed 0",
    "city-generalist": "uavmulti train families/city --preset generalist --seed 0",
}
FAMILIES = {"generalist": "families/mixed", "city-generalist": "families/city"}
#: Settings that do not change what is learned (where the run is written, what it prints, the
#: evaluation after training: its episodes and seeds; probes have their own seeds).
NOT_LEARNING = {
    "out", "runs_dir", "resume", "progress", "tensorboard", "device", "eval_episodes", "eval_seed",
}  # fmt: skip
#: At most this many episodes of a check may end otherwise than the card says (a flipped
#: near-tie on another CPU), and the mean may move by at most this many users.
MAX_CHANGED_EPISODES = 2
#: The mean's tolerance: one user of the 1 km world's 100; 1 % of a city world's thousands.
USERS_TOLERANCE = 1.0
CITY_RELATIVE_TOLERANCE = 0.01


@pytest.mark.parametrize("name", sorted(BUNDLED_MODELS))
def test_the_bundled_file_is_the_one_the_card_describes(name: str) -> None:
    card = CARDS[name]
    raw = bundled_model_path(name).read_bytes()
    assert hashlib.sha256(raw).hexdigest() == card["sha256"]
    assert len(raw) == card["bytes"] <= 2 * 1024 * 1024  # small enough to ship in the package
    meta = read_metadata(bundled_model_path(name))
    assert {k: meta.get(k) for k in card["metadata"]} == card["metadata"]
    assert card.get("team_decode", "argmax") == make_policy(name).team_decode
    assert card.get("no_back", False) == make_policy(name).describe().get("no_back", False)


@pytest.mark.parametrize("name", sorted(BUNDLED_MODELS))
def test_the_card_command_is_the_recorded_training_run(name: str, capsys) -> None:
    # the card's command, resolved as the CLI resolves it: every setting that shapes learning
    # is the recorded one (a preset or CLI default changed since would no longer reproduce the
    # bundled file)
    import argparse

    from uavmulti.cli.train_args import add_train_arguments, config_from_args

    card = CARDS[name]
    assert card["command"] == COMMANDS[name]
    words = card["command"].split()[2:]
    args = add_train_arguments(argparse.ArgumentParser()).parse_args(words)
    expected = asdict(config_from_args(args))
    capsys.readouterr()  # the team-size note a family prints
    meta = read_metadata(bundled_model_path(name))
    assert (meta["scenario"], meta["preset"], meta["seed"]) == (FAMILIES[name], "generalist", 0)
    recorded = meta["config"]
    learning = sorted(set(expected) - NOT_LEARNING)
    # the learner's fields came after the file: a DQN's, they are PPO's settings and unused
    later = {f.name for f in fields(LearnerSettings)}
    assert expected["algo"] == "dqn"
    # any other setting added since the recording must keep its default (the recorded behaviour)
    defaults = asdict(TrainConfig())
    newer = sorted(set(learning) - set(recorded) - later)
    assert {k: expected[k] for k in newer} == {k: defaults[k] for k in newer}
    kept = [k for k in learning if k in recorded]
    assert {k: recorded[k] for k in kept} == {k: expected[k] for k in kept}


@pytest.mark.parametrize("name", sorted(BUNDLED_MODELS))
def test_the_card_documents_the_bundled_file(name: str) -> None:
    text = (ROOT / "docs" / "pretrained.md").read_text()
    assert CARDS[name]["sha256"][:16] in text
    assert CARDS[name]["command"] in text


@pytest.mark.slow
@pytest.mark.parametrize(
    ("policy_name", "name"),
    [(p, n) for p in sorted(CARDS) for n in sorted(CARDS[p]["scores"])],
)
def test_the_bundled_model_keeps_its_scores(policy_name: str, name: str) -> None:
    want = CARDS[policy_name]["scores"][name]
    policy = make_policy(policy_name)
    scn = load_scenario(name)
    with torch_threads(1):
        res = evaluate(
            scn,
            policy,
            episodes=want["episodes"],
            seed=want["seed"],
            overrides=policy.env_overrides(scn),
        )
    got = res["per_episode"]["distinct_users"]
    changed = sum(a != b for a, b in zip(got, want["distinct_users"], strict=True))
    assert changed <= MAX_CHANGED_EPISODES
    mean = want["distinct_users_mean"]
    tolerance = USERS_TOLERANCE if policy_name == "generalist" else CITY_RELATIVE_TOLERANCE * mean
    assert res["summary"]["distinct_users_mean"] == pytest.approx(mean, abs=tolerance)
    assert res["policy"] == policy_name


@pytest.mark.parametrize("name", sorted(BUNDLED_MODELS))
def test_the_policy_records_the_package_relative_model(name: str) -> None:
    policy = make_policy(name)
    assert policy.describe()["model"] == BUNDLED_MODELS[name].relative
    assert policy.describe()["name"] == name
    assert BUNDLED_MODELS["generalist"].relative == BUNDLED_MODEL


@pytest.mark.parametrize("name", sorted(BUNDLED_MODELS))
def test_a_model_file_is_refused_for_the_bundled_policy(name: str) -> None:
    with pytest.raises(ValueError, match=f"^policy '{name}' is the bundled model"):
        make_policy(name, model="runs/x/model.zip")


def test_it_is_refused_outside_its_family_in_one_line() -> None:
    policy = make_policy("generalist")
    env = parallel_env("paper/small_var_k4", n_uavs=5, obs="demand")  # the family flies 1-4
    env.reset(seed=0)
    with pytest.raises(ValueError) as err:
        policy.reset(env, seed=0)
    assert "families/mixed" in str(err.value) and "\n" not in str(err.value)


def test_the_city_model_is_refused_outside_its_family_in_one_line() -> None:
    policy = make_policy("city-generalist")
    env = parallel_env("paper/large_var_k4", obs="demand_pyramid")  # 1 km: outside the family
    env.reset(seed=0)
    with pytest.raises(ValueError) as err:
        policy.reset(env, seed=0)
    assert "families/city" in str(err.value) and "\n" not in str(err.value)
    # --allow-other-scenario runs it there (its observation has one length on every world)
    lenient = make_policy("city-generalist", allow_other_scenario=True)
    res = evaluate(load_scenario("paper/large_var_k4"), lenient, episodes=1, seed=0)
    assert res["summary"]["distinct_users_mean"] > 0


def test_the_city_model_does_not_fly_back_by_default_and_the_rule_can_be_turned_off() -> None:
    assert make_policy("city-generalist").describe()["no_back"] is True
    assert "no_back" not in make_policy("city-generalist", no_back=False).describe()
    assert "no_back" not in make_policy("generalist").describe()
    assert make_policy("generalist", no_back=True).describe()["no_back"] is True
    with pytest.raises(ValueError, match=r"^policy 'city-generalist': no_back: expected true or"):
        make_policy("city-generalist", no_back="yes")


def _keep_path(paths: list[Any]) -> Any:
    return lambda _, result: paths.append(result.trajectory)


def test_alone_on_the_1_km_world_the_city_model_no_longer_goes_back_and_forth() -> None:
    # an episode on which the plain network settles into flying between two hover points
    scn = load_scenario("paper/small_var_k4")
    users, reversals = {}, {}
    for no_back in (False, True):
        policy = make_policy("city-generalist", allow_other_scenario=True, no_back=no_back)
        paths: list[Any] = []
        with torch_threads(1):
            res = evaluate(scn, policy, episodes=1, seed=920_000, on_episode=_keep_path(paths))
        users[no_back] = res["summary"]["distinct_users_mean"]
        path = [p[0] for p in paths[0]]
        turns = zip(path, path[1:], path[2:], strict=False)
        reversals[no_back] = sum(c == a != b for a, b, c in turns)
    assert reversals[True] == 0 < reversals[False]
    assert users[True] >= 97 > users[False]  # 30 users on this machine: stuck from slot 5 on
