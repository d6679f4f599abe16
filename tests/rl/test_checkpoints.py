"""Checkpoints and resume: a run killed (SIGKILL) or stopped (Ctrl-C) after a checkpoint and
resumed ends exactly as an uninterrupted run; a finished run is left alone; a resume folder
whose files do not match its state.json, or other settings, are refused in one line."""

from __future__ import annotations

import io
import json
import os
import shutil
import signal
import subprocess
import sys
import zipfile
from dataclasses import asdict, replace
from pathlib import Path

import pytest
import torch

from uavmulti.analysis.evaluation import evaluate
from uavmulti.cli.app import main
from uavmulti.envs.coverage import CoverageParallelEnv
from uavmulti.rl import callbacks, vec_env
from uavmulti.rl import train as rl_train
from uavmulti.rl.config import TrainConfig, training_only
from uavmulti.rl.train import run_training, train

ROOT = Path(__file__).resolve().parents[2]

#: Several copies, a random start (the env generators draw it), learning and ε decay before
#: the checkpoint, probes with keep-best, n-step returns: everything a resume must restore.
TINY = dict(
    scenario="paper/large_var_k4",
    overrides={"slots": 20, "start": "random"},
    episodes=8,
    n_envs=2,
    learning_starts=30,
    target_update_interval=20,
    exploration_fraction=0.8,
    eval_every=30,
    probe_episodes=2,
    eval_episodes=0,
    checkpoint_every=4,
    n_steps=2,
    batch_size=16,
)


def tiny(out: Path, **changes) -> TrainConfig:
    return training_only(**{**TINY, "out": str(out), **changes})


def _member(model: Path, name: str) -> dict:
    with zipfile.ZipFile(model) as zf:
        return torch.load(io.BytesIO(zf.read(name)), weights_only=True)


def _assert_same_run(
    a: Path, b: Path, scenario: str = "paper/large_var_k4", overrides=None, n_uavs=None
) -> None:
    """Same weights, optimizer state, learning curve, probes and evaluation results."""
    for member in ("policy.pth", "policy.optimizer.pth"):
        x, y = _member(a / "model.zip", member), _member(b / "model.zip", member)
        flat_x, flat_y = _flatten(x), _flatten(y)
        assert flat_x.keys() == flat_y.keys()
        for k in flat_x:
            assert _equal(flat_x[k], flat_y[k]), (member, k)
    assert (a / "learning_curve.csv").read_text() == (b / "learning_curve.csv").read_text()
    ia, ib = (json.loads((r / "train_info.json").read_text()) for r in (a, b))
    for key in ("probes", "best_probe", "final_probe", "timesteps", "episodes_done"):
        assert ia[key] == ib[key], key
    sa, sb = (json.loads((r / "checkpoints" / "state.json").read_text()) for r in (a, b))
    assert sa["rng"] == sb["rng"] and sa["num_timesteps"] == sb["num_timesteps"]
    assert sa["files"]["curve"]["sha256"] == sb["files"]["curve"]["sha256"]
    res = [
        evaluate(
            scenario,
            "dqn",
            episodes=3,
            n_uavs=n_uavs,
            overrides=TINY["overrides"] if overrides is None else overrides,
            policy_kwargs={"model": str(r / "model.zip")},
        )
        for r in (a, b)
    ]
    assert res[0]["per_episode"] == res[1]["per_episode"]


def _flatten(d, prefix=""):
    out = {}
    for k, v in d.items():
        if isinstance(v, dict):
            out.update(_flatten(v, f"{prefix}{k}."))
        elif isinstance(v, list):
            out.update(_flatten(dict(enumerate(v)), f"{prefix}{k}."))
        else:
            out[f"{prefix}{k}"] = v
    return out


def _equal(x, y) -> bool:
    if isinstance(x, torch.Tensor):
        return isinstance(y, torch.Tensor) and torch.equal(x, y)
    return x == y


KILLER = """
import json, os, signal, sys
from uavmulti.rl import callbacks, checkpoints
from uavmulti.rl.config import preset
from uavmulti.rl.train import train

saved = {"n": 0}
real_save, real_probe = checkpoints.save_checkpoint, callbacks.probe_policy

def save(*a, **k):
    out = real_save(*a, **k)
    saved["n"] += 1
    return out

def probe(*a, **k):
    if saved["n"]:  # the first probe after a checkpoint: in the middle of an episode
        os.kill(os.getpid(), signal.SIGKILL)
    return real_probe(*a, **k)

checkpoints.save_checkpoint, callbacks.probe_policy = save, probe
train(preset("default", **json.loads(sys.argv[1])))
"""


