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
from uavmulti.rl import callbacks, demonstrations, vec_env
from uavmulti.rl import train as rl_train
from uavmulti.rl.config import TrainConfig, training_only
from uavmulti.rl.demo_store import DEMOS_NAME, load_demonstrations
from uavmulti.rl.train import train, train_run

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
    out = train_run(replace(cfg, resume=True))
    assert out.status == "finished"
    assert "continuing" in capsys.readouterr().err
    _assert_same_run(whole, killed)
    # resuming the finished run: one line, nothing touched (this was an AttributeError)
    before = (killed / "model.zip").read_bytes()
    again = train_run(replace(cfg, resume=True))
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
    out = train_run(cfg)
    monkeypatch.setattr(callbacks, "probe_policy", real_probe)
    assert out.status == "interrupted"
    assert "interrupted: checkpoint saved" in capsys.readouterr().out
    state = json.loads((out.run / "checkpoints" / "state.json").read_text())
    assert state["episodes_done"] == 4 and state["num_timesteps"] == 80  # the end of that round
    assert train_run(replace(cfg, resume=True)).status == "finished"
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
    out = train_run(cfg)
    monkeypatch.setattr(callbacks, "probe_policy", real_probe)
    assert out.status == "interrupted"
    state = json.loads((out.run / "checkpoints" / "state.json").read_text())
    # the next episode end: the short copy's third (vector step 39), the long one in slot 19
    assert state["num_timesteps"] == 78 and state["episodes_done"] == 4
    copies = state["rng"]["env_copies"]
    assert len(copies[0]["actions"]) == 19 and "actions" not in copies[1]
    assert train_run(replace(cfg, resume=True)).status == "finished"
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
    out = train_run(cfg)
    monkeypatch.setattr(callbacks, "probe_policy", real_probe)
    assert out.status == "interrupted"
    state = json.loads((out.run / "checkpoints" / "state.json").read_text())
    copies = state["rng"]["env_copies"]
    assert any(c.get("actions") for c in copies)  # one copy stopped in the middle of an episode
    assert all(
        set(c.get("rng", {"_family_rng": 0, "_rng": 0})) == {"_family_rng", "_rng"} for c in copies
    )
    assert train_run(replace(cfg, resume=True)).status == "finished"
    _assert_same_run(whole, out.run, "families/mixed", overrides={}, n_uavs=1)
    meta = json.loads((whole / "train_info.json").read_text())
    assert meta["timesteps"] == 400 and meta["family"]["name"] == "families/mixed"
    assert "scenario_config" not in meta


#: Copies of 1-4 UAVs that learn from demonstrations first.
DEMOS = dict(
    scenario="families/mixed",
    overrides={"obs": "demand"},
    all_teams=True,
    n_envs=4,
    timesteps=600,
    demo_episodes=2,
    pretrain_steps=30,
    demo_batch=8,
)


@pytest.mark.slow
def test_a_run_that_learns_from_demonstrations_on_every_team_size_resumes_exactly(
    tmp_path: Path, monkeypatch
) -> None:
    # copies of 1-4 UAVs, pre-training, then a demonstration minibatch in every gradient step:
    # the resumed run reads the same demonstrations from the run folder and keeps its
    # checkpoint's weights
    changes = DEMOS
    whole = train(tiny(tmp_path / "whole", **changes))
    info = json.loads((whole / "train_info.json").read_text())
    assert (
        info["demonstrations"]["episodes"] == 8 and info["demonstrations"]["pretrain_steps"] == 30
    )
    assert info["probes"][0]["timesteps"] == 0  # the pre-trained weights are probed first
    real_probe = callbacks.probe_policy
    _ctrl_c_at_probe(monkeypatch, 4)
    cfg = tiny(tmp_path / "run", **changes)
    out = train_run(cfg)
    monkeypatch.setattr(callbacks, "probe_policy", real_probe)
    assert out.status == "interrupted"
    state = json.loads((out.run / "checkpoints" / "state.json").read_text())
    assert len(state["rng"]["env_copies"]) == 4
    resumed = train_run(replace(cfg, resume=True))
    assert resumed.status == "finished"
    again = json.loads((out.run / "train_info.json").read_text())
    # the resumed run had the same demonstrations
    assert again["demonstrations"]["transitions"] == info["demonstrations"]["transitions"]
    _assert_same_run(whole, out.run, "families/mixed", overrides={"obs": "demand"}, n_uavs=2)


