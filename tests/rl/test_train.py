"""DQN training: smoke run with save/reload/evaluate, determinism, refusal of a wrong model, a team
sharing one network, the warning for UAVs that see alike, and the caller's process left alone."""

from __future__ import annotations

import csv
import random
import signal
import zipfile
from pathlib import Path

import numpy as np
import pytest
import torch

from uavmulti.analysis.evaluation import evaluate
from uavmulti.cli.train_args import train_and_report
from uavmulti.policies import make_policy
from uavmulti.rl.artifacts import METADATA_NAME, read_model_metadata
from uavmulti.rl.config import preset, training_only
from uavmulti.rl.train import identical_observation_warning, train


def tiny(out: Path, **changes):
    """A run of a few hundred transitions: 20-slot episodes, learning from transition 40."""
    kw = dict(overrides={"slots": 20}, episodes=8, n_envs=1, learning_starts=40)
    kw.update(target_update_interval=40, eval_every=60, probe_episodes=2, eval_episodes=2)
    return training_only(**{**kw, "checkpoint_every": 4, "out": str(out), **changes})


def _rows(path: Path) -> list[dict[str, str]]:
    with open(path, encoding="utf-8") as fh:
        return list(csv.DictReader(fh))


def _q_values(model_path: Path, obs: np.ndarray) -> torch.Tensor:
    from stable_baselines3 import DQN

    model = DQN.load(model_path, device="cpu")
    with torch.no_grad():
        return model.q_net(torch.as_tensor(obs))


@pytest.mark.slow
def test_smoke_training_saves_reloads_and_evaluates(tmp_path: Path) -> None:
    out = train_and_report(tiny(tmp_path / "run"))
    run = out.run
    assert out.status == "finished"
    for name in (
        "model.zip",
        "learning_curve.csv",
        "learning_curve.png",
        "report.md",
        "results_dqn.json",
        "results_greedy.json",
        "results_random.json",
        "checkpoints/state.json",
        "train_info.json",
    ):
        assert (run / name).is_file(), name
    curve = _rows(run / "learning_curve.csv")
    assert [int(r["episode"]) for r in curve] == list(range(1, 9))
    assert all(0 <= int(r["distinct_users"]) <= 100 for r in curve)
    meta = read_model_metadata(run / "model.zip")
    assert meta["obs_mode"] == "paper" and meta["obs_shape"] == [10, 5] and meta["n_actions"] == 9
    assert meta["scenario"] == "paper/large_var_k4" and meta["net"] == "mlp" and meta["slots"] == 20
    assert meta["obs_shape_depends_on_n_uavs"] is False
    kw = {"episodes": 3, "seed": 5, "overrides": {"slots": 20}}
    res = evaluate(
        "paper/large_var_k4", "dqn", policy_kwargs={"model": str(run / "model.zip")}, **kw
    )
    assert res["policy"] == "dqn" and len(res["per_episode"]["distinct_users"]) == 3
    again = evaluate(
        "paper/large_var_k4", "dqn", policy_kwargs={"model": str(run / "model.zip")}, **kw
    )
    assert again["per_episode"] == res["per_episode"]
    report = (run / "report.md").read_text()
    assert "| dqn |" in report and "| greedy |" in report and "| lookahead |" in report
    assert "Paper:" not in report  # the paper's claims only for its preset
    assert "**The DQN is blind (observation `paper`" in report and "reward `eq1`" in report
    # the same model serves a team: one batched forward over the UAVs
    team = evaluate(
        "paper/large_var_k4",
        "dqn",
        episodes=1,
        seed=0,
        n_uavs=3,
        overrides={"slots": 20},
        policy_kwargs={"model": str(run / "model.zip")},
    )
    assert team["n_uavs"] == 3


@pytest.mark.slow
def test_train_itself_writes_no_report(tmp_path: Path) -> None:
    """The report is the caller's: train() returns the run folder without evaluating."""
    run = train(tiny(tmp_path / "run", episodes=2, eval_every=0, checkpoint_every=0))
    assert (run / "model.zip").is_file() and (run / "learning_curve.csv").is_file()
    assert not (run / "report.md").exists() and not (run / "results_dqn.json").exists()
    assert not (run / "learning_curve.png").exists()


@pytest.mark.slow
def test_same_seed_same_model_outputs(tmp_path: Path) -> None:
    obs = np.random.default_rng(0).random((16, 10, 5), dtype=np.float32)
    q = []
    for name, seed in (("a", 4), ("b", 4), ("c", 5)):
        run = train(tiny(tmp_path / name, seed=seed, eval_episodes=0, checkpoint_every=0, n_envs=2))
        q.append(_q_values(run / "model.zip", obs))
    assert torch.equal(q[0], q[1])  # bit-identical
    assert not torch.equal(q[0], q[2])


