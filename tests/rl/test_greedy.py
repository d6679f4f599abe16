"""``rl/greedy.py``: the argmax of a Q-network and the team decoding that sends no two UAVs to
one hover point (hand-worked cases, then properties over random Q-values and move tables)."""

from __future__ import annotations

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from uavmulti.rl.greedy import distinct_actions

# 3 states on a ring; action 0 stays, 1 steps forward, 2 steps back
RING = np.array([[0, 1, 2], [1, 2, 0], [2, 0, 1]])


def test_the_most_decided_uav_chooses_first() -> None:
    # both at state 0 and both best on action 1; UAV 1 is the more decided (gap 4 against 1),
    # so it keeps action 1 and UAV 0 takes its second best, action 2
    q = np.array([[0.0, 5.0, 4.0], [0.0, 5.0, 1.0]])
    assert distinct_actions(q, np.array([0, 0]), RING).tolist() == [2, 1]
    # equal gaps: the UAV order decides
    q = np.array([[0.0, 5.0, 4.0], [0.0, 5.0, 4.0]])
    assert distinct_actions(q, np.array([0, 0]), RING).tolist() == [1, 2]


def test_another_action_to_a_free_point_is_not_a_change() -> None:
    # UAV 0 at state 0 goes to 1 (action 1); UAV 1 at state 2 also reaches 1 (its action 2) and
    # would rather: it takes its next best, staying at 2 (action 0) over going to 0 (action 1)
    q = np.array([[0.0, 9.0, 1.0], [2.0, 1.0, 3.0]])
    assert distinct_actions(q, np.array([0, 2]), RING).tolist() == [1, 0]


def test_illegal_actions_are_never_taken_and_a_uav_with_no_free_point_takes_its_argmax() -> None:
    inf = -np.inf
    # both at 0; UAV 0 has one legal action (so the widest gap), to 1; UAV 1 would go to 1 too,
    # its other legal action is to stay, and its action 2 is illegal even though 2 is free
    q = np.array([[inf, 1.0, inf], [0.0, 5.0, inf]])
    assert distinct_actions(q, np.array([0, 0]), RING).tolist() == [1, 0]
    # a UAV whose every legal destination is taken keeps its argmax
    q = np.array([[0.0, inf, inf], [0.0, inf, inf]])
    assert distinct_actions(q, np.array([0, 0]), RING).tolist() == [0, 0]


def test_one_uav_takes_its_argmax() -> None:
    q = np.array([[0.5, 0.5, 0.1]])
    assert distinct_actions(q, np.array([2]), RING).tolist() == [0]  # ties: the lowest index


@st.composite
def _teams(draw: st.DrawFn) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    n_states = draw(st.integers(2, 12))
    n_actions = draw(st.integers(2, 6))
    n = draw(st.integers(1, 6))
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    moves = rng.integers(0, n_states, (n_states, n_actions))
    q = rng.choice([0.0, 0.5, 1.0, 2.0], size=(n, n_actions)) + rng.normal(0, 1, (n, n_actions))
    q[rng.random((n, n_actions)) < 0.2] = -np.inf
    q[np.arange(n), rng.integers(0, n_actions, n)] = 1.0  # every UAV has a legal action
    states = rng.integers(0, n_states, n)
    return q, states, moves


@given(_teams())
def test_each_uav_takes_its_best_action_to_a_point_not_taken_before_it(team) -> None:
    """Against the definition, UAV by UAV: in the order of the gaps (widest first, ties by
    index), a UAV's action is legal, and every action it prefers leads to a point an earlier
    UAV took; if all of them do, it is its argmax."""
    q, states, moves = team
    acts = distinct_actions(q, states, moves)
    s = np.sort(q, axis=1)[:, ::-1]
    with np.errstate(invalid="ignore"):
        gap = np.nan_to_num(s[:, 0] - s[:, 1], nan=0.0, posinf=np.inf)
    order = sorted(range(len(q)), key=lambda i: (-gap[i], i))
    taken: set[int] = set()
    for i in order:
        a = int(acts[i])
        assert np.isfinite(q[i, a])
        better = [
            b for b in range(q.shape[1]) if q[i, b] > q[i, a] or (q[i, b] == q[i, a] and b < a)
        ]
        if int(moves[states[i], a]) in taken:  # no free point: its argmax
            assert a == int(np.argmax(q[i]))
            assert all(
                int(moves[states[i], b]) in taken for b in range(q.shape[1]) if np.isfinite(q[i, b])
            )
        else:
            assert all(int(moves[states[i], b]) in taken for b in better if np.isfinite(q[i, b]))
        taken.add(int(moves[states[i], a]))


