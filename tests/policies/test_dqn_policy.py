"""The ``dqn`` policy: models saved before the safe loader give their old results (the same
actions, users and trajectories; Q-values within a stated float32 tolerance, since the references
were computed on another CPU); a model is refused on other scenario settings; the policy leaves
torch's global state alone."""

from __future__ import annotations

import json
import zipfile
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import torch

from uavmulti.analysis.evaluation import evaluate, run_episode
from uavmulti.cli.app import main
from uavmulti.envs.coverage import CoverageParallelEnv
from uavmulti.policies import make_policy
from uavmulti.scenario import load_scenario

DATA = Path(__file__).resolve().parents[1] / "data"
SCENARIO = "paper/large_var_k4"


def _per_episode(results: dict[str, Any]) -> str:
    return json.dumps(results["per_episode"], sort_keys=True)


#: How far a float32 Q-value may be from the reference computed on another machine. torch picks
#: its CPU kernels by instruction set (AVX-512, AVX2, the portable default, ARM NEON) and thread
#: count, and each picks its own order and blocking for the sums of a layer; a reordered float32
#: sum differs in its last bits (seen: up to 1.8e-7, 3 ulp of Q-values below 1, between AVX-512,
#: AVX2 and the default kernels). 1e-5 relative (about 100 ulp) with 1e-6 absolute for Q-values
#: near 0 is far above that noise and far below a real change of the network (a wrong weight or
#: layer moves Q-values by 1e-3 or more); the chosen actions must agree exactly.
Q_RTOL, Q_ATOL = 1e-5, 1e-6
#: The float fields of an episode are computed from its integer results (users, delays in slots,
#: the trajectory) by numpy and Python arithmetic; compared to this relative tolerance, the
#: integer fields exactly.
FLOAT_FIELDS, FLOAT_RTOL = ("avg_delay", "fairness", "total_reward"), 1e-9


@pytest.mark.parametrize("name", ["legacy_mlp_v1", "legacy_rnn_v1"])
def test_a_model_saved_before_gives_its_old_q_values(name: str) -> None:
    """Q-values computed with SB3's ``DQN.load`` when the model was saved (on another CPU)."""
    ref = np.load(DATA / f"{name}_q.npz")
    policy = make_policy("dqn", model=str(DATA / f"{name}.zip"))
    with torch.no_grad():
        q = policy.q_net(torch.as_tensor(ref["obs"])).numpy()
    assert q.dtype == np.float32 and q.shape == ref["q"].shape
    np.testing.assert_allclose(q, ref["q"], rtol=Q_RTOL, atol=Q_ATOL)
    # the greedy action of every observation is the reference's; the references hold no near-tie
    # that the tolerance could flip (best minus second-best Q is far above it)
    top2 = np.sort(ref["q"], axis=1)[:, -2:]
    assert (top2[:, 1] - top2[:, 0]).min() > 10 * (Q_ATOL + Q_RTOL * np.abs(ref["q"]).max())
    assert np.array_equal(q.argmax(axis=1), ref["q"].argmax(axis=1))


@pytest.mark.parametrize("name", ["legacy_mlp_v1", "legacy_rnn_v1"])
def test_a_model_saved_before_gives_its_old_results(name: str) -> None:
    """The 5-episode evaluation recorded with the code of the time (``command`` in the file):
    the same users, coverage curves and trajectories on any CPU."""
    ref = json.loads((DATA / f"{name}_dqn_5.json").read_text())
    got = evaluate(
        SCENARIO, "dqn", episodes=5, seed=0, policy_kwargs={"model": str(DATA / f"{name}.zip")}
    )
    want, have = ref["per_episode"], json.loads(json.dumps(got["per_episode"]))  # as on disk
    assert set(have) == set(want)
    for key in sorted(set(want) - set(FLOAT_FIELDS)):
        assert have[key] == want[key], key
    for key in FLOAT_FIELDS:
        assert [x is None for x in have[key]] == [x is None for x in want[key]], key
        mine = [x for x in have[key] if x is not None]
        theirs = [x for x in want[key] if x is not None]
        assert mine == pytest.approx(theirs, rel=FLOAT_RTOL), key
    assert (
        len(ref["per_episode"]["trajectory"]) == 5 and sum(ref["per_episode"]["distinct_users"]) > 0
    )


