"""The DAgger rounds' learner (:mod:`uavmulti.rl.pretraining`): it flies as the run decodes."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import torch

from uavmulti.envs.coverage import CoverageParallelEnv
from uavmulti.planners.planning import PlanningView
from uavmulti.rl.greedy import greedy_actions
from uavmulti.rl.pretraining import _actor


def _same_q_for_everyone(obs: torch.Tensor) -> torch.Tensor:
    """Every UAV prefers action 1, then 2, ... (a network that cannot tell them apart)."""
    return torch.arange(9, 0, -1, dtype=torch.float32).roll(1).expand(obs.shape[0], 9)


def test_the_learner_of_a_dagger_round_decodes_as_the_run_says() -> None:
    model = SimpleNamespace(q_net=_same_q_for_everyone, device="cpu")
    env = CoverageParallelEnv("paper/large_var_k4", n_uavs=3)
    obs, _ = env.reset(seed=0)
    stacked = np.stack([obs[a] for a in env.agents])
    plain = _actor(model, "argmax")(stacked, env)
    assert plain.tolist() == greedy_actions(model.q_net, stacked, "cpu").tolist() == [1, 1, 1]
    decoded = _actor(model, "distinct")(stacked, env)
    view = PlanningView(env)
    states = view.states()
    destinations = {int(view.moves[s, a]) for s, a in zip(states, decoded, strict=True)}
    assert len(destinations) == 3
