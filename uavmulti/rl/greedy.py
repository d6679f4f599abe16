"""The greedy action of a Q-network: :func:`greedy_actions`, the one place it is computed, and
its team decoding, :func:`distinct_actions`.

Training's ε-greedy steps act through :func:`greedy_actions`, and training's probes, the DAgger
rounds' learner and the ``dqn`` policy through :class:`TeamDecoding` below, whose ``argmax`` is
the same rule: one forward pass over a batch of observations (one row per UAV), no gradients,
the argmax over the actions (ties: the lowest action index, torch's argmax); with action masks
(1 = legal), the argmax over the legal actions.

:func:`distinct_actions` decodes the same Q-values for a team that may not send two UAVs to one
hover point in a slot (the ``dqn`` policy's ``team_decode="distinct"``): the UAVs choose in
turn, the most decided first (the widest gap between its best and its second-best Q-value; ties
by UAV order), each its best legal action whose destination no UAV before it has taken; a UAV
left with none takes its argmax. A UAV alone, or a team whose argmax destinations are already
distinct, acts exactly as :func:`greedy_actions` says. :class:`TeamDecoding` applies one of
:data:`TEAM_DECODES` to the UAVs of one env, slot after slot: the ``dqn`` policy, training's
probes and the DAgger rounds' learner (a run's ``team_decode``) all decode through it.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from ..lattice import MOVE_CODE

if TYPE_CHECKING:
    import torch

    from ..envs.coverage import CoverageParallelEnv

__all__ = [
    "TEAM_DECODES",
    "TeamDecoding",
    "back_actions",
    "check_team_decode",
    "distinct_actions",
    "greedy_actions",
    "q_values",
    "without_back",
]

#: How a team's actions are read from its Q-values: ``argmax`` (each UAV its own) or
#: ``distinct`` (:func:`distinct_actions`).
TEAM_DECODES = ("argmax", "distinct")


def check_team_decode(name: Any, field: str = "team_decode") -> str:
    """``name`` if it is one of :data:`TEAM_DECODES`, else a one-line ValueError naming
    ``field``."""
    if name not in TEAM_DECODES:
        raise ValueError(f"{field}: expected one of {', '.join(TEAM_DECODES)}, got {name!r}")
    return str(name)


def q_values(
    q_net: Any, observations: np.ndarray, device: Any, masks: np.ndarray | None = None
) -> torch.Tensor:
    """The Q-values of each row of ``observations`` (float32 on ``device``), no gradients;
    with ``masks`` (rows of 0/1, one per observation), −inf where a row's mask is 0."""
    import torch  # here, not at import: the policies and the CLI's planners start without torch

    with torch.no_grad():
        q = q_net(torch.as_tensor(observations, dtype=torch.float32, device=device))
        if masks is not None:
            legal = torch.as_tensor(np.asarray(masks) != 0, device=q.device)
            q = q.masked_fill(~legal, float("-inf"))
    return q


def greedy_actions(
    q_net: Any, observations: np.ndarray, device: Any, masks: np.ndarray | None = None
) -> np.ndarray:
    """The argmax-Q action of each row of ``observations`` (float32 on ``device``) as int64;
    with ``masks`` (rows of 0/1, one per observation), the argmax over each row's 1s."""
    return _argmax(q_values(q_net, observations, device, masks))


def _argmax(q: torch.Tensor) -> np.ndarray:
    """Each row's argmax (ties: the lowest index) as int64 on the CPU."""
    return q.argmax(dim=1).cpu().numpy()


