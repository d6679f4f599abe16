"""benchmarks/city.py's measure of how a team moved, on hand-worked trajectories."""

from __future__ import annotations

import runpy
from pathlib import Path

import pytest

BENCH = Path(__file__).resolve().parents[1] / "benchmarks" / "city.py"


def test_how_it_moved_by_hand():
    how = runpy.run_path(str(BENCH))["how_it_moved"]
    # two UAVs from one node: uav_0 goes E, W (back), W; uav_1 goes N, N, stays
    traj = [
        [(4, 4), (4, 4)],
        [(6, 4), (4, 6)],
        [(4, 4), (4, 8)],
        [(2, 4), (4, 8)],
    ]
    points, back = how(traj)
    assert points == pytest.approx((2 + 2 + 2) / 3)
    # moves after the first: uav_0 W (undoes E: back), W (no); uav_1 N (no), stay (no)
    assert back == pytest.approx(1 / 4)
    # a team that never splits and goes back and forth every slot
    together = [[(0, 0)] * 3, [(2, 0)] * 3, [(0, 0)] * 3, [(2, 0)] * 3]
    assert how(together) == (1.0, 1.0)
    # staying is never a reversal, even after a move; one slot: nothing to undo
    assert how([[(0, 0)], [(0, 2)], [(0, 2)], [(0, 2)]]) == (1.0, 0.0)
    assert how([[(0, 0)], [(0, 2)]]) == (1.0, 0.0)


def test_each_team_decoding_of_the_model_is_its_own_row(capsys) -> None:
    ns = runpy.run_path(str(BENCH))
    model = str(Path(__file__).resolve().parent / "data" / "legacy_mlp_v1.zip")
    args = ns["parse_args"](["--policies", "coordinated", "--model", model])
    assert args.policies == ["coordinated", "dqn"]
    base = ["--policies", "", "--model", model, "--team-decode"]
    assert ns["parse_args"]([*base, "argmax,distinct"]).policies == ["dqn", "dqn-distinct"]
    with pytest.raises(SystemExit):
        ns["parse_args"]([*base, "joint"])
    assert "--team-decode: expected some of argmax, distinct" in capsys.readouterr().err


def test_no_back_runs_each_decoding_once_more_with_the_rule(monkeypatch) -> None:
    ns = runpy.run_path(str(BENCH))
    model = str(Path(__file__).resolve().parent / "data" / "legacy_mlp_v1.zip")
    args = ns["parse_args"](["--policies", "", "--model", model, "--team-decode",
                             "argmax,distinct", "--no-back", "--worlds", "paper/mobile_k4"])  # fmt: skip
    assert args.policies == ["dqn", "dqn-distinct", "dqn-no-back", "dqn-distinct-no-back"]
    seen: list[tuple[str, dict]] = []

    def fake_evaluate(scenario, policy, policy_kwargs, **_):
        seen.append((policy, policy_kwargs))
        raise ValueError("not run here")

    run_one = ns["run_one"]
    monkeypatch.setitem(run_one.__globals__, "evaluate", fake_evaluate)
    for row in args.policies:
        assert run_one("paper/mobile_k4", row, args) is None
    assert [(p, k["team_decode"], k["no_back"]) for p, k in seen] == [
        ("dqn", "argmax", False),
        ("dqn", "distinct", False),
        ("dqn", "argmax", True),
        ("dqn", "distinct", True),
    ]


def test_some_of_the_held_out_worlds_and_worlds_with_the_paper_refused(capsys) -> None:
    ns = runpy.run_path(str(BENCH))
    args = ns["parse_args"](["--held-out", "--worlds", "held-out/k8, held-out/k32"])
    assert args.worlds == ["held-out/k8", "held-out/k32"]
    assert len(ns["parse_args"](["--held-out"]).worlds) == 4
    for bad in (["--held-out", "--worlds", "city/corners_4km_k8"], ["--paper", "--held-out"]):
        with pytest.raises(SystemExit):
            ns["parse_args"](bad)
    err = capsys.readouterr().err
    assert "--worlds with --held-out: expected some of held-out/k8" in err
    assert "--paper: not with --worlds or --held-out" in err
