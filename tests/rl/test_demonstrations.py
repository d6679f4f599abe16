"""Demonstrations from the look-ahead planner (DQfD): the rows are the planner's episodes (its
actions, the env's observations, hand-checked n-step returns), collection is deterministic and
seeded apart from every other seed, the large-margin loss is the formula, pre-training learns the
planner's choices, and a vector env can hold copies of several team sizes."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
import torch as th

from uavmulti.envs.coverage import CoverageParallelEnv
from uavmulti.planners.lookahead import plan_team
from uavmulti.planners.planning import PlanningView
from uavmulti.policies.coordinated import CoordinatedPolicy
from uavmulti.policies.lookahead import LookaheadPolicy
from uavmulti.rl.config import copy_teams, preset, training_only
from uavmulti.rl.demonstrations import (
    DEMO_SEED_BASE,
    DEMO_SEED_BASE_LARGE,
    Demonstrations,
    _episode_rows,
    collect_demonstrations,
    demo_also_teams,
    demo_seed,
    demonstrations_for,
    joined,
)
from uavmulti.rl.precheck import check_config
from uavmulti.rl.train import build_model
from uavmulti.rl.training_run import resolve_run
from uavmulti.rl.vec_env import copies_of, make_vec_env
from uavmulti.scenario import load_scenario

SMALL = {"slots": 12, "obs": "demand"}


def _collect(**changes):
    args = dict(
        scenario="multi/k4_two_uavs",
        teams=[1, 2],
        episodes=2,
        seed=5,
        noise=0.5,
        overrides=SMALL,
        gamma=0.9,
        n_steps=2,
    )
    return collect_demonstrations(**{**args, **changes})


def test_rows_are_the_planners_episodes_with_the_envs_observations() -> None:
    demos = _collect()
    rows = 0
    for team in (1, 2):
        for e in range(2):
            env = CoverageParallelEnv("multi/k4_two_uavs", n_uavs=team, **SMALL)
            obs, _ = env.reset(seed=demo_seed(5, team, e))
            view = PlanningView(env)
            for _slot in range(12):
                agents = list(env.agents)
                planned = [p.actions[0] for p in plan_team(env, view, 2)]
                got = demos.expert[rows : rows + team].tolist()
                assert got == planned
                for k, a in enumerate(agents):
                    assert np.array_equal(demos.obs[rows + k], obs[a])
                acted = demos.actions[rows : rows + team]
                if e == 0:  # even episodes carry out the planner's actions
                    assert acted.tolist() == planned
                obs, *_ = env.step(dict(zip(agents, acted.tolist(), strict=True)))
                rows += team
    assert rows == len(demos) == 2 * 12 * (1 + 2)
    # the odd (noisy) episodes do carry out other actions somewhere
    assert (demos.actions != demos.expert).any()
    assert demos.episodes == 4


def _policy_episode(pol, scenario: str, team: int) -> tuple[list[int], int]:
    """The actions (slot-major) and distinct users of ``pol``'s episode on demonstration seed
    ``demo_seed(5, team, 0)``."""
    env = CoverageParallelEnv(scenario, n_uavs=team, **SMALL)
    seed = demo_seed(5, team, 0)
    obs, _ = env.reset(seed=seed)
    pol.reset(env, seed)
    actions = []
    while env.agents:
        act = pol.act(env, obs)
        actions += [act[a] for a in env.agents]
        obs, *_ = env.step(act)
    assert env.world is not None
    return actions, env.world.distinct_users


def test_clean_episodes_are_the_lookahead_policys_episodes() -> None:
    demos = _collect(teams=[2], noise=0.0, episodes=1)
    actions, users = _policy_episode(LookaheadPolicy(horizon=2), "multi/k4_two_uavs", 2)
    assert demos.actions.tolist() == actions == demos.expert.tolist()
    assert demos.users == users


def test_collection_is_deterministic() -> None:
    a, b = _collect(), _collect()
    for name in ("obs", "actions", "expert", "returns", "next_index", "discounts"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    other = _collect(seed=6)
    assert not np.array_equal(a.obs, other.obs)


def test_demonstration_seeds_are_apart_from_training_probes_and_evaluation() -> None:
    seeds = {demo_seed(s, k, e) for s in (0, 1) for k in (1, 4) for e in (0, 999_999)}
    assert len(seeds) == 8 and min(seeds) >= DEMO_SEED_BASE > 7_000_200
    assert demo_seed(0, 1, 999_999) < demo_seed(0, 2, 0) < demo_seed(1, 1, 0)


def test_n_step_returns_next_rows_and_discounts_by_hand() -> None:
    # one UAV, rewards 1, 2, 3, 4, γ = 0.5, n = 2
    ret, nxt, disc = _episode_rows(
        [np.zeros((1, 3))] * 4, [np.array([r]) for r in (1.0, 2.0, 3.0, 4.0)], 0.5, 2, 10
    )
    assert ret.tolist() == [2.0, 3.5, 5.0, 4.0]  # 1 + .5·2, 2 + .5·3, 3 + .5·4, 4
    assert nxt.tolist() == [12, 13, 12, 13]  # 2 slots later, or the row itself at the end
    assert disc.tolist() == [0.25, 0.25, 0.0, 0.0]
    # two UAVs: rows slot-major, each UAV its own return
    ret, nxt, disc = _episode_rows(
        [np.zeros((2, 3))] * 3, [np.array([1.0, 0.0]), np.array([0.0, 1.0]), np.array([1.0, 1.0])],
        0.5, 1, 0,
    )  # fmt: skip
    assert ret.tolist() == [1.0, 0.0, 0.0, 1.0, 1.0, 1.0]
    assert nxt.tolist() == [2, 3, 4, 5, 4, 5] and disc.tolist() == [0.5] * 4 + [0.0] * 2


def test_bad_collection_arguments_are_one_line() -> None:
    with pytest.raises(ValueError, match=r"^demo_noise: expected a value in \[0, 1\]"):
        _collect(noise=1.5)
    with pytest.raises(ValueError, match=r"^demo_episodes: expected a positive number"):
        _collect(episodes=0)
    with pytest.raises(ValueError, match=r"^lookahead.horizon"):
        _collect(horizon=9)


def test_bad_demonstration_settings_are_one_line() -> None:
    with pytest.raises(ValueError, match=r"^demo_noise: "):
        preset("default", demo_episodes=2, demo_noise=2.0)
    with pytest.raises(ValueError, match=r"^pretrain_steps: needs demonstrations"):
        preset("default", pretrain_steps=10)
    with pytest.raises(ValueError, match=r"^demo_batch: "):
        preset("default", demo_batch=0)
    with pytest.raises(ValueError, match=r"^demo_weight: "):
        preset("default", demo_weight=-1.0)


def _tiny_model(**changes):
    cfg = training_only(
        "generalist",
        scenario="paper/large_var_k4",
        overrides=SMALL,
        n_envs=1,
        buffer_size=500,
        device="cpu",
        **changes,
    )
    return build_model(cfg)


class _Fixed(th.nn.Module):
    def __init__(self, q: list[float]) -> None:
        super().__init__()
        self.q = th.tensor([q])
        self.w = th.nn.Parameter(th.zeros(()))

    def forward(self, obs: th.Tensor) -> th.Tensor:
        return self.q.expand(obs.shape[0], -1) + self.w


def test_the_demonstration_loss_is_td_plus_the_large_margin_term() -> None:
    model, venv = _tiny_model()
    f = model.observation_space.shape[0]
    demos = Demonstrations(
        obs=np.zeros((1, f), np.float32),
        actions=np.array([0]),
        expert=np.array([0]),
        returns=np.array([0.5], np.float32),
        next_index=np.array([0]),
        discounts=np.array([0.0], np.float32),
        episodes=1,
        users=0.0,
    )
    model.use_demonstrations(demos, batch=4, margin=0.8, weight=2.0)
    q = [1.0, 2.0] + [0.0] * 7
    model.q_net = model.q_net_target = _Fixed(q)
    # TD: Huber(1 − 0.5) = 0.125; margin: max(1, 2 + 0.8, 0.8, …) − 1 = 1.8; × weight 2
    assert float(model._demo_loss().detach()) == pytest.approx(2 * (0.125 + 1.8))
    # the planner's action already m above the rest: only the TD term, Huber(3 − 0.5) = 2.5 − 0.5
    model.q_net = model.q_net_target = _Fixed([3.0, 2.0] + [0.0] * 7)
    assert float(model._demo_loss().detach()) == pytest.approx(2 * (2.5 - 0.5))
    venv.close()


def test_pre_training_learns_the_planners_choices() -> None:
    demos = collect_demonstrations(
        "paper/large_var_k4", [1], 6, seed=1, noise=0.2, overrides=SMALL, gamma=0.95, n_steps=3
    )
    model, venv = _tiny_model()
    model.use_demonstrations(demos, batch=64, margin=0.8, weight=1.0)
    obs = th.as_tensor(demos.obs)

    def agreement() -> float:
        with th.no_grad():
            return float((model.q_net(obs).argmax(1).numpy() == demos.expert).mean())

    before = agreement()
    losses = model.pretrain(400, batch=64, target_every=100)
    after = agreement()
    assert len(losses) == 1 and after > 0.8 > before
    # the target net ends equal to the online net
    for a, b in zip(model.q_net.parameters(), model.q_net_target.parameters(), strict=True):
        assert th.equal(a, b)
    venv.close()


def test_demonstrations_are_never_stored_in_a_model_file(tmp_path) -> None:
    demos = _collect(teams=[1], episodes=1, noise=0.0, scenario="paper/large_var_k4")
    model, venv = _tiny_model()
    model.use_demonstrations(demos, batch=8, margin=0.8, weight=1.0)
    model.save(tmp_path / "m.zip")
    import zipfile

    data = zipfile.ZipFile(tmp_path / "m.zip").read("data").decode()
    assert "demo" not in data
    venv.close()


def test_a_vector_env_of_several_team_sizes() -> None:
    venv = make_vec_env("families/mixed", n_envs=4, seed=3, teams=[1, 2, 3, 4], monitor=False)
    assert venv.num_envs == 10
    copies = copies_of(venv)
    obs = venv.reset()
    assert obs.shape == (10, copies[0].observation_space("uav_0").shape[0])
    assert [c.env.n_uavs for c in copies] == [1, 2, 3, 4]
    for _ in range(30):
        obs, rew, dones, infos = venv.step(np.zeros(10, dtype=np.int64))
    assert obs.shape[0] == rew.shape[0] == 10
    venv.close()


def test_all_teams_on_a_family_and_on_a_scenario() -> None:
    cfg = preset("generalist", scenario="families/mixed", n_envs=6)
    assert copy_teams(cfg) == [1, 2, 3, 4, 1, 2]
    assert resolve_run(cfg).demo_teams == [1, 2, 3, 4]
    # n_uavs given, or a scenario of one team size: every copy has that team
    assert copy_teams(preset("generalist", scenario="families/mixed", n_uavs=2)) is None
    assert copy_teams(preset("generalist", scenario="multi/k4_two_uavs")) is None
    assert resolve_run(preset("generalist", scenario="multi/k4_two_uavs")).demo_teams == [2]


def test_dagger_rows_label_the_learners_states_with_the_planners_choice() -> None:
    """With an ``actor`` the learner flies (here: always action 2) and the planner labels the
    states it reaches; ``first_episode`` moves the episodes (and their seeds) on."""
    demos = collect_demonstrations(
        "multi/k4_two_uavs", [2], 1, seed=5, noise=0.0, overrides=SMALL, gamma=0.9, n_steps=2,
        actor=lambda obs, env: np.full(obs.shape[0], 2), first_episode=3,
    )  # fmt: skip
    assert (demos.actions == 2).all()
    env = CoverageParallelEnv("multi/k4_two_uavs", n_uavs=2, **SMALL)
    obs, _ = env.reset(seed=demo_seed(5, 2, 3))
    view = PlanningView(env)
    labels = []
    while env.agents:
        labels += [p.actions[0] for p in plan_team(env, view, 2)]
        obs, *_ = env.step(dict.fromkeys(env.agents, 2))
    assert demos.expert.tolist() == labels and (demos.expert != 2).any()
    assert np.isnan(demos.users)  # no episode of the planner's own


def test_joined_demonstrations_keep_their_next_rows() -> None:
    a, b = _collect(teams=[1], episodes=1), _collect(teams=[2], episodes=1)
    ab = joined(a, b)
    assert len(ab) == len(a) + len(b) and ab.episodes == 2
    assert np.array_equal(ab.obs[ab.next_index[len(a) :]], b.obs[b.next_index])
    assert np.array_equal(ab.obs[ab.next_index[: len(a)]], a.obs[a.next_index])


def test_dagger_needs_pre_training() -> None:
    with pytest.raises(ValueError, match=r"^dagger_rounds: needs pre-training"):
        preset("default", demo_episodes=2, dagger_rounds=1)


def test_dagger_noise_flips_the_learners_actions_not_the_planners() -> None:
    """In a noisy DAgger episode the actions carried out are the learner's, each replaced by a
    uniform draw with probability ``noise`` (the generator seeded by ``(seed, K)``): the
    planner's choices are labels only."""
    demos = collect_demonstrations(
        "multi/k4_two_uavs", [2], 1, seed=5, noise=0.5, overrides=SMALL, gamma=0.9, n_steps=2,
        actor=lambda obs, env: np.full(obs.shape[0], 2), first_episode=1,
    )  # fmt: skip
    rng = np.random.default_rng([5, 2])
    want = []
    for _slot in range(12):
        flip = rng.random(2) < 0.5
        draws = rng.integers(0, 9, size=2)
        want += np.where(flip, draws, 2).tolist()
    assert demos.actions.tolist() == want
    assert (demos.actions != demos.expert).any()


