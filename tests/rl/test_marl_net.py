"""A BenchMARL model's exported network without BenchMARL: the record's checks, the safe
loader's refusals (poisoned tensors, wrong sizes, absurd layers), the round trip of a network
written as the export writes it, and ``--policy learned`` running it (no BenchMARL needed)."""

from __future__ import annotations

import io
import json
import zipfile
from pathlib import Path

import numpy as np
import pytest
import torch

from uavmulti.envs.coverage import CoverageParallelEnv
from uavmulti.policies import make_policy
from uavmulti.rl.artifacts import model_metadata
from uavmulti.rl.config import preset
from uavmulti.rl.loader import ModelFileError, load_model
from uavmulti.rl.marl_loader import load_marl_model
from uavmulti.rl.marl_net import build_marl_net, check_record, marl_record, record_parameters
from uavmulti.rl.training_run import resolve_run

SCEN = "multi/k4_two_uavs"


def _meta(algo: str, sizes: list[int] | None = None) -> tuple[dict, list[int]]:
    run = resolve_run(preset("default", scenario=SCEN, algo="ppo", eval_episodes=0))
    cfg = run.cfg.__class__(**{**run.cfg.__dict__, "algo": algo})
    meta = model_metadata(cfg, run.env, base=run.scenario) | {"network": None}
    n_in = int(np.prod(run.env.obs_mode.space.shape))
    sizes = sizes or [n_in, 16, 16, run.env.n_actions]
    outputs = "logits" if algo in ("mappo", "ippo") else "q_values"
    meta["marl_network"] = marl_record(sizes, "tanh", outputs)
    return meta, sizes


def _write(path: Path, meta: dict, state: dict) -> Path:
    raw = io.BytesIO()
    torch.save(state, raw)
    with zipfile.ZipFile(path, "w") as zf:
        zf.writestr("uavmulti.json", json.dumps(meta))
        zf.writestr("policy.pth", raw.getvalue())
    return path


def _net_state(sizes: list[int], seed: int = 0) -> dict:
    torch.manual_seed(seed)
    net = build_marl_net(marl_record(sizes, "tanh", "logits"))
    return {k: v.detach().clone() for k, v in net.state_dict().items()}


def test_record_checks_and_parameter_count() -> None:
    rec = marl_record([80, 64, 64, 9], "tanh", "logits")
    assert check_record(rec, 80, 9) is None
    assert record_parameters(rec) == 80 * 64 + 64 + 64 * 64 + 64 + 64 * 9 + 9
    assert sum(p.numel() for p in build_marl_net(rec).parameters()) == record_parameters(rec)
    assert "80 inputs and 9 outputs" in check_record(rec, 81, 9)
    assert check_record({**rec, "activation": "gelu"}, 80, 9).startswith(".activation: ")
    assert check_record({**rec, "outputs": "values"}, 80, 9).startswith(".outputs: ")
    assert check_record({**rec, "sizes": [80, 0, 9]}, 80, 9).startswith(".sizes: ")
    assert check_record({**rec, "extra": 1}, 80, 9).startswith(": expected an object")


@pytest.mark.parametrize("algo", ["mappo", "qmix"])
def test_round_trip_and_learned_policy_without_benchmarl(
    tmp_path: Path, algo: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setitem(__import__("sys").modules, "benchmarl", None)  # not needed to run it
    meta, sizes = _meta(algo)
    state = _net_state(sizes)
    path = _write(tmp_path / "m.zip", meta, state)
    loaded = load_marl_model(path)
    assert all(torch.equal(loaded.net.state_dict()[k], v) for k, v in state.items())
    env = CoverageParallelEnv(SCEN)
    obs, _ = env.reset(seed=0)
    batch = torch.as_tensor(np.stack([obs[a] for a in env.agents]))
    # the same layers by hand: flatten, linear, tanh, linear, tanh, linear
    x = batch.flatten(1)
    for i in (0, 2, 4):
        x = x @ state[f"mlp.{i}.weight"].T + state[f"mlp.{i}.bias"]
        x = torch.tanh(x) if i < 4 else x
    with torch.no_grad():
        assert torch.allclose(loaded.net(batch), x, rtol=0, atol=1e-6)
    pol = make_policy("learned", model=str(path))
    assert pol.name == algo
    pol.reset(env, 0)
    acts = pol.act(env, obs)
    assert acts == {a: int(x[i].argmax()) for i, a in enumerate(env.agents)}
    with pytest.raises(ModelFileError, match="not a DQN"):
        load_model(path)


def test_a_poisoned_or_wrong_model_is_refused_in_one_line(tmp_path: Path) -> None:
    meta, sizes = _meta("qmix")

    class Boom:
        def __reduce__(self):
            return (print, ("ran code",))

    cases = {
        "holds more than tensors": (meta, {"mlp.0.weight": Boom()}),
        "has shape": (meta, _net_state([sizes[0], 8, 16, sizes[-1]])),
        "unexpected tensor": (meta, {**_net_state(sizes), "mlp.9.bias": torch.zeros(3)}),
        "marl_network.sizes: 81 inputs": (
            {**meta, "marl_network": marl_record([81, 16, 9], "tanh", "q_values")},
            {},
        ),
        "over the limit": (
            {**meta, "marl_network": marl_record([sizes[0], 2**20, 2**20, 9], "tanh", "q_values")},
            {},
        ),
        "marl_network: expected an object": ({**meta, "marl_network": None}, {}),
    }
    for i, (match, (m, state)) in enumerate(cases.items()):
        path = _write(tmp_path / f"bad{i}.zip", m, state)
        with pytest.raises(ModelFileError, match=match) as err:
            load_marl_model(path)
        assert len(str(err.value).splitlines()) == 1
        with pytest.raises(ModelFileError):
            make_policy("learned", model=str(path))
