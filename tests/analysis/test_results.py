"""The results file (uavmulti.analysis.results): building, summarising, reading, checking."""

from __future__ import annotations

import copy
import json
import math

import pytest

from uavmulti.analysis.evaluation import evaluate
from uavmulti.analysis.metrics import mean_ci95
from uavmulti.analysis.results import (
    FORMAT_INLINE,
    build_results,
    check_results,
    load_results,
    summarize,
)
from uavmulti.io import to_jsonable


@pytest.fixture(scope="module")
def result():
    return evaluate("paper/large_var_k4", "greedy", episodes=6, seed=3, overrides={"slots": 15})


def _plain(r):
    return {k: v for k, v in copy.deepcopy(r).items() if not k.startswith("_")}


def test_summarize_by_hand():
    per = {
        "distinct_users": [3, 5, 5, 0],
        "avg_delay": [2.0, None, 4.0, math.nan],
        "fairness": [0.2, 0.4, 0.6, 0.0],
    }
    s = summarize(per, n_users=5)
    assert s["distinct_users_mean"] == 3.25
    assert (s["avg_delay_mean"], s["avg_delay_ci95"]) == mean_ci95([2.0, 4.0])
    assert s["avg_delay_undefined"] == 2
    assert s["p_all_users"] == 0.5
    assert (s["fairness_mean"], s["fairness_ci95"]) == mean_ci95(per["fairness"])
    assert "gap_ratio_mean" not in s and "oracle_proved_fraction" not in s
    s = summarize({**per, "gap_ratio": [1.0, 0.5, 1.0, 1.0], "oracle_optimal": [1, 0, 1, 1]}, 5)
    assert s["gap_ratio_mean"] == 0.875 and s["oracle_proved_fraction"] == 0.75


def test_build_results_layout():
    per = {
        "seed": [0, 1],
        "distinct_users": [1, 0],
        "avg_delay": [2.0, math.nan],
        "fairness": [1, 0],
    }
    r = build_results(
        scenario="s", policy="p", policy_info={}, n_uavs=1, n_users=4, slots=9, seed=0,
        per_episode=per, overrides={"slots": 9},
    )  # fmt: skip
    assert list(r) == [
        "format", "uavmulti_version", "scenario", "policy", "policy_info", "n_uavs", "n_users",
        "slots", "episodes", "seed", "per_episode", "summary", "overrides",
    ]  # fmt: skip
    assert r["format"] == FORMAT_INLINE and r["episodes"] == 2
    assert r["per_episode"]["avg_delay"] == [2.0, None]  # JSON has no NaN
    assert per["avg_delay"][1] != per["avg_delay"][1]  # the caller's lists are left alone
    assert "overrides" not in build_results(**{**_kw(per), "overrides": None})


def _kw(per):
    return dict(scenario="s", policy="p", policy_info={}, n_uavs=1, n_users=4, slots=9, seed=0,
                per_episode=per)  # fmt: skip


def test_summary_of_a_file_is_summarize_of_its_episodes(result):
    on_disk = json.loads(json.dumps(to_jsonable(result)))
    again = summarize(on_disk["per_episode"], on_disk["n_users"])
    assert to_jsonable(again) == on_disk["summary"]  # bit for bit


def test_load_results_errors_name_file_and_field(result, tmp_path):
    p = tmp_path / "bad.json"
    r = _plain(result)
    del r["per_episode"]["fairness"]
    p.write_text(json.dumps(r))
    with pytest.raises(ValueError, match=r"bad\.json: missing field 'per_episode\.fairness'"):
        load_results(p)
    r = _plain(result)
    r["per_episode"]["avg_delay"] = r["per_episode"]["avg_delay"][:2]
    p.write_text(json.dumps(r))
    with pytest.raises(ValueError, match="avg_delay: expected a list of 6"):
        load_results(p)
    p.write_text("{")
    with pytest.raises(ValueError, match="not a JSON results file"):
        load_results(p)
    p.write_text("[1]")
    with pytest.raises(ValueError, match="expected a JSON object"):
        load_results(p)
    with pytest.raises(FileNotFoundError, match="nope.json"):
        load_results(tmp_path / "nope.json")


@pytest.mark.parametrize("field", ["fairness", "avg_delay", "gap_ratio"])
def test_non_numeric_values_are_refused_naming_the_field(result, tmp_path, field):
    r = _plain(result)
    r["per_episode"][field] = ["x"] * 6
    p = tmp_path / "bad.json"
    p.write_text(json.dumps(r))
    with pytest.raises(ValueError, match=rf"bad\.json: per_episode\.{field}: expected numbers"):
        load_results(p)


def test_load_results_round_trip(result, tmp_path):
    p = tmp_path / "r.json"
    p.write_text(json.dumps(result))
    loaded = load_results(p)
    assert (
        loaded["_path"] == str(p)
        and loaded["per_episode"] == json.loads(json.dumps(result))["per_episode"]
    )


def test_n_users_falls_back_to_the_bundled_scenario(result):
    r = {k: v for k, v in _plain(result).items() if k != "n_users"}
    assert check_results(r)["n_users"] == 100
    r["scenario"] = "not/bundled"
    with pytest.raises(ValueError, match="n_users"):
        check_results(r)


@pytest.mark.parametrize("field", ["avg_delay", "fairness", "coverage_curve"])
def test_a_per_episode_list_of_the_wrong_length_is_refused(field: str) -> None:
    res = copy.deepcopy(to_jsonable(evaluate("paper/large_var_k4", "greedy", episodes=2)))
    res["per_episode"][field] = res["per_episode"][field][:1]
    with pytest.raises(ValueError, match=rf"per_episode\.{field}: expected a list of 2 values"):
        check_results(res)