@pytest.mark.slow
def test_a_dagger_run_resumes_from_its_demonstrations_file_or_rebuilds_them_exactly(
    tmp_path: Path, monkeypatch, capsys
) -> None:
    # a DAgger round: the demonstrations depend on the pre-trained weights
    changes = {**DEMOS, "dagger_rounds": 1}
    whole = train(tiny(tmp_path / "whole", **changes))
    assert (whole / DEMOS_NAME).is_file()
    real_probe = callbacks.probe_policy
    _ctrl_c_at_probe(monkeypatch, 4)
    cfg = tiny(tmp_path / "run", **changes)
    assert train_run(cfg).status == "interrupted"
    monkeypatch.setattr(callbacks, "probe_policy", real_probe)
    shutil.copytree(tmp_path / "run", tmp_path / "damaged")

    # read from the file: the planner is never asked again, no scratch model replays the round
    def no_planner(*args, **kwargs):
        raise AssertionError("the planner was called on resume")

    with monkeypatch.context() as m:
        m.setattr(demonstrations, "_expert", no_planner)
        m.setattr(rl_train, "_scratch", no_planner)
        capsys.readouterr()
        assert train_run(replace(cfg, resume=True)).status == "finished"
    assert "resume: demonstrations read from" in capsys.readouterr().err
    _assert_same_run(
        whole, tmp_path / "run", "families/mixed", overrides={"obs": "demand"}, n_uavs=2
    )

    # a damaged file: said in one line, rebuilt (the round replayed on a scratch model), the
    # same end, and the rebuilt ones kept for the next time
    stored = tmp_path / "damaged" / DEMOS_NAME
    stored.write_bytes(stored.read_bytes()[:-100])
    again = replace(cfg, out=str(tmp_path / "damaged"), resume=True)
    assert train_run(again).status == "finished"
    err = capsys.readouterr().err
    assert f"resume: {stored}: unreadable" in err and "collecting the demonstrations again" in err
    _assert_same_run(
        whole, tmp_path / "damaged", "families/mixed", overrides={"obs": "demand"}, n_uavs=2
    )
    assert load_demonstrations(tmp_path / "damaged", again) is not None


@pytest.mark.slow
def test_resume_rebuilds_a_model_lost_after_the_last_checkpoint(tmp_path: Path) -> None:
    """Killed between the final checkpoint and model.zip: resume finishes from the checkpoint."""
    cfg = tiny(tmp_path / "run", checkpoint_every=8)
    run = train(cfg)
    shutil.copytree(run, tmp_path / "whole")
    (run / "model.zip").unlink()
    assert train_run(replace(cfg, resume=True)).status == "finished"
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


# ---------------------------------------------------------------------------- state.json's types
def _state_json(**changes) -> dict:
    """A ``state.json`` of valid types (its files absent: the type checks come first)."""
    import numpy as np

    from uavmulti.rl.checkpoints import CHECKPOINT_FORMAT, global_rng_state

    rng = {
        **global_rng_state(),
        "action_space": np.random.default_rng(3).bit_generator.state,
        "env_copies": [{"seed": 7}, {"rng": np.random.default_rng(1).bit_generator.state,
                                     "actions": [[1, 2]]}],
    }  # fmt: skip
    st = {
        "format": CHECKPOINT_FORMAT,
        "episodes_done": 4,
        "num_timesteps": 80,
        "files": {},
        "best": {"distinct_users": 3.5, "avg_delay": None, "timesteps": 80, "episode": 4},
        "probes": [{"distinct_users": 3.5, "avg_delay": None, "timesteps": 80, "episode": 4}],
        "next_probe": 100,
        "next_ckpt": 8,
        "rng": json.loads(json.dumps(rng)),
        "config": asdict(TrainConfig()),
    }
    for key, value in changes.items():
        if key.startswith("rng."):
            st["rng"][key[4:]] = value
        else:
            st[key] = value
    return st