@pytest.mark.slow
def test_sigkill_after_a_checkpoint_then_resume_is_exact(tmp_path: Path, capsys) -> None:
    # keep_best off: the final weights are the trained ones, not the best probe's
    whole = train(tiny(tmp_path / "whole", keep_best=False))
    killed = tmp_path / "killed"
    cfg = tiny(killed, keep_best=False)
    proc = subprocess.run(
        [sys.executable, "-c", KILLER, json.dumps(asdict(cfg))],
        capture_output=True,
        text=True,
        timeout=300,
        cwd=ROOT,
    )
    assert proc.returncode == -signal.SIGKILL, proc.stderr[-2000:]
    state = json.loads((killed / "checkpoints" / "state.json").read_text())
    assert state["episodes_done"] == 4 and state["num_timesteps"] == 80
    assert not (killed / "model.zip").exists()
    capsys.readouterr()
    out = run_training(replace(cfg, resume=True))
    assert out.status == "finished"
    assert "continuing" in capsys.readouterr().err
    _assert_same_run(whole, killed)
    # resuming the finished run: one line, nothing touched (this was an AttributeError)
    before = (killed / "model.zip").read_bytes()
    again = run_training(replace(cfg, resume=True))
    assert again.status == "already_finished"
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "already finished (8 episodes, 160 transitions)" in err
    assert (killed / "model.zip").read_bytes() == before


@pytest.mark.slow
def test_ctrl_c_stops_after_the_episode_with_a_checkpoint_and_resume_is_exact(
    tmp_path: Path, monkeypatch, capsys
) -> None:
    whole = train(tiny(tmp_path / "whole"))
    calls = {"n": 0}
    real_probe = callbacks.probe_policy

    def ctrl_c_probe(*args, **kwargs):
        calls["n"] += 1
        if calls["n"] == 2:  # at transition 60, in the middle of the second round of episodes
            os.kill(os.getpid(), signal.SIGINT)
        return real_probe(*args, **kwargs)

    monkeypatch.setattr(callbacks, "probe_policy", ctrl_c_probe)
    cfg = tiny(tmp_path / "run")
    out = run_training(cfg)
    monkeypatch.setattr(callbacks, "probe_policy", real_probe)
    assert out.status == "interrupted"
    assert "interrupted: checkpoint saved" in capsys.readouterr().out
    state = json.loads((out.run / "checkpoints" / "state.json").read_text())
    assert state["episodes_done"] == 4 and state["num_timesteps"] == 80  # the end of that round
    assert run_training(replace(cfg, resume=True)).status == "finished"
    _assert_same_run(whole, out.run)


def _uneven_copies(monkeypatch, slots: int = 13) -> None:
    """Training vector envs whose second copy has episodes of ``slots`` slots (the first keeps
    the scenario's 20): the copies no longer end their episodes together, as on a family."""
    real = rl_train.make_vec_env

    def make(*args, **kwargs):
        venv = real(*args, **kwargs)
        copy = vec_env.copies_of(venv)[1]
        copy.env = CoverageParallelEnv(copy.env.scenario, slots=slots)
        return venv

    monkeypatch.setattr(rl_train, "make_vec_env", make)


