"""The planners' view of an episode: its move array is the lattice's move table, its coverage is
the episode's own (the all-pairs test, for stationary, moving and jittering users alike), and the
bitset packing round-trips."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from uavmulti.envs.coverage import CoverageParallelEnv
from uavmulti.lattice import move_table
from uavmulti.planners.planning import (
    PlanningView,
    int_of_words,
    move_targets,
    unpack_users,
    words_of,
    words_of_many,
)
from uavmulti.sim.bitsets import bools_of
from uavmulti.sim.coverage import EpisodeCoverage

JITTER = {"users__mobility": {"speed": 1.0, "direction": 0.3, "jitter_std": 4.0}}


@pytest.mark.parametrize("n", [2, 6, 20])
def test_move_targets_is_the_lattice_move_table(n):
    got = move_targets(n)
    assert got.shape == (n1 := (n + 1) ** 2, 9) and got.dtype == np.int64
    assert got.tolist() == [list(row) for row in move_table(n).target]
    assert not got.flags.writeable and got.min() >= 0 and got.max() < n1


@given(bits=st.lists(st.integers(0, 2**150 - 1), min_size=1, max_size=5))
def test_bitset_packing_round_trips(bits):
    n, w = 150, 3
    packed = words_of_many(bits, w)
    assert packed.shape == (len(bits), w) and packed.dtype == np.uint64
    for row, b in zip(packed, bits, strict=True):
        np.testing.assert_array_equal(row, words_of(b, w))
        assert int_of_words(row) == b
        np.testing.assert_array_equal(unpack_users(row, n), bools_of(b, n))


@given(
    seed=st.integers(0, 2**31 - 1),
    name=st.sampled_from(["paper/large_var_k4", "paper/mobile_k4", "multi/k8_four_uavs"]),
    jitter=st.booleans(),
    t=st.integers(0, 20),
)
def test_view_is_the_all_pairs_coverage_test(seed, name, jitter, t):
    env = CoverageParallelEnv(name, **(JITTER if jitter else {}))
    env.reset(seed=seed)
    view = PlanningView(env)
    nodes = range(env.lattice.n_nodes)
    want = env.world.coverage.uncached().nodes(nodes, t)  # coverage() on that slot's users
    got = view.cov(t)
    assert got.shape == (env.lattice.n_nodes, view.words)
    assert [int_of_words(row) for row in got] == want
    assert any(want)
    np.testing.assert_array_equal(view.users(t), env.users_at(t))


def test_view_reads_the_episodes_coverage():
    # swap in the coverage of a larger radius: the planner sees what the env's world says
    env = CoverageParallelEnv("paper/large_var_k4")
    env.reset(seed=3)
    w = env.world
    nodes = range(env.lattice.n_nodes)
    own = w.coverage.nodes(nodes, 1)
    w.coverage = EpisodeCoverage(env.lattice, 300.0, w.slots, w.xy0, w.velocity, w.jitter_cum)
    got = [int_of_words(row) for row in PlanningView(env).cov(1)]
    assert got == w.coverage.nodes(nodes, 1) and got != own


def test_view_follows_its_episode_on_moving_users():
    env = CoverageParallelEnv("paper/mobile_k4")
    env.reset(seed=5)
    view = PlanningView(env)
    nodes = [env.lattice.node(10, 10), env.lattice.node(3, 7), env.lattice.node(20, 0)]
    for t in (1, 30, 67):
        want = env.cover_bits([divmod(p, env.lattice.n + 1) for p in nodes], t)
        assert [int_of_words(view.cov(t)[p]) for p in nodes] == want
    assert view.matches(env)
    env.reset(seed=6)
    assert not view.matches(env)


def test_view_needs_an_episode():
    with pytest.raises(RuntimeError, match="reset"):
        PlanningView(CoverageParallelEnv("paper/large_var_k4"))
