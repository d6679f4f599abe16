"""The bundled generalist (``--policy generalist``): the file is what its card says, the card's
command made it, and it still gives the card's scores.

Scores are compared with a tolerance: on another CPU torch picks other float kernels, the
Q-values differ in the last bits and a near-tie between two actions can flip in an episode or
two; the users of every other episode must be the card's exactly."""

from __future__ import annotations

import hashlib
import json
from dataclasses import asdict, fields
from pathlib import Path

import pytest

from uavmulti import load_scenario, parallel_env
from uavmulti.analysis.evaluation import evaluate
from uavmulti.policies import make_policy
from uavmulti.policies.generalist import BUNDLED_MODEL, bundled_model_path
from uavmulti.rl.config import TrainConfig
from uavmulti.rl.device import torch_threads
from uavmulti.rl.learners import LearnerSettings
from uavmulti.rl.loader import read_metadata

ROOT = Path(__file__).resolve().parents[2]
CARD = json.loads((ROOT / "uavmulti" / "models" / "generalist.card.json").read_text())
#: Settings that do not change what is learned (where the run is written, what it prints, the
#: evaluation after training: its episodes and seeds; probes have their own seeds).
NOT_LEARNING = {
    "out", "runs_dir", "resume", "progress", "tensorboard", "device", "eval_episodes", "eval_seed",
}  # fmt: skip
#: At most this many episodes of a check may end otherwise than the card says (a flipped
#: near-tie on another CPU), and the mean may move by at most this many users.
MAX_CHANGED_EPISODES = 2
USERS_TOLERANCE = 1.0


def test_the_bundled_file_is_the_one_the_card_describes() -> None:
    raw = bundled_model_path().read_bytes()
    assert hashlib.sha256(raw).hexdigest() == CARD["sha256"]
    assert len(raw) == CARD["bytes"] <= 2 * 1024 * 1024  # small enough to ship in the package
    meta = read_metadata(bundled_model_path())
    assert {k: meta.get(k) for k in CARD["metadata"]} == CARD["metadata"]


def test_the_card_command_is_the_recorded_training_run() -> None:
    # `uavmulti train families/mixed --preset generalist --seed 0`, resolved as the CLI resolves
    # it: every setting that shapes learning is the recorded one (a preset or CLI default
    # changed since would no longer reproduce the bundled file)
    import argparse

    from uavmulti.cli.train_args import add_train_arguments, config_from_args

    assert CARD["command"] == "uavmulti train families/mixed --preset generalist --seed 0"
    words = CARD["command"].split()[2:]
    args = add_train_arguments(argparse.ArgumentParser()).parse_args(words)
    expected = asdict(config_from_args(args))
    meta = read_metadata(bundled_model_path())
    assert (meta["scenario"], meta["preset"], meta["seed"]) == ("families/mixed", "generalist", 0)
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


def test_the_card_documents_the_bundled_file() -> None:
    text = (ROOT / "docs" / "pretrained.md").read_text()
    assert CARD["sha256"][:16] in text
    assert CARD["command"] in text


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(CARD["scores"]))
def test_the_bundled_model_keeps_its_scores(name: str) -> None:
    want = CARD["scores"][name]
    policy = make_policy("generalist")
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
    assert res["summary"]["distinct_users_mean"] == pytest.approx(
        want["distinct_users_mean"], abs=USERS_TOLERANCE
    )
    assert res["policy"] == "generalist"


def test_the_policy_records_the_package_relative_model() -> None:
    policy = make_policy("generalist")
    assert policy.describe()["model"] == BUNDLED_MODEL
    assert policy.describe()["name"] == "generalist"


def test_a_model_file_is_refused_for_the_bundled_policy() -> None:
    with pytest.raises(ValueError, match="bundled model"):
        make_policy("generalist", model="runs/x/model.zip")


def test_it_is_refused_outside_its_family_in_one_line() -> None:
    policy = make_policy("generalist")
    env = parallel_env("paper/small_var_k4", n_uavs=5, obs="demand")  # the family flies 1-4
    env.reset(seed=0)
    with pytest.raises(ValueError) as err:
        policy.reset(env, seed=0)
    assert "families/mixed" in str(err.value) and "\n" not in str(err.value)