@pytest.mark.slow
def test_copies_of_different_lengths_resume_exactly_from_the_middle_of_an_episode(
    tmp_path: Path, monkeypatch, capsys
) -> None:
    _uneven_copies(monkeypatch)
    changes = dict(timesteps=170, checkpoint_every=3)
    whole = train(tiny(tmp_path / "whole", **changes))
    calls = {"n": 0}
    real_probe = callbacks.probe_policy

    def ctrl_c_probe(*args, **kwargs):
        calls["n"] += 1
        if calls["n"] == 2:  # at transition 60 (vector step 30)
            os.kill(os.getpid(), signal.SIGINT)
        return real_probe(*args, **kwargs)

    monkeypatch.setattr(callbacks, "probe_policy", ctrl_c_probe)
    cfg = tiny(tmp_path / "run", **changes)
    out = run_training(cfg)
    monkeypatch.setattr(callbacks, "probe_policy", real_probe)
    assert out.status == "interrupted"
    state = json.loads((out.run / "checkpoints" / "state.json").read_text())
    # the next episode end: the short copy's third (vector step 39), the long one in slot 19
    assert state["num_timesteps"] == 78 and state["episodes_done"] == 4
    copies = state["rng"]["env_copies"]
    assert len(copies[0]["actions"]) == 19 and "actions" not in copies[1]
    assert run_training(replace(cfg, resume=True)).status == "finished"
    _assert_same_run(whole, out.run)
    info = json.loads((whole / "train_info.json").read_text())
    assert info["timesteps"] == 170 and info["episodes_done"] == len(
        (whole / "learning_curve.csv").read_text().splitlines()[1:]
    )


def _ctrl_c_at_probe(monkeypatch, n: int) -> None:
    """SIGINT during the ``n``-th probe (in the middle of an episode)."""
    calls = {"n": 0}
    real_probe = callbacks.probe_policy

    def ctrl_c_probe(*args, **kwargs):
        calls["n"] += 1
        if calls["n"] == n:
            os.kill(os.getpid(), signal.SIGINT)
        return real_probe(*args, **kwargs)

    monkeypatch.setattr(callbacks, "probe_policy", ctrl_c_probe)


@pytest.mark.slow
def test_a_run_on_a_scenario_family_resumes_exactly(tmp_path: Path, monkeypatch) -> None:
    # T (20-67 slots) and the scenario are drawn per episode: the copies end apart, and a
    # checkpoint holds the family's generator, the users' and the actions of each episode so far
    changes = dict(scenario="families/mixed", n_uavs=1, overrides={}, timesteps=400)
    whole = train(tiny(tmp_path / "whole", **changes))
    real_probe = callbacks.probe_policy
    _ctrl_c_at_probe(monkeypatch, 3)
    cfg = tiny(tmp_path / "run", **changes)
    out = run_training(cfg)
    monkeypatch.setattr(callbacks, "probe_policy", real_probe)
    assert out.status == "interrupted"
    state = json.loads((out.run / "checkpoints" / "state.json").read_text())
    copies = state["rng"]["env_copies"]
    assert any(c.get("actions") for c in copies)  # one copy stopped in the middle of an episode
    assert all(
        set(c.get("rng", {"_family_rng": 0, "_rng": 0})) == {"_family_rng", "_rng"} for c in copies
    )
    assert run_training(replace(cfg, resume=True)).status == "finished"
    _assert_same_run(whole, out.run, "families/mixed", overrides={}, n_uavs=1)
    meta = json.loads((whole / "train_info.json").read_text())
    assert meta["timesteps"] == 400 and meta["family"]["name"] == "families/mixed"
    assert "scenario_config" not in meta


@pytest.mark.slow
def test_a_run_that_learns_from_demonstrations_on_every_team_size_resumes_exactly(
    tmp_path: Path, monkeypatch
) -> None:
    # copies of 1-4 UAVs, pre-training, a DAgger round, then a demonstration minibatch in every
    # gradient step: the resumed run rebuilds the same demonstrations (replaying the round on a
    # scratch model) and keeps its checkpoint's weights
    changes = dict(
        scenario="families/mixed",
        overrides={"obs": "demand"},
        all_teams=True,
        n_envs=4,
        timesteps=600,
        demo_episodes=2,
        pretrain_steps=30,
        demo_batch=8,
    )
    whole = train(tiny(tmp_path / "whole", **changes))
    info = json.loads((whole / "train_info.json").read_text())
    assert (
        info["demonstrations"]["episodes"] == 8 and info["demonstrations"]["pretrain_steps"] == 30
    )
    assert info["probes"][0]["timesteps"] == 0  # the pre-trained weights are probed first
    real_probe = callbacks.probe_policy
    _ctrl_c_at_probe(monkeypatch, 4)
    cfg = tiny(tmp_path / "run", **changes)
    out = run_training(cfg)
    monkeypatch.setattr(callbacks, "probe_policy", real_probe)
    assert out.status == "interrupted"
    state = json.loads((out.run / "checkpoints" / "state.json").read_text())
    assert len(state["rng"]["env_copies"]) == 4
    resumed = run_training(replace(cfg, resume=True))
    assert resumed.status == "finished"
    again = json.loads((out.run / "train_info.json").read_text())
    # the resumed run rebuilt the same demonstrations (the DAgger round on a scratch model)
    assert again["demonstrations"]["transitions"] == info["demonstrations"]["transitions"]
    _assert_same_run(whole, out.run, "families/mixed", overrides={"obs": "demand"}, n_uavs=2)


