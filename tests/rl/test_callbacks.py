"""Training callbacks without a fixed T: probes run each env to the end of its own episode."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import torch
from stable_baselines3.dqn.policies import QNetwork
from torch import nn

from uavmulti.envs.coverage import CoverageParallelEnv
from uavmulti.rl.callbacks import probe_policy
from uavmulti.rl.networks import policy_kwargs_for


def _q_net(seed: int = 0) -> QNetwork:
    torch.manual_seed(seed)
    space = gym.spaces.Box(0, 1, (10, 5), np.float32)
    pkw = policy_kwargs_for("mlp", space)
    extractor = pkw["features_extractor_class"](space)
    return QNetwork(
        space,
        gym.spaces.Discrete(9),
        features_extractor=extractor,
        features_dim=extractor.features_dim,
        net_arch=pkw["net_arch"],
        activation_fn=nn.ReLU,
    )


def test_probe_envs_of_different_lengths_each_run_to_their_end() -> None:
    q = _q_net()
    envs = [
        CoverageParallelEnv("paper/large_var_k4", slots=5),
        CoverageParallelEnv("paper/large_var_k4", slots=12),
        CoverageParallelEnv("paper/small_var_k4", slots=8, users__count=40),
    ]
    seeds = [3, 4, 5]
    got = probe_policy(q, envs, seeds)
    assert [len(env.world.trajectory) - 1 for env in envs] == [5, 12, 8]
    assert all(not env.agents for env in envs)
    # the same as probing each env alone (the batch only groups the forward passes)
    alone = [probe_policy(q, [env], [s]) for env, s in zip(envs, seeds, strict=True)]
    users = [a["distinct_users"] for a in alone]
    assert got["distinct_users"] == np.mean(users)
    # Pr(U = N) against each episode's own N
    full = [u == env.n_users for u, env in zip(users, envs, strict=True)]
    assert got["p_all_users"] == np.mean(full)


def test_a_decoded_probe_is_the_team_decoding_slot_by_slot() -> None:
    """``team_decode="distinct"``: every env's UAVs decode their rows together — the probe's
    users are those of each env flown alone with :class:`TeamDecoding`, and three UAVs from one
    start never share a point; ``argmax`` probes as before."""
    from uavmulti.rl.greedy import TeamDecoding, q_values

    q = _q_net(1)
    envs = [CoverageParallelEnv("paper/large_var_k4", n_uavs=3, slots=10) for _ in range(2)]
    seeds = [7, 8]
    got = probe_policy(q, envs, seeds, team_decode="distinct")
    users = []
    for s in seeds:
        env = CoverageParallelEnv("paper/large_var_k4", n_uavs=3, slots=10)
        obs, _ = env.reset(seed=s)
        decoding = TeamDecoding("distinct")
        while env.agents:
            agents = list(env.agents)
            rows = q_values(q, np.stack([obs[a] for a in agents]), "cpu")
            acts = decoding.actions(rows, env, agents)
            obs = env.step(dict(zip(agents, acts.tolist(), strict=True)))[0]
        assert all(len(set(p)) == 3 for p in env.world.trajectory[1:])
        users.append(env.world.distinct_users)
    assert got["distinct_users"] == np.mean(users)
    plain = probe_policy(q, envs, seeds)
    assert plain == probe_policy(q, envs, seeds, team_decode="argmax")


def test_the_probe_reports_the_mean_share_of_each_episode_s_users() -> None:
    q = _q_net(2)
    envs = [
        CoverageParallelEnv("paper/large_var_k4", slots=6),
        CoverageParallelEnv("paper/small_var_k4", slots=6, users__count=40),
    ]
    got = probe_policy(q, envs, [1, 2])
    shares = [env.world.distinct_users / env.n_users for env in envs]
    assert got["users_share"] == np.mean(shares)
    assert envs[0].n_users != envs[1].n_users


def test_a_probe_is_better_by_the_figure_the_run_names() -> None:
    from uavmulti.rl.callbacks import better_probe

    small_world_well = {"distinct_users": 270.0, "users_share": 0.9}
    big_world_less = {"distinct_users": 1500.0, "users_share": 0.6}
    assert better_probe(big_world_less, small_world_well, "users")
    assert not better_probe(big_world_less, small_world_well, "share")
    assert better_probe(small_world_well, big_world_less, "share")
    # the start's best (no figure yet) is beaten by any probe; a tie keeps the earlier one
    assert better_probe(small_world_well, {"distinct_users": float("-inf")}, "share")
    assert not better_probe(small_world_well, dict(small_world_well), "share")