@given(_teams())
def test_distinct_argmax_destinations_are_kept(team) -> None:
    q, states, moves = team
    argmax = np.argmax(q, axis=1)
    dest = moves[states, argmax]
    if len(set(dest.tolist())) == len(dest):
        assert distinct_actions(q, states, moves).tolist() == argmax.tolist()


@given(_teams())
def test_enough_free_points_make_every_destination_distinct(team) -> None:
    q, states, moves = team
    legal = [
        {int(moves[states[i], a]) for a in range(q.shape[1]) if np.isfinite(q[i, a])}
        for i in range(len(q))
    ]
    acts = distinct_actions(q, states, moves)
    dest = moves[states, acts].tolist()
    if all(len(d) >= len(q) for d in legal):  # pigeonhole: a free point is always left
        assert len(set(dest)) == len(dest)


def test_the_team_decoding_s_argmax_is_greedy_actions_and_a_bad_mode_is_one_line() -> None:
    import pytest
    import torch

    from uavmulti.envs.coverage import CoverageParallelEnv
    from uavmulti.rl.greedy import TeamDecoding, check_team_decode, greedy_actions

    env = CoverageParallelEnv("paper/large_var_k4", n_uavs=3)
    env.reset(seed=0)
    q = torch.tensor([[0.0, 2.0, 1.0] + [0.0] * 6, [0.0, 2.0, 1.0] + [0.0] * 6, [3.0] + [0.0] * 8])
    net = lambda x: q  # noqa: E731 - the "network" gives fixed Q-values
    agents = list(env.agents)
    got = TeamDecoding("argmax").actions(q, env, agents)
    assert got.tolist() == greedy_actions(net, np.zeros((3, 1)), "cpu").tolist() == [1, 1, 0]
    # decoded: the two UAVs that want action 1 (one node, one destination) split
    decoded = TeamDecoding("distinct").actions(q, env, agents)
    assert decoded[2] == 0 and sorted(decoded[:2].tolist()) == [1, 2]
    with pytest.raises(
        ValueError, match="^team_decode: expected one of argmax, distinct, got 'x'$"
    ):
        check_team_decode("x")


def test_the_back_action_undoes_the_last_move_by_hand() -> None:
    from uavmulti.lattice import MOVES
    from uavmulti.rl.greedy import back_actions

    start = [(4, 4), (4, 4), (6, 6)]
    after = [(4, 6), (5, 5), (6, 6)]  # north (0, +2), north-east (+1, +1), a stay
    got = back_actions([start, after], [0, 1, 2])
    assert [tuple(MOVES[a]) for a in got[:2]] == [(0, -2), (-1, -1)] and got[2] == -1
    assert back_actions([start], [0, 1]).tolist() == [-1, -1]  # no slot yet
    assert back_actions([start, after], [2, 0]).tolist() == [-1, got[0]]  # rows in any order


def test_without_back_forbids_the_back_action_unless_it_is_the_only_legal_one() -> None:
    import torch

    from uavmulti.rl.greedy import without_back

    inf = float("-inf")
    q = torch.tensor([[1.0, 5.0, 2.0], [1.0, 5.0, 2.0], [inf, 5.0, inf], [1.0, 5.0, 2.0]])
    got = without_back(q, np.array([1, 0, 1, -1]))
    assert got.argmax(dim=1).tolist() == [2, 1, 1, 1]
    assert got[0, 1] == inf and got[1, 0] == inf and got[2, 1] == 5.0  # the last legal one kept
    assert q[0, 1] == 5.0  # a copy: the Q-values given are left as they were


@given(st.integers(0, 2**31 - 1), st.sampled_from(["argmax", "distinct"]))
def test_a_team_decoded_without_back_never_undoes_a_move(seed: int, mode: str) -> None:
    import torch

    from uavmulti.envs.coverage import CoverageParallelEnv
    from uavmulti.rl.greedy import TeamDecoding

    env = CoverageParallelEnv("multi/k8_four_uavs", slots=12)
    env.reset(seed=seed % 1000)
    gen = torch.Generator().manual_seed(seed)
    decoding = TeamDecoding(mode, no_back=True)
    while env.agents:
        agents = list(env.agents)
        q = torch.rand((len(agents), 9), generator=gen)
        q[:, 0] = -1.0  # never a stay: every UAV moves, so each slot has a move to undo
        env.step(dict(zip(agents, decoding.actions(q, env, agents).tolist(), strict=True)))
    assert env.world is not None
    path = env.world.trajectory
    for a, b, c in zip(path, path[1:], path[2:], strict=False):
        for (ax, ay), (bx, by), (cx, cy) in zip(a, b, c, strict=True):
            assert not ((cx, cy) == (ax, ay) != (bx, by)), "a UAV flew back where it came from"
