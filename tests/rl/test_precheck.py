"""The training configuration's checks before any work: finite real values, the replay
buffer's memory, one place for ``uavmulti train`` and the sweep."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from uavmulti.rl.config import preset
from uavmulti.rl.precheck import check_config, replay_memory_bytes


@pytest.mark.parametrize("field", ["lr", "lr_final", "gamma", "max_grad_norm", "demo_weight"])
@pytest.mark.parametrize("value", [math.inf, -math.inf, math.nan])
def test_real_values_must_be_finite(field: str, value: float) -> None:
    with pytest.raises(ValueError, match=rf"^{field}: expected a finite number, got"):
        preset("default", **{field: value})


def test_max_grad_norm_must_be_positive() -> None:
    with pytest.raises(ValueError, match="max_grad_norm: expected a positive number"):
        preset("default", max_grad_norm=0.0)


def test_replay_memory_is_what_the_buffer_stores() -> None:
    # paper/large_var_k4: 10 × 5 float32 = 200 bytes; obs and next obs, int64 action, 3 float32
    cfg = preset("default", buffer_size=1000)
    assert replay_memory_bytes(cfg, 200) == 1000 * (400 + 8 + 12)


def test_a_buffer_larger_than_the_machine_is_refused() -> None:
    with pytest.raises(ValueError, match=r"^buffer_size: 100000000000 transitions of \(10, 5\)"):
        check_config(preset("default", buffer_size=10**11))
    assert check_config(preset("default")).buffer_size == 50_000


def test_a_family_needs_a_team_size() -> None:
    with pytest.raises(ValueError, match=r"^n_uavs: the family 'families/mixed' draws"):
        check_config(preset("default", scenario="families/mixed"))
    check_config(preset("default", scenario="families/mixed", n_uavs=2))


@pytest.mark.slow
def test_training_is_refused_before_its_run_folder_exists(tmp_path: Path) -> None:
    from uavmulti.rl.train import train_run

    out = tmp_path / "run"
    with pytest.raises(ValueError, match="^buffer_size: "):
        train_run(preset("default", buffer_size=10**11, out=str(out), progress=False))
    assert not out.exists()


def test_training_with_action_masks_is_refused_in_one_line() -> None:
    """Dict observations are no input for the DQN's network: refused before any work."""
    with pytest.raises(ValueError, match=r"^observation.action_mask: the DQN trains on plain"):
        check_config(preset("default", overrides={"action_mask": True}))