def _crafted(tmp_path: Path, name: str = "m.zip", **changes: Any) -> Path:
    """The legacy MLP model with its metadata changed."""
    src = DATA / "legacy_mlp_v1.zip"
    path = tmp_path / name
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(path, "w") as zout:
        for info in zin.infolist():
            raw = zin.read(info)
            if info.filename == "uavmulti.json":
                raw = json.dumps({**json.loads(raw), **changes}).encode()
            zout.writestr(info.filename, raw)
    return path


def test_a_model_trained_on_other_slots_is_refused(tmp_path: Path, capsys) -> None:
    model = _crafted(tmp_path, overrides={"slots": 20}, slots=20)
    with pytest.raises(ValueError, match="uavs.slots: trained with 20, the env has 67") as info:
        evaluate(SCENARIO, "dqn", episodes=1, policy_kwargs={"model": str(model)})
    assert "\n" not in str(info.value) and "--allow-other-scenario" in str(info.value)
    out = tmp_path / "r.json"
    argv = ["evaluate", SCENARIO, "--policy", "dqn", "--model", str(model), "--episodes", "1"]
    argv += ["--no-progress", "--out", str(out)]
    assert main(argv) == 2 and not out.exists()
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith(f"uavmulti: error: model {model}: trained on")
    assert main([*argv, "--set", "slots=20"]) == 0
    assert json.loads(out.read_text())["slots"] == 20
    out.unlink()
    assert main([*argv, "--allow-other-scenario"]) == 0 and out.exists()


@pytest.mark.parametrize(
    ("overrides", "match"),
    [
        ({"n_users": 50}, "users.count: trained with 50, the env has 100"),
        ({"coverage_radius": 80.0}, "uavs.coverage_radius: trained with 80.0, the env has null"),
        ({"fairness": False}, "reward.fairness: trained with false, the env has true"),
    ],
)
def test_other_overrides_are_refused(tmp_path: Path, overrides: dict[str, Any], match: str) -> None:
    model = _crafted(tmp_path, overrides=overrides)
    policy = make_policy("dqn", model=str(model))
    with pytest.raises(ValueError, match=match):
        policy.reset(CoverageParallelEnv(SCENARIO), 0)
    policy.reset(CoverageParallelEnv(SCENARIO, **overrides), 0)  # the same settings: accepted
    lenient = make_policy("dqn", model=str(model), allow_other_scenario=True)
    lenient.reset(CoverageParallelEnv(SCENARIO), 0)


def test_a_recorded_scenario_is_compared_field_by_field(tmp_path: Path) -> None:
    scn = load_scenario(SCENARIO).replace(slots=30).model_dump(mode="json")
    policy = make_policy("dqn", model=str(_crafted(tmp_path, scenario_config=scn)))
    with pytest.raises(ValueError, match="uavs.slots: trained with 30, the env has 67"):
        policy.reset(CoverageParallelEnv(SCENARIO), 0)
    policy.reset(CoverageParallelEnv(SCENARIO, slots=30), 0)


def test_a_record_saved_before_newer_scenario_fields_is_read_with_their_defaults(
    tmp_path: Path,
) -> None:
    scn = load_scenario(SCENARIO).model_dump(mode="json")
    old = {k: v for k, v in scn.items() if k != "coverage"}  # a record from before `coverage`
    old["uavs"] = {k: v for k, v in scn["uavs"].items() if k not in ("altitude", "capacity")}
    assert old != scn
    policy = make_policy("dqn", model=str(_crafted(tmp_path, scenario_config=old)))
    policy.reset(CoverageParallelEnv(SCENARIO), 0)  # the same scenario: accepted
    with pytest.raises(ValueError, match="uavs.capacity: trained with null, the env has 5"):
        policy.reset(CoverageParallelEnv(SCENARIO, capacity=5), 0)


