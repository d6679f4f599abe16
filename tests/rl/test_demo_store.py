"""The demonstrations kept in a run folder: written once, read back bit for bit, refused in one
line when damaged, foreign or of other settings (never unpickled); a resumed run reads them
instead of planning again and ends as an uninterrupted run."""

from __future__ import annotations

import io
import json
import re
import shutil
import zipfile
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import torch

from uavmulti.rl import callbacks, demonstrations
from uavmulti.rl import train as rl_train
from uavmulti.rl.config import preset, training_only
from uavmulti.rl.demo_store import (
    DEMOS_NAME,
    DemonstrationFileError,
    load_demonstrations,
    save_demonstrations,
)
from uavmulti.rl.demonstrations import collect_demonstrations
from uavmulti.rl.train import train, train_run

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


TINY = dict(
    scenario="families/mixed",
    overrides={"obs": "demand"},
    all_teams=True,
    n_envs=4,
    timesteps=600,
    learning_starts=30,
    target_update_interval=20,
    exploration_fraction=0.8,
    eval_every=30,
    probe_episodes=2,
    eval_episodes=0,
    checkpoint_every=4,
    n_steps=2,
    batch_size=16,
    demo_episodes=2,
    pretrain_steps=30,
    dagger_rounds=1,
    demo_batch=8,
)


def _weights(run: Path) -> dict[str, torch.Tensor]:
    with zipfile.ZipFile(run / "model.zip") as zf:
        return torch.load(io.BytesIO(zf.read("policy.pth")), weights_only=True)


def _assert_same_run(a: Path, b: Path) -> None:
    wa, wb = _weights(a), _weights(b)
    assert wa.keys() == wb.keys() and all(torch.equal(wa[k], wb[k]) for k in wa)
    assert (a / "learning_curve.csv").read_text() == (b / "learning_curve.csv").read_text()
    ia, ib = (json.loads((r / "train_info.json").read_text()) for r in (a, b))
    for key in ("probes", "best_probe", "final_probe", "timesteps", "episodes_done"):
        assert ia[key] == ib[key], key
    assert ia["demonstrations"]["transitions"] == ib["demonstrations"]["transitions"]


@pytest.mark.slow
def test_a_resumed_run_reads_its_demonstrations_and_ends_as_an_uninterrupted_one(
    tmp_path: Path, monkeypatch, capsys
) -> None:
    whole = train(training_only(**{**TINY, "out": str(tmp_path / "whole")}))
    assert (whole / DEMOS_NAME).is_file()
    real_probe = callbacks.RunCallback.probe
    calls = {"n": 0}

    def stop_at_the_fourth_probe(cb: callbacks.RunCallback) -> None:
        # what Ctrl-C does (a stop at the next clean point, with a checkpoint), without a signal
        calls["n"] += 1
        if calls["n"] == 4:
            cb.request_stop()
        real_probe(cb)

    monkeypatch.setattr(callbacks.RunCallback, "probe", stop_at_the_fourth_probe)
    cfg = training_only(**{**TINY, "out": str(tmp_path / "run")})
    assert train_run(cfg).status == "interrupted"
    monkeypatch.setattr(callbacks.RunCallback, "probe", real_probe)
    shutil.copytree(tmp_path / "run", tmp_path / "damaged")

    # the planner is never asked again, and no scratch model replays the DAgger round
    def no_planner(*args, **kwargs):
        raise AssertionError("the planner was called on resume")

    with monkeypatch.context() as m:
        m.setattr(demonstrations, "_expert", no_planner)
        m.setattr(rl_train, "_scratch", no_planner)
        capsys.readouterr()
        assert train_run(replace(cfg, resume=True)).status == "finished"
    assert "resume: demonstrations read from" in capsys.readouterr().err
    _assert_same_run(whole, tmp_path / "run")

    # a damaged file: said in one line, collected again (the round replayed), the same end
    stored = tmp_path / "damaged" / DEMOS_NAME
    stored.write_bytes(stored.read_bytes()[:-100])
    out = train_run(replace(cfg, out=str(tmp_path / "damaged"), resume=True))
    assert out.status == "finished"
    err = capsys.readouterr().err
    assert f"resume: {stored}: unreadable" in err and "collecting the demonstrations again" in err
    _assert_same_run(whole, tmp_path / "damaged")
    # and it kept the rebuilt ones for the next time
    assert load_demonstrations(tmp_path / "damaged", replace(cfg, resume=True)) is not None
