"""The demonstrations kept in a run folder: written once, read back bit for bit, refused in one
line when damaged, foreign or of other settings (never unpickled). (A resumed run that reads
them: tests/rl/test_checkpoints.py.)"""

from __future__ import annotations

import re
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from uavmulti.rl.config import preset
from uavmulti.rl.demo_store import (
    DEMOS_NAME,
    DemonstrationFileError,
    load_demonstrations,
    save_demonstrations,
)
from uavmulti.rl.demonstrations import collect_demonstrations

SMALL = {"slots": 12, "obs": "demand"}
NAMES = ("obs", "actions", "expert", "returns", "next_index", "discounts")
CFG = preset("generalist", scenario="multi/k4_two_uavs", overrides=SMALL)


@pytest.fixture(scope="module")
def demos():
    return collect_demonstrations(
        "multi/k4_two_uavs", [1, 2], 2, seed=5, noise=0.5, overrides=SMALL, gamma=0.9, n_steps=2
    )


def test_the_file_gives_back_the_same_arrays_bit_for_bit(tmp_path: Path, demos) -> None:
    info = {"planner": "lookahead h=2", "episodes": 4, "pretrain_loss": [[1.5, 0.25]]}
    path = save_demonstrations(tmp_path, demos, info, CFG)
    assert path == tmp_path / DEMOS_NAME and sorted(p.name for p in tmp_path.iterdir()) == [
        DEMOS_NAME
    ]  # written atomically: no temporary left
    got, got_info = load_demonstrations(tmp_path, CFG)
    for name in NAMES:
        a, b = getattr(demos, name), getattr(got, name)
        assert a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes(), name
    assert (got.episodes, got.users) == (demos.episodes, demos.users) and got_info == info
    # compressed: the demand observations' zeros take little room
    assert path.stat().st_size < demos.obs.nbytes / 4


def test_no_file_is_none_and_nan_users_survive(tmp_path: Path, demos) -> None:
    assert load_demonstrations(tmp_path, CFG) is None
    dagger = replace(demos, users=float("nan"))
    save_demonstrations(tmp_path, dagger, None, CFG)
    got, info = load_demonstrations(tmp_path, CFG)
    assert np.isnan(got.users) and info is None


def test_a_file_of_other_settings_is_refused(tmp_path: Path, demos) -> None:
    save_demonstrations(tmp_path, demos, None, CFG)
    with pytest.raises(DemonstrationFileError, match=r"written by a run of other settings$"):
        load_demonstrations(tmp_path, replace(CFG, demo_noise=0.3))
    # what a resume may change (progress, the evaluation's episodes, ...) does not matter
    assert load_demonstrations(tmp_path, replace(CFG, progress=False, eval_episodes=3))


def _rewrite(path: Path, **arrays) -> None:
    """The archive with ``arrays`` in place of its own (the header kept)."""
    with np.load(path, allow_pickle=False) as data:
        kept = {k: data[k] for k in data.files}
    np.savez_compressed(path, **{**kept, **arrays})


@pytest.mark.parametrize(
    ("how", "message"),
    [
        ("truncated", r"unreadable"),
        ("not_npz", r"unreadable"),
        ("foreign", r"not a demonstrations file \(no header\)"),
        ("bad_header", r"header: not JSON"),
        ("other_format", r"not a demonstrations file of format"),
        ("tampered", r"obs: its sha256 is not the header's \(damaged\)"),
        ("dtype", r"actions: expected dtype int64, got int32"),
        ("missing", r"discounts: missing"),
        ("pickle", r"unreadable \(.*allow_pickle"),
    ],
)
def test_a_damaged_or_foreign_file_is_refused_in_one_line(
    tmp_path: Path, demos, how: str, message: str
) -> None:
    path = save_demonstrations(tmp_path, demos, None, CFG)
    if how == "truncated":
        path.write_bytes(path.read_bytes()[:200])
    elif how == "not_npz":
        path.write_text("hello")
    elif how == "foreign":
        np.savez(path, obs=np.zeros((2, 3), np.float32))
    elif how == "bad_header":
        _rewrite(path, header=np.frombuffer(b"{nope", dtype=np.uint8))
    elif how == "other_format":
        _rewrite(path, header=np.frombuffer(b'{"format": "x"}', dtype=np.uint8))
    elif how == "tampered":
        obs = demos.obs.copy()
        obs[3, 0] += 0.1
        _rewrite(path, obs=obs)
    elif how == "dtype":
        _rewrite(path, actions=demos.actions.astype(np.int32))
    elif how == "missing":
        with np.load(path, allow_pickle=False) as data:
            kept = {k: data[k] for k in data.files if k != "discounts"}
        np.savez_compressed(path, **kept)
    elif how == "pickle":  # an object array would need unpickling: never done
        _rewrite(path, obs=np.array([{"a": 1}, None], dtype=object))
    with pytest.raises(DemonstrationFileError) as err:
        load_demonstrations(tmp_path, CFG)
    text = str(err.value)
    assert "\n" not in text and text.startswith(str(path)) and re.search(message, text)