def test_a_model_of_an_unbundled_scenario_keeps_its_recorded_settings(tmp_path: Path) -> None:
    custom = load_scenario(SCENARIO).replace(name="my/custom")
    model = _crafted(tmp_path, scenario="my/custom", overrides={"slots": 20}, slots=20)
    policy = make_policy("dqn", model=str(model))
    with pytest.raises(ValueError, match="uavs.slots: trained with 20, the env has 67"):
        policy.reset(CoverageParallelEnv(custom), 0)
    policy.reset(CoverageParallelEnv(custom, slots=20), 0)


def test_another_team_size_is_still_accepted_where_the_observation_allows() -> None:
    policy = make_policy("dqn", model=str(DATA / "legacy_mlp_v1.zip"))
    res = run_episode(CoverageParallelEnv(SCENARIO, n_uavs=3), policy, 0)
    assert len(res.trajectory[0]) == 3


def test_the_policy_leaves_torch_threads_and_generators_alone() -> None:
    before = torch.get_num_threads()
    torch.set_num_threads(2)
    try:
        rng = torch.random.get_rng_state()
        policy = make_policy("dqn", model=str(DATA / "legacy_rnn_v1.zip"))
        run_episode(CoverageParallelEnv(SCENARIO), policy, 0)
        assert torch.get_num_threads() == 2
        assert torch.equal(torch.random.get_rng_state(), rng)
    finally:
        torch.set_num_threads(before)


def test_exploring_acts_use_the_final_epsilon_and_the_policy_generator() -> None:
    model = str(DATA / "legacy_mlp_v1.zip")
    runs = [
        run_episode(
            CoverageParallelEnv(SCENARIO), make_policy("dqn", model=model, deterministic=False), 3
        )
        for _ in range(2)
    ]
    greedy = run_episode(CoverageParallelEnv(SCENARIO), make_policy("dqn", model=model), 3)
    assert make_policy("dqn", model=model, deterministic=False).epsilon == 0.05
    assert runs[0].trajectory == runs[1].trajectory != greedy.trajectory


@pytest.mark.slow
def test_a_fresh_model_gives_what_sb3_gives(tmp_path: Path, capsys) -> None:
    """Train with today's code (on 20 slots), then compare with SB3's ``DQN.load`` (trusted)."""
    from stable_baselines3 import DQN

    run = tmp_path / "run"
    argv = ["train", SCENARIO, "--episodes", "8", "--eval-episodes", "0", "--set", "slots=20"]
    assert main([*argv, "--out", str(run), "--no-progress"]) == 0
    model = run / "model.zip"
    ref = DQN.load(model, device="cpu").q_net
    ref.train(False)
    policy = make_policy("dqn", model=str(model))
    env = CoverageParallelEnv(SCENARIO, slots=20)
    rng = np.random.default_rng(5)
    obs = []
    for seed in range(10):
        o, _ = env.reset(seed=seed)
        while env.agents:
            obs.append(np.array(o["uav_0"]))
            o, *_ = env.step({"uav_0": int(rng.integers(9))})
    x = torch.as_tensor(np.concatenate([np.stack(obs), rng.random((300, 10, 5), dtype=np.float32)]))
    with torch.no_grad():
        assert torch.equal(policy.q_net(x), ref(x))
        assert torch.equal(policy.q_net(x).argmax(1), ref(x).argmax(1))
    # the same episodes with SB3's network in the policy
    got = evaluate(SCENARIO, policy, episodes=5, overrides={"slots": 20})
    sb3 = make_policy("dqn", model=str(model))
    sb3.q_net = ref
    want = evaluate(SCENARIO, sb3, episodes=5, overrides={"slots": 20})
    assert _per_episode(got) == _per_episode(want)
    # on the default 67 slots: refused in one line
    out = tmp_path / "r.json"
    capsys.readouterr()
    ev = ["evaluate", SCENARIO, "--policy", "dqn", "--model", str(model), "--out", str(out)]
    assert main([*ev, "--episodes", "1", "--no-progress"]) == 2
    assert "uavs.slots: trained with 20, the env has 67" in capsys.readouterr().err