def test_seeds_of_large_teams_are_apart_and_small_teams_keep_theirs() -> None:
    assert demo_seed(0, 4, 7) == 1_004_000_007 and demo_seed(3, 9, 0) == 1_039_000_000
    seeds = {demo_seed(s, k, e) for s in (0, 1, 2) for k in range(1, 33) for e in (0, 999_999)}
    assert len(seeds) == 3 * 32 * 2  # no two (seed, team, episode) share a seed
    assert demo_seed(0, 10, 0) == DEMO_SEED_BASE_LARGE + 10_000_000 > demo_seed(99, 9, 999_999)


def test_coordinated_labels_are_the_coordinated_policys_episode() -> None:
    demos = _collect(teams=[4], noise=0.0, episodes=1, expert="coordinated",
                     scenario="families/mixed")  # fmt: skip
    actions, users = _policy_episode(CoordinatedPolicy(), "families/mixed", 4)
    assert demos.actions.tolist() == actions == demos.expert.tolist()
    assert demos.users == users
    # the look-ahead planner labels otherwise (on this episode)
    other = _collect(teams=[4], noise=0.0, episodes=1, scenario="families/mixed")
    assert other.expert.tolist() != actions
    with pytest.raises(ValueError, match=r"^demo_expert: expected one of lookahead, coordinated"):
        _collect(expert="oracle")
    with pytest.raises(ValueError, match=r"^demo_expert: "):
        preset("generalist", demo_expert="greedy")