def _load_state(tmp_path: Path, st: dict) -> str:
    from uavmulti.rl.checkpoints import load_checkpoint

    ck = tmp_path / "run" / "checkpoints"
    ck.mkdir(parents=True, exist_ok=True)
    (ck / "state.json").write_text(json.dumps(st))
    with pytest.raises(ValueError) as info:
        load_checkpoint(tmp_path / "run")
    msg = str(info.value)
    assert "\n" not in msg and msg.startswith(f"resume: {ck / 'state.json'}: "), msg
    return msg


def test_a_state_of_valid_types_reaches_the_file_checks(tmp_path: Path) -> None:
    assert "'files' does not name a model" in _load_state(tmp_path, _state_json())


@pytest.mark.parametrize(
    ("changes", "needle"),
    [
        ({"rng": [1, 2, 3]}, "rng: expected an object with python, numpy, torch"),
        ({"rng.python": [3, [1, 2], None]}, "rng: python: not a state of Python's generator"),
        ({"rng.python": "x"}, "rng: python: not a state"),
        ({"rng.numpy": ["MT19937", [1] * 10, 0, 0, 0.0]}, "rng: numpy: not a state"),
        ({"rng.torch": "not base64!"}, "rng: torch: not a state of torch's generator"),
        ({"rng.torch": "AAAA"}, "rng: torch: not a state"),
        ({"rng.action_space": {"bit_generator": "os"}}, "rng: action_space: not a numpy"),
        ({"rng.action_space": {"bit_generator": "PCG64", "state": 1}}, "rng: action_space"),
        ({"rng.env_copies": "x"}, "rng: env_copies: expected a list"),
        ({"rng.env_copies": [{"seed": "7"}]}, "rng: env_copies[0]: expected a seed"),
        ({"rng.env_copies": [{"seed": 7, "actions": [["a"]]}]}, "rng: env_copies[0]"),
        ({"rng.env_copies": [{"rng": {"__class__": {}}}]}, "rng: env_copies[0]"),
        ({"next_probe": "soon"}, "next_probe: expected a number of steps"),
        ({"next_ckpt": -1}, "next_ckpt: expected a number"),
        ({"probes": "x"}, "probes: expected a list of probe records"),
        ({"probes": [{"distinct_users": "3"}]}, "probes: expected a list of probe records"),
        ({"best": [1]}, "best: expected a probe record"),
        ({"episodes_done": "4"}, "episodes_done: expected a non-negative integer"),
        ({"num_timesteps": -1}, "num_timesteps: expected a non-negative integer"),
        ({"config": []}, "config: expected an object"),
    ],
)
def test_fields_of_the_wrong_type_are_refused_in_one_line(
    tmp_path: Path, changes: dict, needle: str
) -> None:
    msg = _load_state(tmp_path, _state_json(**changes))
    assert needle in msg and "trusted input" in msg


@pytest.mark.slow
@pytest.mark.parametrize(
    ("field", "value", "needle"),
    [
        ("rng", [1, 2, 3], "rng: expected an object"),
        ("next_probe", "soon", "next_probe: expected a number"),
        ("probes", "x", "probes: expected a list"),
    ],
)
def test_resume_refuses_a_state_of_wrong_types(
    checkpointed: Path, tmp_path: Path, capsys, field: str, value, needle: str
) -> None:
    run = tmp_path / "run"
    shutil.copytree(checkpointed, run)
    state_path = run / "checkpoints" / "state.json"
    state = json.loads(state_path.read_text())
    state[field] = value
    state_path.write_text(json.dumps(state))
    assert main(_resume_cli(run, "--episodes", "4", "--eval-episodes", "0")) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("uavmulti: error: resume: "), err
    assert needle in err and "internal error" not in err