# ----------------------------------------------------------------------------- action masks
def test_the_masked_argmax_is_the_best_legal_action() -> None:
    from uavmulti.rl.greedy import greedy_actions

    q_values = torch.tensor([[5.0, 1.0, 9.0, 2.0], [0.0, 3.0, 3.0, 7.0], [4.0, 4.0, 4.0, 4.0]])

    def q_net(_obs: torch.Tensor) -> torch.Tensor:
        return q_values

    obs = np.zeros((3, 2), dtype=np.float32)
    masks = np.array([[1, 1, 0, 1], [1, 0, 1, 0], [0, 1, 1, 1]], dtype=np.int8)
    assert greedy_actions(q_net, obs, "cpu").tolist() == [2, 3, 0]
    assert greedy_actions(q_net, obs, "cpu", masks).tolist() == [0, 2, 1]  # ties: lowest legal
    assert greedy_actions(q_net, obs, "cpu", np.ones((3, 4), np.int8)).tolist() == [2, 3, 0]


@pytest.mark.parametrize("deterministic", [True, False])
def test_the_masked_dqn_never_picks_a_masked_action(deterministic: bool) -> None:
    """With ``observation.action_mask`` on (random starts, so that UAVs meet the edges): every
    action is legal, and where the plain argmax is legal it is the masked one too. Exploring
    with ε = 1 draws among the legal actions only (and draws many of them)."""
    model = str(DATA / "legacy_mlp_v1.zip")
    policy = make_policy("dqn", model=model, deterministic=deterministic, allow_other_scenario=True)
    plain = make_policy("dqn", model=model, allow_other_scenario=True)
    if not deterministic:
        policy.epsilon = 1.0
    env = CoverageParallelEnv(SCENARIO, n_uavs=3, action_mask=True, start="random", slots=15)
    drawn: set[int] = set()
    masked_off = 0
    for seed in range(3):
        obs, _ = env.reset(seed=seed)
        policy.reset(env, seed)
        plain.reset(env, seed)
        while env.agents:
            acts = policy.act(env, obs)
            bare = plain.act(env, {a: o["observation"] for a, o in obs.items()})
            for a, act in acts.items():
                mask = obs[a]["action_mask"]
                assert mask[act] == 1, (seed, a, act)
                masked_off += int(mask.sum() < len(mask))
                if deterministic and mask[bare[a]]:
                    assert act == bare[a]
            drawn.update(acts.values())
            obs, *_ = env.step(acts)
    assert masked_off > 0  # UAVs stood where some actions were masked off
    if not deterministic:
        assert len(drawn) == 9


def test_a_model_is_accepted_with_action_masks_on(tmp_path: Path) -> None:
    """The option is the observation's format: the model's scenario check leaves it out, and
    the observation inside the dict has the shape the model was trained on."""
    from uavmulti.policies.dqn import check_compatible

    policy = make_policy("dqn", model=str(DATA / "legacy_mlp_v1.zip"))
    check_compatible(policy.meta, CoverageParallelEnv(SCENARIO, action_mask=True), "m.zip")
    with pytest.raises(ValueError, match="uavs.slots"):  # other settings are still refused
        check_compatible(policy.meta, CoverageParallelEnv(SCENARIO, action_mask=True, slots=9), "m")
    out = tmp_path / "masked.json"
    argv = ["evaluate", SCENARIO, "--policy", "dqn", "--model", str(DATA / "legacy_mlp_v1.zip")]
    argv += ["--episodes", "1", "--set", "action_mask=true", "--out", str(out)]
    assert main(argv) == 0
    assert json.loads(out.read_text())["per_episode"]["distinct_users"][0] > 0


