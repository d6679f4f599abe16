"""The learner and PPO's settings: the names that train, the ones refused in one line, the
range of every PPO field, and the run folder named after the learner."""

from __future__ import annotations

import re
from dataclasses import fields, replace
from pathlib import Path

import pytest

from uavmulti.cli.app import main
from uavmulti.rl.config import TrainConfig, preset, run_dir_for, validate_config
from uavmulti.rl.learners import (
    ALGOS,
    DQN_ONLY,
    MARL_ALGOS,
    MARL_Q_FIELDS,
    PLANNED,
    LearnerSettings,
    check_algo,
    unused_fields,
)


@pytest.fixture
def no_benchmarl(monkeypatch: pytest.MonkeyPatch) -> None:
    """BenchMARL hidden, installed or not (an import of it raises ImportError)."""
    monkeypatch.setitem(__import__("sys").modules, "benchmarl", None)


def test_the_learners_that_train_and_the_reserved_names(no_benchmarl: None) -> None:
    assert ALGOS == ("dqn", "ppo", "maskable_ppo", "mappo", "ippo", "qmix", "vdn", "iql")
    assert MARL_ALGOS == ("mappo", "ippo", "qmix", "vdn", "iql")
    assert PLANNED == {}
    for name in ("dqn", "ppo"):
        assert check_algo(name) == name
    for name in MARL_ALGOS:  # without BenchMARL: one line saying how to install it
        with pytest.raises(ValueError) as err:
            check_algo(name, "--algo")
        assert str(err.value) == f'--algo {name} needs BenchMARL: pip install "uavmulti[marl]"'
    with pytest.raises(ValueError, match="unknown learner 'a2c'"):
        check_algo("a2c")


def test_the_default_is_the_dqn_and_its_folder_name_is_unchanged() -> None:
    cfg = preset("default")
    assert cfg.algo == "dqn"
    assert run_dir_for(cfg) == Path("runs/paper_large_var_k4__dqn-mlp__0")
    assert run_dir_for(replace(cfg, algo="ppo")) == Path("runs/paper_large_var_k4__ppo-mlp__0")


def test_ppo_fields_have_their_defaults_once() -> None:
    cfg, base = TrainConfig(), LearnerSettings()
    for name in ("ppo_n_steps", "ppo_batch_size", "ppo_epochs", "ppo_lr", "gae_lambda"):
        assert getattr(cfg, name) == getattr(base, name)
    assert TrainConfig("paper/mobile_k4").scenario == "paper/mobile_k4"  # positional still works


@pytest.mark.parametrize(
    ("field", "value", "match"),
    [
        ("algo", "a2c", "algo: unknown learner 'a2c'"),
        ("ppo_n_steps", 0, "ppo_n_steps: expected a positive number or None"),
        ("ppo_batch_size", 1, "ppo_batch_size: expected at least 2"),
        ("ppo_batch_size", 2.5, "ppo_batch_size: expected a positive number"),
        ("ppo_epochs", 0, "ppo_epochs: expected a positive number"),
        ("ppo_lr", 0.0, "ppo_lr: expected a finite number > 0"),
        ("ppo_lr", float("inf"), "ppo_lr: expected a finite number > 0"),
        ("gae_lambda", 1.5, "gae_lambda: expected a number in [0, 1]"),
        ("gae_lambda", float("nan"), "gae_lambda: expected a number in [0, 1]"),
        ("clip_range", 0, "clip_range: expected a finite number > 0"),
        ("ent_coef", -0.1, "ent_coef: expected a finite number >= 0"),
        ("vf_coef", True, "vf_coef: expected a finite number > 0"),
        ("ppo_max_grad_norm", -1.0, "ppo_max_grad_norm: expected a finite number > 0"),
    ],
)
def test_bad_ppo_settings_are_refused_naming_the_field(field: str, value, match: str) -> None:
    with pytest.raises(ValueError, match=re.escape(match)):
        validate_config(replace(TrainConfig(algo="ppo"), **{field: value}))


def test_limits_are_accepted() -> None:
    validate_config(TrainConfig(algo="ppo", gae_lambda=0.0, ent_coef=0.0, ppo_batch_size=2))
    validate_config(TrainConfig(algo="ppo", gae_lambda=1.0))


def test_demonstrations_are_for_the_dqn() -> None:
    with pytest.raises(ValueError, match="demo_episodes: learning from demonstrations is for"):
        preset("generalist", algo="ppo")
    assert preset("generalist").demo_episodes > 0  # the DQN keeps them


@pytest.mark.parametrize(
    ("algo", "match"),
    [
        ("mappo", 'uavmulti: error: --algo mappo needs BenchMARL: pip install "uavmulti[marl]"'),
        ("iql", 'uavmulti: error: --algo iql needs BenchMARL: pip install "uavmulti[marl]"'),
        (
            "maskable_ppo",
            'uavmulti: error: --algo maskable_ppo needs sb3-contrib: pip install "uavmulti[maskable]"',
        ),
        ("nope", "uavmulti: error: --algo: unknown learner 'nope'"),
    ],
)
def test_algo_errors_are_one_line_exit_2(
    algo: str, match: str, tmp_path: Path, capsys, no_benchmarl: None, monkeypatch
) -> None:
    monkeypatch.setitem(__import__("sys").modules, "sb3_contrib", None)  # hidden, installed or not
    argv = ["train", "paper/large_var_k4", "--algo", algo, "--timesteps", "10"]
    assert main([*argv, "--out", str(tmp_path / "run")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith(match), err
    assert not (tmp_path / "run").exists()


def test_ppo_flags_reach_the_configuration() -> None:
    from uavmulti.cli.dataclass_cli import parse_dataclass
    from uavmulti.cli.train_args import TrainArgs, config_from_args

    argv = "--algo ppo --ppo-n-steps 50 --ppo-epochs 3 --ppo-lr 1e-4 --ent-coef 0".split()
    cfg = config_from_args(parse_dataclass(TrainArgs, argv))
    got = (cfg.algo, cfg.ppo_n_steps, cfg.ppo_epochs, cfg.ppo_lr, cfg.ent_coef)
    assert got == ("ppo", 50, 3, 1e-4, 0.0)


def test_each_learner_leaves_out_the_others_fields() -> None:
    assert set(DQN_ONLY) <= {f.name for f in fields(TrainConfig)}
    assert set(unused_fields("dqn")) == {f.name for f in fields(LearnerSettings)} - {"algo"}
    assert set(unused_fields("ppo")) == set(DQN_ONLY)
    shared = {"gamma", "net", "net_arch", "n_envs", "seed", "eval_every", "keep_best", "reward"}
    assert not shared & (set(unused_fields("dqn")) | set(unused_fields("ppo")))
    assert unused_fields("mappo") == unused_fields("ippo") == unused_fields("ppo")
    q = set(unused_fields("qmix"))
    assert q == set(unused_fields("vdn")) == set(unused_fields("iql"))
    assert q == set(unused_fields("dqn")) | (set(DQN_ONLY) - set(MARL_Q_FIELDS))
    assert {"lr", "buffer_size", "exploration_final_eps"} <= set(MARL_Q_FIELDS) - q
