"""Training configuration: presets, validation, run-folder names, the several-UAV defaults."""

from __future__ import annotations

from pathlib import Path

import pytest

from uavmulti.rl.config import (
    MULTI_UAV_DEFAULTS,
    multi_uav_defaults,
    preset,
    replace_config,
    run_dir_for,
)


def test_presets() -> None:
    paper = preset("paper")
    assert (paper.net, paper.lr, paper.lr_final, paper.gamma, paper.episodes) == (
        "cnn",
        1e-4,
        None,
        0.9,
        500,
    )
    assert preset("default", net="rnn", episodes=None).episodes == preset().episodes
    with pytest.raises(ValueError, match="preset: unknown preset 'nope'"):
        preset("nope")
    with pytest.raises(ValueError, match="unknown field 'learning_rate'"):
        preset("default", learning_rate=1.0)
    with pytest.raises(ValueError, match="episodes: expected a positive number"):
        preset("default", episodes=0)
    with pytest.raises(ValueError, match="gamma"):
        replace_config(preset(), gamma=0.0)
    with pytest.raises(
        ValueError, match="^team_decode: expected one of argmax, distinct, got 'joint'$"
    ):
        preset("generalist", team_decode="joint")
    assert preset("generalist", team_decode="distinct").team_decode == "distinct"
    with pytest.raises(ValueError, match="^keep_best_by: expected one of users, share, got 'x'$"):
        preset("generalist", keep_best_by="x")


def test_run_folder_names_the_seed() -> None:
    cfg = preset("default", scenario="paper/mobile_k4", net="rnn", seed=3)
    assert run_dir_for(cfg) == Path("runs/paper_mobile_k4__dqn-rnn__3")
    assert run_dir_for(preset("default", out="x/y")) == Path("x/y")


def test_multi_uav_defaults() -> None:
    assert multi_uav_defaults("default") == MULTI_UAV_DEFAULTS
    assert multi_uav_defaults("default") is not MULTI_UAV_DEFAULTS  # a copy
    assert multi_uav_defaults("paper") == {}
    cfg = preset("default", **multi_uav_defaults())
    assert (cfg.batch_size, cfg.n_steps) == (128, 3)


@pytest.mark.parametrize("name", ["seed", "eval_seed", "probe_seed"])
def test_seeds_are_non_negative(name: str) -> None:
    assert getattr(preset(**{name: 0}), name) == 0
    with pytest.raises(ValueError, match=rf"^{name}: expected a number >= 0, got -1$"):
        preset(**{name: -1})


def test_the_bundled_table_is_for_a_full_generalist_run_only() -> None:
    from uavmulti.rl.config import bundled_table_default

    full = preset("generalist")
    assert bundled_table_default(full)
    assert bundled_table_default(preset("generalist", timesteps=2 * full.timesteps))
    # a tiny try: fewer transitions, demonstrations or pre-training steps than the preset's
    assert not bundled_table_default(preset("generalist", demo_episodes=2, timesteps=2000))
    assert not bundled_table_default(preset("generalist", timesteps=full.timesteps - 1))
    assert not bundled_table_default(preset("generalist", demo_episodes=full.demo_episodes - 1))
    assert not bundled_table_default(preset("generalist", pretrain_steps=10))
    assert not bundled_table_default(preset("generalist", episodes=10_000))  # no timesteps
    for other in ("default", "paper"):
        assert not bundled_table_default(preset(other))


def test_the_generalist_guide_quotes_the_preset() -> None:
    """docs/generalist.md states the preset's numbers; each one read from the preset."""
    import re

    text = (Path(__file__).resolve().parents[2] / "docs" / "generalist.md").read_text("utf-8")
    text = " ".join(text.split())  # a phrase may break across lines
    g = preset("generalist")
    quoted = dict(re.findall(r"`(\w+)` \(([\d.,]+)\)", text))
    assert set(quoted) >= {"demo_episodes", "demo_horizon", "demo_noise", "pretrain_steps"}
    for name, value in quoted.items():
        assert float(value.replace(",", "")) == getattr(g, name), name
    assert g.timesteps is not None
    phrases = [
        f"gradient steps of batch {g.batch_size} on",
        f"flies {g.demo_episodes} more episodes",
        f"{g.pretrain_steps:,} more pre-training steps",
        f"{g.timesteps // 1000}k transitions on {g.n_envs} env copies",
        f"ε from {g.exploration_initial_eps:g} to {g.exploration_final_eps:g}",
        f"minibatch of {g.demo_batch} demonstrations (`demo_batch`",
        f"Probes every {g.eval_every:,} transitions ({g.probe_episodes} family episodes",
    ]
    for phrase in phrases:
        assert phrase in text, phrase


def test_train_arguments_default_to_the_configuration() -> None:
    """An argument no preset sets defaults to TrainConfig's value (one source)."""
    from dataclasses import MISSING, fields

    from uavmulti.cli.train_args import TrainArgs
    from uavmulti.rl.config import TrainConfig

    base = {f.name: f.default for f in fields(TrainConfig)}
    for f in fields(TrainArgs):
        if f.name in base and f.default is not MISSING and f.default is not None:
            assert f.default == base[f.name], f.name