def distinct_actions(q: np.ndarray, states: np.ndarray, moves: np.ndarray) -> np.ndarray:
    """The team decoding of the module docstring: ``q`` (UAVs × actions, −inf for an illegal
    action), ``states`` each UAV's state now, ``moves[state, action]`` the state an action
    leads to; the actions as int64, one per UAV."""
    q = np.asarray(q, dtype=np.float64)
    n = q.shape[0]
    prefs = np.argsort(-q, axis=1, kind="stable")  # best first; ties: the lowest index
    if q.shape[1] > 1:
        top = np.take_along_axis(q, prefs[:, :2], axis=1)
        with np.errstate(invalid="ignore"):  # −inf − −inf: a UAV with no legal action
            gap = np.nan_to_num(top[:, 0] - top[:, 1], nan=0.0, posinf=np.inf)
    else:
        gap = np.zeros(n)
    order = np.argsort(-gap, kind="stable")
    taken: set[int] = set()
    acts = prefs[:, 0].astype(np.int64)
    for i in order:
        dest_of = moves[int(states[i])]
        for a in prefs[i]:
            if not np.isfinite(q[i, a]):
                break  # the rest are illegal too
            if int(dest_of[a]) not in taken:
                acts[i] = a
                break
        taken.add(int(dest_of[acts[i]]))
    return acts


def back_actions(trajectory: list[list[tuple[int, int]]], rows: list[int]) -> np.ndarray:
    """For UAV ``rows[i]`` of an episode's ``trajectory`` (start, then each slot's hover
    points): the action that would undo its last move, back to the hover point it left in the
    last slot; −1 where it did not move then (a stay, a refused move, or no slot yet)."""
    if len(trajectory) < 2:
        return np.full(len(rows), -1, dtype=np.int64)
    d = np.asarray(trajectory[-2], dtype=np.int64)[rows] - np.asarray(trajectory[-1])[rows]
    entry = np.where((np.abs(d) <= 2).all(axis=1), (d[:, 0] + 2) * 5 + d[:, 1] + 2, 12)
    code = MOVE_CODE[entry]  # entry 12: (0, 0), beyond one move too
    return np.where(code > 0, code, -1)  # 0: a stay, or no action's displacement


def without_back(q: torch.Tensor, back: np.ndarray) -> torch.Tensor:
    """``q`` with −inf at each row's ``back`` action (−1: none), where the row keeps another
    finite action (the ``no_back`` decoding: a UAV never undoes its last move)."""
    import torch

    rows = torch.as_tensor(np.flatnonzero(back >= 0), dtype=torch.long)
    rows = rows[(q[rows] > float("-inf")).sum(dim=1) > 1]
    q = q.clone()
    q[rows, torch.as_tensor(back, dtype=torch.long)[rows]] = float("-inf")
    return q


class TeamDecoding:
    """The actions of one env's UAVs from their Q-values, by ``mode`` (:data:`TEAM_DECODES`).

    ``argmax`` is :func:`greedy_actions`' rule, the same numbers; ``distinct`` with two or more
    UAVs is :func:`distinct_actions` on the UAVs' current states and the episode's move rule (a
    :class:`~uavmulti.planners.planning.PlanningView`, built once per episode). ``no_back``:
    first, no UAV may take the move that undoes its last one (:func:`back_actions`,
    :func:`without_back`): a network that rates two hover points alike cannot then fly back and
    forth between them for the rest of an episode."""

    def __init__(self, mode: str = "argmax", no_back: bool = False) -> None:
        self.mode = check_team_decode(mode)
        self.no_back = bool(no_back)
        self._view: Any = None

    def actions(self, q: torch.Tensor, env: CoverageParallelEnv, agents: list[str]) -> np.ndarray:
        """The actions (int64) of ``agents`` (live UAVs of ``env``, in the order of ``q``'s
        rows) from ``q`` (as :func:`q_values` gives them)."""
        index = {a: i for i, a in enumerate(env.possible_agents)}
        rows = [index[a] for a in agents]
        if self.no_back and env.world is not None:
            q = without_back(q, back_actions(env.world.trajectory, rows))
        if self.mode == "argmax" or len(agents) < 2:
            return _argmax(q)
        from ..planners.planning import PlanningView

        if self._view is None or not self._view.matches(env):
            self._view = PlanningView(env)
        states = np.asarray(self._view.states(), dtype=np.int64)[rows]
        return distinct_actions(q.cpu().numpy(), states, self._view.moves)
