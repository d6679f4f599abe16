"""BenchMARL's learners: the task (flat observations, state, masks, seeds), the budget's
conversion, MAPPO/IPPO/QMIX/VDN/IQL end to end on tiny budgets, the exported network equal to
BenchMARL's, and the refusals. Skipped where BenchMARL (the ``marl`` extra) is not installed."""

from __future__ import annotations

import json
import zipfile
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("benchmarl", reason='BenchMARL not installed: pip install "uavmulti[marl]"')

import torch  # noqa: E402

from uavmulti.cli.app import main  # noqa: E402
from uavmulti.envs.coverage import CoverageParallelEnv  # noqa: E402
from uavmulti.policies import make_policy  # noqa: E402
from uavmulti.rl.artifacts import model_metadata  # noqa: E402
from uavmulti.rl.config import preset  # noqa: E402
from uavmulti.rl.learners import MARL_Q_FIELDS  # noqa: E402
from uavmulti.rl.marl import (  # noqa: E402
    benchmarl_network,
    build_experiment,
    experiment_config,
    export_marl_model,
)
from uavmulti.rl.marl_loader import load_marl_model  # noqa: E402
from uavmulti.rl.marl_task import GROUP, CurveCallback, FlatObservations  # noqa: E402
from uavmulti.rl.training_run import resolve_run  # noqa: E402

SCEN = "multi/k4_two_uavs"


def _cfg(tmp_path: Path, algo: str, **kw):
    base = {"timesteps": 400, "n_envs": 2, "eval_episodes": 0, "progress": False}
    return preset("default", scenario=SCEN, algo=algo, out=str(tmp_path / algo), **(base | kw))


# ------------------------------------------------------------------------------- the task


@pytest.mark.parametrize("masked", [False, True])
def test_flat_observations_are_the_env_s_raveled_with_state_and_masks(masked: bool) -> None:
    env = CoverageParallelEnv(SCEN, action_mask=masked)
    twin = CoverageParallelEnv(SCEN, action_mask=masked)
    sink: list[dict] = []
    flat = FlatObservations(env, seed=7, reward_scale=1.0, sink=sink)
    obs, infos = flat.reset()
    ref, _ = twin.reset(seed=7)  # the first reset takes the given seed
    for t in range(twin.slots):
        for a in twin.agents:
            want = ref[a]["observation"] if masked else ref[a]
            got = obs[a]["observation"] if masked else obs[a]
            assert got.shape == (want.size,) and np.array_equal(got, want.ravel())
            if masked:
                assert np.array_equal(obs[a]["action_mask"], twin.action_mask(a))
        assert np.array_equal(flat.state(), twin.state())
        assert all(i == {} for i in infos.values())
        acts = {a: (t + i) % 9 for i, a in enumerate(twin.agents)}
        obs, rew, term, _, infos = flat.step(acts)
        ref, rew_ref, *_ = twin.step(acts)
        assert rew == rew_ref
    assert all(term.values()) and len(sink) == 1
    assert sink[0]["distinct_users"] == twin.world.distinct_users


def _experiment(tmp_path: Path, algo: str, **kw):
    run = resolve_run(_cfg(tmp_path, algo, **kw))
    sink: list[dict] = []
    curve = CurveCallback(sink, run.env.n_uavs)
    return run, build_experiment(run, sink, [curve]), curve


@pytest.mark.parametrize("masked", [False, True])
def test_the_task_gives_one_group_the_state_and_the_mask(tmp_path: Path, masked: bool) -> None:
    over = {"action_mask": True} if masked else {}
    run, exp, _ = _experiment(tmp_path, "mappo", overrides=over)
    k, env = run.env.n_uavs, run.env
    assert exp.group_map == {GROUP: env.possible_agents}
    (key,) = exp.observation_spec.keys(True, True)  # with masks TorchRL nests the observation
    assert key == ((GROUP, "observation", "observation") if masked else (GROUP, "observation"))
    assert tuple(exp.observation_spec[key].shape) == (
        k,
        int(np.prod(env.obs_mode.space.shape)),
    )
    assert tuple(exp.state_spec["state"].shape) == env.state_space.shape
    if masked:
        assert tuple(exp.action_mask_spec[GROUP, "action_mask"].shape) == (k, env.n_actions)
    else:
        assert exp.action_mask_spec is None
    assert not exp.config.evaluation and exp.config.loggers == []
    exp.close()