@pytest.mark.slow
def test_a_model_for_another_observation_shape_is_refused(tmp_path: Path) -> None:
    run = train(
        tiny(tmp_path / "run", episodes=4, eval_episodes=0, eval_every=0, checkpoint_every=0)
    )
    model = run / "model.zip"
    with pytest.raises(ValueError, match=r"model .*model\.zip.*shape \(10, 5\).*\(5, 5\)") as err:
        evaluate(
            "paper/large_var_k4",
            "dqn",
            episodes=1,
            overrides={"history": 5},
            policy_kwargs={"model": str(model)},
        )
    assert "\n" not in str(err.value)
    # the same observation shape but another scenario: refused unless asked for
    with pytest.raises(
        ValueError, match=r"made for scenario 'paper/large_var_k4'.*paper/mobile_k4"
    ):
        evaluate("paper/mobile_k4", "dqn", episodes=1, policy_kwargs={"model": str(model)})
    moved = evaluate(
        "paper/mobile_k4",
        "dqn",
        episodes=1,
        policy_kwargs={"model": str(model), "allow_other_scenario": True},
    )
    assert (
        moved["scenario"] == "paper/mobile_k4" and len(moved["per_episode"]["distinct_users"]) == 1
    )
    # a zip that is not a uavmulti model
    bare = tmp_path / "bare.zip"
    with zipfile.ZipFile(model) as src, zipfile.ZipFile(bare, "w") as dst:
        for item in src.namelist():
            if item != METADATA_NAME:
                dst.writestr(item, src.read(item))
    with pytest.raises(ValueError, match="not a uavmulti model"):
        make_policy("dqn", model=str(bare))
    with pytest.raises(ValueError, match="needs a model"):
        make_policy("dqn")


@pytest.mark.slow
def test_a_team_shares_one_network_and_is_warned_once(tmp_path: Path, capsys) -> None:
    cfg = tiny(
        tmp_path / "team", n_uavs=2, episodes=4, n_envs=2, eval_episodes=0, checkpoint_every=0
    )
    run = train(cfg)
    meta = read_model_metadata(run / "model.zip")
    assert (
        meta["n_uavs"] == 2 and meta["timesteps"] == 4 * 20 * 2
    )  # transitions over UAVs and copies
    assert len(_rows(run / "learning_curve.csv")) == 4  # one row per team episode
    # both UAVs start at the centre and the paper observation has no UAV index: one warning line
    err = [ln for ln in capsys.readouterr().err.splitlines() if "identical observations" in ln]
    assert len(err) == 1 and "uav_0, uav_1" in err[0] and "'paper'" in err[0]


def test_identical_observation_warning_only_when_uavs_see_alike() -> None:
    alike = preset("default", scenario="paper/large_var_k4", n_uavs=3, obs="paper")
    msg = identical_observation_warning(alike)
    assert msg is not None and "\n" not in msg and "uav_0, uav_1, uav_2" in msg
    assert identical_observation_warning(preset("default", n_uavs=3, obs="team")) is None
    assert identical_observation_warning(preset("default", n_uavs=1, obs="paper")) is None
    spread = preset("default", n_uavs=3, obs="paper", overrides={"start": "random"})
    assert identical_observation_warning(spread) is None


@pytest.mark.slow
def test_training_leaves_the_process_state_alone(tmp_path: Path) -> None:
    torch.set_num_threads(2)
    np.random.seed(123)  # noqa: NPY002 - the global generator is what is checked
    random.seed(7)
    torch.manual_seed(11)
    handler = signal.getsignal(signal.SIGINT)
    before = (np.random.get_state()[1].copy(), random.getstate(), torch.get_rng_state().clone())  # noqa: NPY002
    train(tiny(tmp_path / "run", episodes=2, eval_every=0, checkpoint_every=0, threads=1))
    assert torch.get_num_threads() == 2
    assert np.array_equal(np.random.get_state()[1], before[0])  # noqa: NPY002
    assert random.getstate() == before[1]
    assert torch.equal(torch.get_rng_state(), before[2])
    assert signal.getsignal(signal.SIGINT) is handler


@pytest.mark.slow
def test_a_run_that_fails_before_training_leaves_no_folder(tmp_path: Path, monkeypatch) -> None:
    import uavmulti.rl.train as train_mod

    out = tmp_path / "run"
    with pytest.raises(ValueError, match=r"^seed: expected a number >= 0, got -1"):
        train(tiny(out, seed=-1))
    assert not out.exists()

    def broken(*args, **kwargs):
        raise ValueError("the model cannot be built")

    monkeypatch.setattr(train_mod, "build_model", broken)
    with pytest.raises(ValueError, match="cannot be built"):
        train(tiny(out))
    assert not out.exists()  # the folder is made once everything is checked and built
