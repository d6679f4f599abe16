"""The results file (uavmulti.analysis.results): building, summarising, reading, checking."""

from __future__ import annotations

import copy
import json
import math

import pytest
from family_fixture import FAMILY, family_per

from uavmulti.analysis.evaluation import evaluate
from uavmulti.analysis.metrics import mean_ci95
from uavmulti.analysis.results import (
    FORMAT_INLINE,
    build_results,
    build_streamed_results,
    check_results,
    load_results,
    sizes_text,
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


def test_summarize_a_family_each_episode_against_its_own_n():
    """Two episodes of a family, N = 40 and N = 100: the first covers all of its 40, the second
    50 of its 100. Pr(U = N) = 1/2 (against the last draw's N = 100 it would read 0, against
    the first's 40 it would count the 50 as 'all'); the covered share is 1 and 1/2."""
    per = {
        "n_users": [40, 100],
        "distinct_users": [40, 50],
        "avg_delay": [3.0, 5.0],
        "fairness": [1.0, 0.5],
    }
    s = summarize(per)
    assert s["p_all_users"] == 0.5
    assert s["covered_fraction_mean"] == 0.75
    assert (s["covered_fraction_mean"], s["covered_fraction_ci95"]) == mean_ci95([1.0, 0.5])
    assert summarize(per, n_users=100) == s  # the episodes' own N come first
    plain = {k: v for k, v in per.items() if k != "n_users"}
    assert "covered_fraction_mean" not in summarize(plain, 40)
    with pytest.raises(ValueError, match="n_users"):
        summarize(plain)


def test_a_family_results_file_by_hand_is_built_and_read():
    per = family_per()
    r = build_results(scenario="fam", policy="p", policy_info={}, family=FAMILY, seed=0,
                      per_episode=per)  # fmt: skip
    assert list(r) == [
        "format", "uavmulti_version", "scenario", "policy", "policy_info", "family",
        "episodes", "seed", "per_episode", "summary",
    ]  # fmt: skip
    assert r["summary"]["p_all_users"] == 0.5 and r["summary"]["covered_fraction_mean"] == 0.75
    on_disk = json.loads(json.dumps(to_jsonable(r)))
    checked = check_results(on_disk, "fam.json")
    assert "n_users" not in checked and checked["family"] == FAMILY
    assert sizes_text(checked, "n_users") == "40–100" and sizes_text(checked, "n_uavs") == "1–2"
    # the second episode covers 50 of its 100: fine; 41 of the first one's 40 is not
    on_disk["per_episode"]["distinct_users"] = [41, 50]
    with pytest.raises(ValueError, match=r"own N \(episode 1: N = 40\)"):
        check_results(on_disk, "fam.json")


def test_a_streamed_family_file_counts_users_up_to_the_familys_largest_n():
    per = family_per()
    r = build_streamed_results(scenario="fam", policy="p", policy_info={}, family=FAMILY, seed=0,
                               episodes_file="f.episodes.jsonl", columns=per)  # fmt: skip
    assert r["distinct_users_counts"] == [0] * 40 + [1] + [0] * 9 + [1] + [0] * 50
    assert (
        r["summary"]
        == build_results(
            scenario="fam", policy="p", policy_info={}, family=FAMILY, seed=0, per_episode=per
        )["summary"]
    )


def test_the_evaluate_table_of_a_family_gives_ranges_and_its_own_n():
    """What ``evaluate`` prints (uavmulti.cli.text) reads the sizes through sizes_text."""
    from uavmulti.cli.text import results_table

    r = build_results(scenario="fam", policy="p", policy_info={}, family=FAMILY, seed=0,
                      per_episode=family_per())  # fmt: skip
    text = results_table(r)
    assert "p on fam: 1–2 UAVs per episode, 2 episodes (seeds 0..1)" in text
    assert "of 40–100 (each episode's own N)" in text
    assert "Pr(U = N)        0.500" in text and "covered U / N    0.750 ± " in text


@pytest.mark.parametrize("field", ["avg_delay", "fairness", "coverage_curve"])
def test_a_per_episode_list_of_the_wrong_length_is_refused(field: str) -> None:
    res = copy.deepcopy(to_jsonable(evaluate("paper/large_var_k4", "greedy", episodes=2)))
    res["per_episode"][field] = res["per_episode"][field][:1]
    with pytest.raises(ValueError, match=rf"per_episode\.{field}: expected a list of 2 values"):
        check_results(res)
