"""Cells: the product in file order, readable deterministic ids, evaluation seeds per seed."""

from __future__ import annotations

from pathlib import Path

import pytest

from uavmulti.experiments.cells import expand
from uavmulti.experiments.spec import load_sweep


def _sweep(tmp_path: Path, text: str):
    p = tmp_path / "s.yaml"
    p.write_text(text, encoding="utf-8")
    return load_sweep(p)


def test_product_order_and_ids(tmp_path: Path) -> None:
    sweep = _sweep(
        tmp_path,
        "name: p\nscenarios: [paper/large_var_k4, paper/mobile_k4]\nn_uavs: [1, 2]\n"
        "seeds: [0, 3]\npolicies: [greedy, {policy: lookahead, label: la2, options: {horizon: 2}}]\n"
        "evaluate: {episodes: 5, seed: 100}\n",
    )
    cells = expand(sweep)
    assert len(cells) == 2 * 2 * 2 * 2
    assert cells[0].id == "paper-large_var_k4__k1__greedy__s0"
    assert cells[1].id == "paper-large_var_k4__k1__greedy__s3"
    assert cells[2].id == "paper-large_var_k4__k1__la2__s0"
    assert cells[4].id == "paper-large_var_k4__k2__greedy__s0"
    assert cells[-1].id == "paper-mobile_k4__k2__la2__s3"
    assert len({c.id for c in cells}) == len(cells)
    assert [c.id for c in expand(sweep)] == [c.id for c in cells]  # deterministic
    assert cells[2].options == {"horizon": 2}
    # evaluation episodes: evaluate.seed + seed × episodes, the same for every policy of a seed
    assert {c.eval_seed for c in cells if c.seed == 0} == {100}
    assert {c.eval_seed for c in cells if c.seed == 3} == {115}


def test_default_team_size_and_policy_restricted_to_scenarios(tmp_path: Path) -> None:
    sweep = _sweep(
        tmp_path,
        "name: p\nscenarios: [paper/large_var_k4, multi/k4_two_uavs]\nseeds: [1]\n"
        "policies: [greedy, {policy: random, scenarios: [multi/k4_two_uavs]}]\n",
    )
    ids = [c.id for c in expand(sweep)]
    assert ids == [
        "paper-large_var_k4__k1__greedy__s1",
        "multi-k4_two_uavs__k2__greedy__s1",
        "multi-k4_two_uavs__k2__random__s1",
    ]
    assert all(c.n_uavs_given is None for c in expand(sweep))


def test_trained_dqn_label(tmp_path: Path) -> None:
    sweep = _sweep(
        tmp_path,
        "name: p\nscenarios: [paper/mobile_k4]\nseeds: [0]\npolicies:\n"
        "  - {policy: dqn, train: {episodes: 3}}\n  - {policy: dqn, train: {preset: paper}}\n"
        "  - {policy: dqn, train: {net: rnn, episodes: 3}}\n",
    )
    assert [p.label for p in sweep.policies] == ["dqn-default", "dqn-paper", "dqn-default-rnn"]


def test_every_learner_gets_its_own_label_cells_and_training(tmp_path: Path) -> None:
    from uavmulti.experiments.cells import train_config

    pytest.importorskip("benchmarl")  # qmix's extra
    sweep = _sweep(
        tmp_path,
        "name: p\nscenarios: [multi/k4_two_uavs]\nseeds: [0, 1]\npolicies:\n"
        "  - {policy: dqn, train: {timesteps: 400}}\n"
        "  - {policy: learned, algo: ppo, train: {timesteps: 400, ppo_epochs: 2}}\n"
        "  - {policy: learned, algo: maskable_ppo, train: {timesteps: 400}}\n"
        "  - {policy: learned, algo: qmix, train: {timesteps: 400, lr: 0.001}}\n"
        "  - {policy: learned, algo: dqn, label: dqn-learned, train: {timesteps: 400}}\n"
        "  - {policy: learned, algo: ppo, label: ppo-net, train: {net: cnn, timesteps: 400}}\n",
    )
    labels = [p.label for p in sweep.policies]
    assert labels == [
        "dqn-default",
        "ppo-default",
        "maskable_ppo-default",
        "qmix-default",
        "dqn-learned",
        "ppo-net",
    ]
    cells = expand(sweep)
    assert len({c.id for c in cells}) == len(cells) == 12
    assert cells[2].id == "multi-k4_two_uavs__k2__ppo-default__s0"
    by_label = {c.label: c for c in cells if c.seed == 1}
    # the DQN's cell as it always was (no algo: older sweeps keep their cell definitions)
    assert by_label["dqn-default"].policy == "dqn"
    assert by_label["dqn-default"].train == {"timesteps": 400}
    assert by_label["ppo-default"].policy == "learned"
    assert by_label["ppo-default"].train == {"timesteps": 400, "ppo_epochs": 2, "algo": "ppo"}
    for label, algo in [("ppo-default", "ppo"), ("qmix-default", "qmix"), ("dqn-learned", "dqn")]:
        cfg = train_config(by_label[label], tmp_path / "run")
        assert (cfg.algo, cfg.timesteps, cfg.seed, cfg.threads) == (algo, 400, 1, 1)
    assert train_config(by_label["qmix-default"], tmp_path).lr == 0.001


def test_gpu_request_only_for_cells_that_ask(tmp_path: Path) -> None:
    from uavmulti.experiments.cells import wants_gpu

    sweep = _sweep(
        tmp_path,
        "name: p\nscenarios: [paper/mobile_k4]\nseeds: [0]\npolicies:\n  - greedy\n"
        "  - {policy: dqn, train: {episodes: 3}}\n"
        "  - {policy: dqn, label: gpu, train: {episodes: 3, device: cuda}}\n"
        "  - {policy: dqn, label: any, train: {episodes: 3}, options: {device: auto}}\n",
    )
    assert [wants_gpu(c) for c in expand(sweep)] == [None, None, "cuda", "auto"]


def test_a_family_cell_counts_every_episode_against_its_own_users(tmp_path: Path) -> None:
    # a family draws N per episode: Pr(U = N) and the table's row must use each episode's own N
    from uavmulti.analysis.evaluation import evaluate
    from uavmulti.experiments.celldata import load_cell_data
    from uavmulti.experiments.store import cell_dir
    from uavmulti.experiments.table import cell_row

    sweep = _sweep(
        tmp_path,
        "name: f\nscenarios: [families/mixed]\nn_uavs: [2]\nseeds: [0]\npolicies: [lookahead]\n"
        "evaluate: {episodes: 6, seed: 40}\n",
    )
    (cell,) = expand(sweep)
    folder = cell_dir(tmp_path / "out", cell.id)
    folder.mkdir(parents=True)
    res = evaluate(
        "families/mixed", "lookahead", episodes=6, seed=40, n_uavs=2, out=folder / "results.json"
    )
    (folder / "cell.json").write_text("{}", encoding="utf-8")
    per = res["per_episode"]
    by_hand = sum(u == n for u, n in zip(per["distinct_users"], per["n_users"], strict=True)) / 6
    assert len(set(per["n_users"])) > 1  # the episodes really drew different N
    data = load_cell_data(tmp_path / "out", cell)
    assert data.p_all == by_hand
    assert data.n_users == max(per["n_users"])
    row = cell_row(tmp_path / "out", cell)
    assert row["p_all_users"] == by_hand
    assert row["n_uavs"] == 2