def test_a_budget_in_transitions_stops_each_team_size_once_reached() -> None:
    # 12 slots: 12 rows an episode with 1 UAV, 24 with 2; 30 rows -> 3 and 2 episodes
    demos = _collect(episodes=10, transitions=30)
    assert demos.episodes == 3 + 2 and len(demos) == 3 * 12 + 2 * 24
    whole = _collect(episodes=3, teams=[1])
    assert np.array_equal(demos.obs[: 3 * 12], whole.obs)  # the same episodes, cut after
    assert _collect(episodes=2, transitions=10_000).episodes == 4  # at most ``episodes``
    with pytest.raises(ValueError, match=r"^demo_transitions: expected a number >= 0"):
        preset("default", demo_transitions=-1)


def test_copies_spread_over_a_wide_team_range_and_cycle_a_narrow_one() -> None:
    city = preset("generalist", scenario="families/city")
    assert copy_teams(city) == [4, 8, 12, 16, 20, 24, 28, 32]
    assert copy_teams(replace(city, n_envs=3)) == [4, 18, 32]
    assert copy_teams(replace(city, n_envs=1)) == [4]
    assert copy_teams(preset("generalist", scenario="families/mixed")) == [1, 2, 3, 4] * 2


def _also_config(**changes):
    base = dict(scenario="multi/k4_two_uavs", demo_episodes=2, demo_noise=0.5, seed=5,
                overrides={"slots": 12}, obs="demand", gamma=0.9, n_steps=2)  # fmt: skip
    return preset("default", **{**base, **changes})


