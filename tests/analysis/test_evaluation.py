"""Evaluation: the results file, seeds seed + i, determinism bit for bit."""

from __future__ import annotations

import json
import math

import pytest
from conftest import point_scenario

from uavmulti.analysis.evaluation import evaluate, run_episode
from uavmulti.envs.coverage import CoverageParallelEnv
from uavmulti.policies import make_policy
from uavmulti.sim.metrics import avg_delay, first_cover_counts


def test_results_have_the_documented_keys_and_equal_length_lists(tmp_path):
    out = tmp_path / "r.json"
    res = evaluate(
        "multi/k4_two_uavs", "greedy", episodes=4, seed=7, out=out, overrides={"slots": 15}
    )
    on_disk = json.loads(out.read_text())
    assert on_disk == json.loads(json.dumps(res))  # what is returned is what is written
    for key in ("scenario", "policy", "n_uavs", "episodes", "seed", "per_episode", "summary"):
        assert key in on_disk
    assert (on_disk["scenario"], on_disk["policy"], on_disk["n_uavs"]) == (
        "multi/k4_two_uavs",
        "greedy",
        2,
    )
    assert (on_disk["episodes"], on_disk["seed"], on_disk["slots"]) == (4, 7, 15)
    per = on_disk["per_episode"]
    for key in (
        "seed",
        "distinct_users",
        "avg_delay",
        "fairness",
        "total_reward",
        "coverage_curve",
        "trajectory",
    ):
        assert len(per[key]) == 4, key
    assert per["seed"] == [7, 8, 9, 10]
    for curve, du, traj in zip(
        per["coverage_curve"], per["distinct_users"], per["trajectory"], strict=True
    ):
        assert len(curve) == 15 and curve[-1] == du and curve == sorted(curve)
        assert len(traj) == 16 and all(len(step) == 2 for step in traj)  # start + 15 slots, 2 UAVs
    s = on_disk["summary"]
    for key in (
        "distinct_users_mean",
        "distinct_users_ci95",
        "avg_delay_mean",
        "avg_delay_undefined",
        "fairness_mean",
        "p_all_users",
    ):
        assert key in s
    assert s["distinct_users_mean"] == pytest.approx(sum(per["distinct_users"]) / 4)


def test_episode_i_uses_seed_plus_i():
    r3 = evaluate("paper/large_var_k4", "greedy", episodes=3, seed=11)
    r5 = evaluate("paper/large_var_k4", "greedy", episodes=5, seed=11)
    for key, values in r3["per_episode"].items():
        assert r5["per_episode"][key][:3] == values, key
    # and episode i is run_episode with seed + i on a fresh env
    env = CoverageParallelEnv("paper/large_var_k4")
    res = run_episode(env, make_policy("greedy"), 13)
    assert res.distinct_users == r5["per_episode"]["distinct_users"][2]
    assert res.coverage_curve == r5["per_episode"]["coverage_curve"][2]


def test_results_file_is_deterministic(tmp_path):
    a, b = tmp_path / "a.json", tmp_path / "b.json"
    for out in (a, b):
        evaluate("paper/mobile_k4", "greedy", episodes=3, seed=2, out=out)
    assert a.read_bytes() == b.read_bytes()
    c = tmp_path / "c.json"
    evaluate(
        "multi/mobile_k4_three_uavs", "random", episodes=3, seed=2, out=c, overrides={"slots": 10}
    )
    d = tmp_path / "d.json"
    evaluate(
        "multi/mobile_k4_three_uavs", "random", episodes=3, seed=2, out=d, overrides={"slots": 10}
    )
    assert c.read_bytes() == d.read_bytes()


def test_policies_meet_the_same_users():
    env_a = CoverageParallelEnv("paper/large_var_k4")
    env_b = CoverageParallelEnv("paper/large_var_k4")
    run_episode(env_a, make_policy("greedy"), 5)
    run_episode(env_b, make_policy("random"), 5)
    assert (env_a.world.xy0 == env_b.world.xy0).all()


def test_episode_metrics_match_the_state():
    env = CoverageParallelEnv("paper/mobile_k4")
    res = run_episode(env, make_policy("greedy"), 0)
    st = env.world
    assert res.distinct_users == st.tally.covered.bit_count() == res.coverage_curve[-1]
    assert res.avg_delay == pytest.approx(avg_delay(first_cover_counts(st.newly)))
    first = st.first_slot()
    covered = first[first > 0]
    assert res.avg_delay == pytest.approx(covered.mean())  # D = mean first-coverage slot
    assert res.fairness == pytest.approx(st.tally.jain)


