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