@pytest.mark.slow
def test_resume_rebuilds_a_model_lost_after_the_last_checkpoint(tmp_path: Path) -> None:
    """Killed between the final checkpoint and model.zip: resume finishes from the checkpoint."""
    cfg = tiny(tmp_path / "run", checkpoint_every=8)
    run = train(cfg)
    shutil.copytree(run, tmp_path / "whole")
    (run / "model.zip").unlink()
    assert run_training(replace(cfg, resume=True)).status == "finished"
    _assert_same_run(tmp_path / "whole", run)


@pytest.fixture(scope="module")
def checkpointed(tmp_path_factory) -> Path:
    """A run folder whose model.zip is gone: ``--resume`` must read its checkpoint."""
    run = tmp_path_factory.mktemp("ck") / "run"
    train(tiny(run, episodes=4, checkpoint_every=4, eval_every=0))
    (run / "model.zip").unlink()
    return run


def _resume_cli(run: Path, *extra: str) -> list[str]:
    return [
        "train",
        "paper/large_var_k4",
        *(f"--set={k}={v}" for k, v in {"slots": 20, "start": "random"}.items()),
        "--out",
        str(run),
        "--resume",
        "--no-progress",
        *extra,
    ]


def _broken(checkpointed: Path, tmp_path: Path, how: str) -> Path:
    run = tmp_path / "run"
    shutil.copytree(checkpointed, run)
    ck = run / "checkpoints"
    state = json.loads((ck / "state.json").read_text())
    files = state["files"]
    if how == "truncated replay buffer":
        p = ck / files["replay_buffer"]["name"]
        p.write_bytes(p.read_bytes()[:-10])
    elif how == "same size, other bytes":
        p = ck / files["model"]["name"]
        data = bytearray(p.read_bytes())
        data[len(data) // 2] ^= 0xFF
        p.write_bytes(bytes(data))
    elif how == "missing model":
        (ck / files["model"]["name"]).unlink()
    elif how == "a path outside the folder":
        files["replay_buffer"]["name"] = "../../elsewhere.pkl"
        (ck / "state.json").write_text(json.dumps(state))
    elif how == "no digests":
        files["model"].pop("sha256")
        (ck / "state.json").write_text(json.dumps(state))
    elif how == "an older layout":
        state.pop("format")
        (ck / "state.json").write_text(json.dumps(state))
    elif how == "not JSON":
        (ck / "state.json").write_text("{")
    return run


@pytest.mark.slow
@pytest.mark.parametrize(
    ("how", "needle"),
    [
        ("truncated replay buffer", "files.replay_buffer: replay_"),
        ("same size, other bytes", "does not match its sha256"),
        ("missing model", "is missing"),
        ("a path outside the folder", "is not a file name in the folder"),
        ("no digests", "lacks its name, size or sha256"),
        ("an older layout", "checkpoint format None"),
        ("not JSON", "unreadable"),
    ],
)
def test_resume_refuses_a_folder_that_does_not_match_its_state(
    checkpointed: Path, tmp_path: Path, capsys, how: str, needle: str
) -> None:
    run = _broken(checkpointed, tmp_path, how)
    assert main(_resume_cli(run, "--episodes", "4", "--eval-episodes", "0")) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("uavmulti: error: resume: "), err
    assert needle in err and "trusted input" in err
    assert not (run / "model.zip").exists()


@pytest.mark.slow
def test_resume_refuses_other_settings(checkpointed: Path, tmp_path: Path, capsys) -> None:
    run = tmp_path / "run"
    shutil.copytree(checkpointed, run)
    assert main(_resume_cli(run, "--episodes", "6", "--eval-episodes", "0")) == 2
    err = capsys.readouterr().err.strip()
    assert (
        len(err.splitlines()) == 1 and "resume: episodes is 6 here but 4 in the checkpoint" in err
    )