def test_avg_delay_null_when_nobody_is_covered(tmp_path):
    # users on a corner point, 2 slots from the centre: nobody can be reached
    scn = point_scenario([(1.0, (0.0, 0.0))], uavs={"slots": 2})
    out = tmp_path / "r.json"
    res = evaluate(scn, "greedy", episodes=3, seed=0, out=out)
    per = json.loads(out.read_text())["per_episode"]
    assert per["avg_delay"] == [None, None, None]
    assert per["distinct_users"] == [0, 0, 0]
    assert res["summary"]["avg_delay_undefined"] == 3
    assert res["summary"]["avg_delay_mean"] is None or math.isnan(res["summary"]["avg_delay_mean"])


def test_evaluate_rejects_bad_arguments():
    with pytest.raises(ValueError, match="episodes"):
        evaluate("paper/large_var_k4", "greedy", episodes=0)
    with pytest.raises(ValueError, match="unknown policy"):
        evaluate("paper/large_var_k4", "nope", episodes=1)


def test_a_run_removes_the_temporaries_a_killed_run_into_the_same_file_left(tmp_path):
    out = tmp_path / "r.json"
    stale = [tmp_path / ".r.episodes.jsonl.0123abcd.tmp", tmp_path / ".r.json.89abcdef.tmp"]
    others = [tmp_path / ".other.episodes.jsonl.0123abcd.tmp", tmp_path / ".r.json.0123abcd.tmpx"]
    for p in stale + others:
        p.write_text('{"seed": 0}\n')
    evaluate("paper/large_var_k4", "greedy", episodes=1, out=out, overrides={"slots": 5})
    assert out.is_file() and not any(p.exists() for p in stale)
    assert all(p.exists() for p in others)  # another target's, or not a temporary's name


@pytest.mark.slow
def test_after_a_sigkill_the_next_run_leaves_no_temporary(tmp_path):
    import os
    import signal
    import subprocess
    import sys
    import time

    out = tmp_path / "r.json"
    code = (
        "from uavmulti.analysis.evaluation import evaluate\n"
        f"evaluate('paper/large_var_k4', 'greedy', episodes=100000, out={str(out)!r})\n"
    )
    proc = subprocess.Popen([sys.executable, "-c", code], env=os.environ.copy())
    try:
        deadline = time.monotonic() + 60
        while not list(tmp_path.glob(".r.episodes.jsonl.*.tmp")) and time.monotonic() < deadline:
            time.sleep(0.1)
        time.sleep(0.3)
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait()
    left = list(tmp_path.glob(".r.*.tmp"))
    assert left and not out.exists()  # what the killed run left
    evaluate("paper/large_var_k4", "greedy", episodes=2, out=out, overrides={"slots": 5})
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r.episodes.jsonl", "r.json"]


@pytest.mark.parametrize(
    ("best", "bound", "achieved", "ratio", "ratio_lb"),
    [
        (4, 5, 2, 0.5, 0.4),
        (1, 1, 0, 0.0, 0.0),  # the oracle covers one user, the policy none
        (1, 2, 1, 1.0, 0.5),
        (0, 0, 0, 1.0, 1.0),  # nobody can be covered: both ratios are 1 by definition
    ],
)
def test_gap_fields_by_hand(monkeypatch, best, bound, achieved, ratio, ratio_lb):
    import types

    import uavmulti.policies.oracle as oracle_mod
    from uavmulti.analysis.evaluation import _gap_fields

    sol = types.SimpleNamespace(
        distinct_users=best, upper_bound=bound, optimal=best == bound, method="beam/lp"
    )
    monkeypatch.setattr(oracle_mod, "solve_episode", lambda env, **kw: sol)
    got = _gap_fields(CoverageParallelEnv(point_scenario()), 0, achieved, None)
    assert got == {
        "oracle_distinct_users": best,
        "oracle_upper_bound": bound,
        "oracle_optimal": best == bound,
        "gap": best - achieved,
        "gap_ratio": ratio,
        "gap_ratio_lb": ratio_lb,
        "bound_gap": bound - achieved,
        "bound_method": "lp",
    }
