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