def test_a_model_of_another_observation_mode_names_the_override(tmp_path: Path, capsys) -> None:
    model = _crafted(tmp_path, obs_mode="team")
    argv = ["evaluate", SCENARIO, "--policy", "dqn", "--model", str(model), "--episodes", "1"]
    argv += ["--no-progress", "--out", str(tmp_path / "r.json")]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert "made for observation mode 'team', the env uses 'paper'" in err
    assert "(pass --set obs=team to evaluate it with its own)" in err
    # following the hint passes the mode check (this crafted file's shape is the paper mode's)
    assert main([*argv, "--set", "obs=team"]) == 2
    err = capsys.readouterr().err
    assert "observation mode" not in err and "made for observations of shape" in err


def test_the_distinct_decoding_sends_no_two_uavs_to_one_point() -> None:
    """Three UAVs from one start: with ``team_decode="distinct"`` they stand on three points
    after every slot (each has 9 destinations, more than the team), where the plain argmax
    stacks them; one UAV acts the same either way; the option is in the results' description
    only when it is not the default."""
    model = str(DATA / "legacy_mlp_v1.zip")
    env = CoverageParallelEnv(SCENARIO, n_uavs=3)
    plain = run_episode(env, make_policy("dqn", model=model), 0)
    policy = make_policy("dqn", model=model, team_decode="distinct")
    res = run_episode(env, policy, 0)
    assert len(set(plain.trajectory[0])) == 1  # one start
    assert any(len(set(p)) < 3 for p in plain.trajectory[1:])
    assert all(len(set(p)) == 3 for p in res.trajectory[1:])
    assert policy.describe()["team_decode"] == "distinct"
    assert "team_decode" not in make_policy("dqn", model=model).describe()
    alone = CoverageParallelEnv(SCENARIO)
    one = run_episode(alone, make_policy("dqn", model=model, team_decode="distinct"), 0)
    assert one.trajectory == run_episode(alone, make_policy("dqn", model=model), 0).trajectory


def test_an_unknown_decoding_or_option_is_one_line(tmp_path: Path, capsys) -> None:
    model = str(DATA / "legacy_mlp_v1.zip")
    with pytest.raises(ValueError, match="team_decode: expected one of argmax, distinct"):
        make_policy("dqn", model=model, team_decode="joint")
    base = ["evaluate", SCENARIO, "--episodes", "1", "--out", str(tmp_path / "r.json")]
    for extra, message in [
        (["--policy", "dqn", "--model", model, "--set", "dqn.team_decode=joint"], "team_decode"),
        (["--policy", "dqn", "--model", model, "--set", "dqn.nonsense=1"], "no option 'nonsense'"),
        (["--policy", "generalist", "--set", "generalist.nonsense=1"], "no option 'nonsense'"),
    ]:
        assert main([*base, *extra]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and message in err and err.startswith("uavmulti: error:")
    assert not (tmp_path / "r.json").exists()


def test_a_model_decodes_as_its_training_run_did_unless_told(tmp_path: Path, capsys) -> None:
    """A model whose run recorded ``team_decode: distinct`` decodes so by default (three UAVs
    from one start never share a point); ``team_decode="argmax"`` still gives the plain argmax;
    a recorded value that is not a decoding is refused in one line naming the file."""
    legacy = DATA / "legacy_mlp_v1.zip"
    with zipfile.ZipFile(legacy) as z:
        config = json.loads(z.read("uavmulti.json"))["config"]
    model = _crafted(tmp_path, config={**config, "team_decode": "distinct"})
    env = CoverageParallelEnv(SCENARIO, n_uavs=3)
    own = make_policy("dqn", model=str(model))
    assert own.team_decode == "distinct" and own.describe()["team_decode"] == "distinct"
    res = run_episode(env, own, 0)
    assert all(len(set(p)) == 3 for p in res.trajectory[1:])
    told = run_episode(env, make_policy("dqn", model=str(model), team_decode="argmax"), 0)
    plain = run_episode(env, make_policy("dqn", model=str(legacy)), 0)
    assert told.trajectory == plain.trajectory
    bad = _crafted(tmp_path, "bad.zip", config={**config, "team_decode": "joint"})
    with pytest.raises(ValueError, match=r"bad\.zip: config\.team_decode: expected one of"):
        make_policy("dqn", model=str(bad))