def _same(a: Demonstrations, b: Demonstrations) -> bool:
    arrays = ("obs", "actions", "expert", "returns", "next_index", "discounts")
    return all(np.array_equal(getattr(a, n), getattr(b, n)) for n in arrays) and (
        a.episodes,
        a.users,
    ) == (b.episodes, b.users)


def test_demonstrations_also_on_other_worlds_are_their_own_collections_joined_after() -> None:
    cfg = _also_config(demo_also=["families/mixed", "paper/large_var_k4"])
    own = demonstrations_for(replace(cfg, demo_also=[]), [1, 2])
    mixed = demonstrations_for(replace(cfg, scenario="families/mixed", demo_also=[]), [1, 2, 3, 4])
    paper = demonstrations_for(replace(cfg, scenario="paper/large_var_k4", demo_also=[]), [1])
    assert own is not None and mixed is not None and paper is not None
    demos = demonstrations_for(cfg, [1, 2])
    assert demos is not None
    assert _same(demos, joined(joined(own, mixed), paper))
    assert demos.episodes == 2 * 2 + 2 * 4 + 2 and demos.users == own.users

    # a DAgger round: the learner flies every world, its episodes from round · demo_episodes on
    def actor(obs, env):
        return np.zeros(len(obs), dtype=np.int64)

    r1 = demonstrations_for(cfg, [1, 2], actor=actor, round_=1)
    p1 = demonstrations_for(
        replace(cfg, scenario="paper/large_var_k4", demo_also=[]), [1], actor=actor, round_=1
    )
    assert r1 is not None and p1 is not None
    tail = slice(len(r1) - len(p1), len(r1))
    assert np.array_equal(r1.obs[tail], p1.obs) and np.array_equal(r1.actions[tail], p1.actions)
    assert (p1.actions[:12] == 0).all()  # its first (noise-free) episode: the learner's actions
    assert not np.array_equal(p1.obs, paper.obs)  # other episodes than round 0's