def test_the_budget_counts_transitions_over_all_uavs(tmp_path: Path) -> None:
    run = resolve_run(_cfg(tmp_path, "mappo", timesteps=1001))
    k, slots = run.env.n_uavs, run.env.slots
    ec = experiment_config(run, tmp_path)
    assert ec.max_n_frames == -(-1001 // k)  # frames: team env steps
    assert ec.on_policy_collected_frames_per_batch == 4 * slots * 2  # 4 episodes of 2 copies
    assert ec.on_policy_n_envs_per_worker == 2 and ec.lr == run.cfg.ppo_lr
    q = resolve_run(_cfg(tmp_path, "qmix", timesteps=1000))
    ec = experiment_config(q, tmp_path)
    assert ec.off_policy_collected_frames_per_batch == slots * 2
    assert ec.off_policy_memory_size == q.cfg.buffer_size // k and ec.lr == q.cfg.lr
    assert ec.exploration_eps_end == q.cfg.exploration_final_eps


@pytest.mark.parametrize(
    ("algo", "changes"),
    [
        ("qmix", {f: None for f in MARL_Q_FIELDS}),
        ("mappo", {"ppo_lr": 1e-4, "ppo_epochs": 3, "ppo_n_steps": 5, "ppo_max_grad_norm": 2.0}),
    ],
)
def test_every_field_a_learner_reads_reaches_benchmarl(
    tmp_path: Path, algo: str, changes: dict
) -> None:
    bumped = {"learning_starts": 4000, "buffer_size": 8000, "batch_size": 64, "lr": 5e-4}
    bumped |= {"exploration_fraction": 0.5, "exploration_initial_eps": 0.5}
    bumped |= {"exploration_final_eps": 0.1, "max_grad_norm": 3.0}
    base = experiment_config(resolve_run(_cfg(tmp_path, algo)), tmp_path)
    for name, value in changes.items():
        value = bumped[name] if value is None else value
        got = experiment_config(resolve_run(_cfg(tmp_path, algo, **{name: value})), tmp_path)
        assert got != base, name


@pytest.mark.parametrize("flag", [["--resume"], ["--net", "cnn"]])
def test_what_a_benchmarl_run_cannot_do_is_refused_in_one_line(
    flag: list[str], tmp_path: Path, capsys
) -> None:
    out = tmp_path / "run"
    argv = ["train", SCEN, "--algo", "mappo", "--timesteps", "10", "--out", str(out), *flag]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("uavmulti: error: "), err
    assert ("resume: not supported" in err) if flag == ["--resume"] else ("mlp only" in err)
    assert not out.exists()


# ------------------------------------------------------------------------------- training


def _benchmarl_outputs(exp, obs: torch.Tensor, mask: torch.Tensor | None) -> torch.Tensor:
    """BenchMARL's own action probabilities (on-policy: its actor's distribution) or Q-values
    on observations ``(K, F)``."""
    from tensordict import TensorDict

    (key,) = exp.observation_spec.keys(True, True)
    td = TensorDict({}, [1])
    td[key] = obs[None]
    if mask is not None:
        td[GROUP, "action_mask"] = mask[None]
    if exp.on_policy:
        actor = exp.group_policies[GROUP]
        with torch.no_grad():
            return actor.get_dist(td).probs[0]
    with torch.no_grad():
        return benchmarl_network(exp)(td)[GROUP, "action_value"][0]


@pytest.mark.slow
@pytest.mark.parametrize("algo", ["mappo", "ippo", "qmix", "vdn", "iql"])
def test_the_exported_network_is_benchmarl_s_exactly(tmp_path: Path, algo: str) -> None:
    run, exp, curve = _experiment(tmp_path, algo)
    exp.run()
    assert curve.curve and curve.curve[-1]["timesteps"] == exp.total_frames * run.env.n_uavs
    meta = model_metadata(run.cfg, run.env, base=run.scenario) | {"network": None}
    path = export_marl_model(exp, tmp_path / "model.zip", meta)
    loaded = load_marl_model(path)
    env = CoverageParallelEnv(SCEN)
    obs, _ = env.reset(seed=3)
    for _ in range(5):
        batch = torch.as_tensor(np.stack([obs[a] for a in env.agents]))
        flat = batch.flatten(1)
        with torch.no_grad():
            ours = loaded.net(batch)
        theirs = _benchmarl_outputs(exp, flat, None)
        if algo in ("mappo", "ippo"):
            with torch.no_grad():
                ours = loaded.net.probabilities(batch)
        assert ours.shape == (env.n_uavs, env.n_actions)
        assert torch.equal(ours, theirs)
        obs, *_ = env.step({a: int(ours[i].argmax()) for i, a in enumerate(env.agents)})
    assert loaded.meta["marl_network"]["outputs"] == (
        "logits" if algo in ("mappo", "ippo") else "q_values"
    )


@pytest.mark.slow
def test_masked_probabilities_match_benchmarl_s_masked_actor(tmp_path: Path) -> None:
    run, exp, _ = _experiment(tmp_path, "mappo", overrides={"action_mask": True}, timesteps=200)
    exp.run()
    meta = model_metadata(run.cfg, run.env, base=run.scenario) | {"network": None}
    loaded = load_marl_model(export_marl_model(exp, tmp_path / "m.zip", meta))
    env = CoverageParallelEnv(SCEN, action_mask=True, start=[(0, 0), (0, 0)])  # in a corner
    obs, _ = env.reset(seed=1)
    batch = torch.as_tensor(np.stack([obs[a]["observation"] for a in env.agents]))
    mask = torch.as_tensor(np.stack([obs[a]["action_mask"] for a in env.agents])).bool()
    assert not mask.all()  # some moves leave the area
    theirs = _benchmarl_outputs(exp, batch.flatten(1), mask)
    with torch.no_grad():
        ours = loaded.net.probabilities(batch)
    masked = torch.where(mask, ours, 0.0)
    assert torch.allclose(masked / masked.sum(1, keepdim=True), theirs, rtol=0, atol=1e-6)
    assert bool((theirs[~mask] == 0).all())
    pol = make_policy("learned", model=str(tmp_path / "m.zip"), allow_other_scenario=True)
    pol.reset(env, 0)
    acts = pol.act(env, obs)
    assert all(obs[a]["action_mask"][acts[a]] == 1 for a in env.agents)


@pytest.mark.slow
def test_train_mappo_from_the_cli_then_evaluate_and_refuse(tmp_path: Path, capsys) -> None:
    out = tmp_path / "run"
    argv = ["train", SCEN, "--algo", "mappo", "--timesteps", "400", "--n-envs", "2"]
    assert main([*argv, "--eval-episodes", "2", "--out", str(out), "--no-progress"]) == 0
    for name in ("model.zip", "learning_curve.csv", "learning_curve.png", "train_info.json"):
        assert (out / name).is_file(), name
    assert (out / "report.md").is_file() and (out / "results_mappo.json").is_file()
    with zipfile.ZipFile(out / "model.zip") as zf:
        assert sorted(zf.namelist()) == ["policy.pth", "uavmulti.json"]
        meta = json.loads(zf.read("uavmulti.json"))
    assert meta["kind"] == "uavmulti-mappo" and meta["config"]["algo"] == "mappo"
    assert meta["obs_shape"] == list(CoverageParallelEnv(SCEN).obs_mode.space.shape)
    assert meta["n_actions"] == 9 and meta["timesteps"] >= 400
    capsys.readouterr()
    ev = ["evaluate", SCEN, "--policy", "learned", "--model", str(out / "model.zip")]
    assert main([*ev, "--episodes", "2", "--out", str(tmp_path / "ev.json")]) == 0
    assert json.loads((tmp_path / "ev.json").read_text())["policy"] == "mappo"
    capsys.readouterr()
    other = ["evaluate", "multi/k8_four_uavs", *ev[2:], "--episodes", "1"]
    assert main([*other, "--out", str(tmp_path / "ev2.json")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "made for scenario 'multi/k4_two_uavs'" in err, err


@pytest.mark.slow
def test_a_family_trains_one_team_size_and_its_model_runs_inside_the_family(
    tmp_path: Path,
) -> None:
    out = tmp_path / "fam"
    argv = ["train", "families/mixed", "--algo", "ippo", "--timesteps", "300", "--n-uavs", "2"]
    assert main([*argv, "--n-envs", "2", "--eval-episodes", "0", "--out", str(out)]) == 0
    meta = json.loads(zipfile.ZipFile(out / "model.zip").read("uavmulti.json"))
    assert meta["kind"] == "uavmulti-ippo" and "family" in meta
    pol = make_policy("learned", model=str(out / "model.zip"))
    env = CoverageParallelEnv("paper/large_var_k4", n_uavs=2, **pol.env_overrides(None))
    pol.reset(env, 0)  # a scenario inside the family: accepted
    obs, _ = env.reset(seed=0)
    assert set(pol.act(env, obs)) == set(env.agents)