def test_the_team_sizes_demonstrated_on_another_world() -> None:
    cfg = preset("generalist", scenario="families/city")
    assert demo_also_teams(cfg, load_scenario("families/city")) == [4, 8, 12, 16, 20, 24, 28, 32]
    assert demo_also_teams(cfg, load_scenario("families/mixed")) == [1, 2, 3, 4]
    assert demo_also_teams(cfg, load_scenario("families/paper_like")) == [1]
    assert demo_also_teams(cfg, load_scenario("multi/k8_four_uavs")) == [4]
    assert demo_also_teams(replace(cfg, n_envs=3), load_scenario("families/city")) == [4, 18, 32]


def test_demonstrations_on_other_worlds_are_checked_in_one_line() -> None:
    for bad in ("families/mixed", [""], [3]):
        with pytest.raises(ValueError, match=r"^demo_also: expected a list of scenario or family"):
            _also_config(demo_also=bad)
    with pytest.raises(
        ValueError, match=r"^demo_also: needs demonstrations \(demo_episodes > 0\)$"
    ):
        _also_config(demo_also=["paper/mobile_k4"], demo_episodes=0)
    with pytest.raises(ValueError, match=r"^demo_also_probes: expected a number >= 0, got -1$"):
        _also_config(demo_also_probes=-1)
    with pytest.raises(
        ValueError, match=r"^demo_also_probes: needs worlds to probe \(demo_also\)$"
    ):
        check_config(_also_config(demo_also_probes=2))
    with pytest.raises(ValueError, match=r"^demo_also: nope/x: no such scenario file") as err:
        check_config(_also_config(demo_also=["nope/x"]))
    assert "\n" not in str(err.value)
    # the 4 km lattice's `demand` vector is longer than the 1 km one's
    with pytest.raises(
        ValueError, match=r"^demo_also: city/corners_4km_k8 gives observations of shape \(\d+,\)"
    ):
        check_config(_also_config(demo_also=["city/corners_4km_k8"]))
    # `demand` on a family whose lattice varies: the family's own one-line refusal, named
    with pytest.raises(ValueError, match=r"^demo_also: .*city\.yaml.*observation\.mode: 'demand'"):
        check_config(_also_config(demo_also=["families/city"]))
    # one shape on every world: accepted
    cfg = _also_config(demo_also=["city/corners_4km_k8", "families/city"], obs="demand_pyramid")
    assert check_config(cfg).demo_also == ["city/corners_4km_k8", "families/city"]
