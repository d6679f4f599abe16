"""What a new user trips over on the command line: option names in type errors, a seed checked
before anything is made, a closed pipe, a family's team sizes, counted nouns."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from uavmulti.cli import app as cli
from uavmulti.cli.arg_types import check_team_size
from uavmulti.cli.errors import CLIError
from uavmulti.cli.text import describe_scenario
from uavmulti.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[2]


def _one_line(err: str) -> str:
    err = err.strip()
    assert "Traceback" not in err and len(err.splitlines()) == 1, err
    assert err.startswith("uavmulti: error: "), err
    return err


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["evaluate", "paper/small_var_k4", "--policy", "greedy", "--seed", "-5"],
         "evaluate: --seed: expected a non-negative integer, got -5"),
        (["evaluate", "paper/small_var_k4", "--policy", "greedy", "--seed", "x"],
         "evaluate: --seed: expected a non-negative integer, got 'x'"),
        (["render", "paper/small_var_k4", "--policy", "greedy", "--seed", "-1"],
         "render: --seed: expected a non-negative integer, got -1"),
        (["evaluate", "paper/small_var_k4", "--policy", "greedy", "--episodes", "0"],
         "evaluate: --episodes: expected a positive integer, got 0"),
        (["evaluate", "paper/small_var_k4", "--policy", "nope"], "evaluate: --policy: invalid choice"),
    ],
)  # fmt: skip
def test_every_argument_type_error_names_its_option(tmp_path, capsys, argv, needle):
    assert cli.main([*argv, "--out", str(tmp_path / "r.json")]) == 2
    err = _one_line(capsys.readouterr().err)
    assert needle in err, err
    assert not (tmp_path / "r.json").exists()


@pytest.mark.parametrize(
    ("flag", "value", "needle"),
    [
        ("--seed", "-1", "train: --seed: expected a non-negative integer, got -1"),
        ("--eval-seed", "-3", "train: --eval-seed: expected a non-negative integer, got -3"),
        ("--episodes", "0", "train: --episodes: expected a positive integer, got 0"),
        ("--timesteps", "-9", "train: --timesteps: expected a positive integer, got -9"),
        ("--lr", "0", "train: --lr: expected a positive number, got '0'"),
        ("--demo-episodes", "-2", "train: --demo-episodes: expected a non-negative integer"),
    ],
)
def test_a_bad_training_argument_is_refused_before_the_run_folder_exists(
    tmp_path, capsys, flag, value, needle
):
    run = tmp_path / "run"
    assert cli.main(["train", "paper/small_var_k4", flag, value, "--out", str(run)]) == 2
    assert needle in _one_line(capsys.readouterr().err)
    assert not run.exists()


@pytest.mark.slow
def test_a_closed_pipe_ends_quietly():
    read, write = os.pipe()
    os.close(read)  # `| head -1` that has already gone away: every write to stdout fails
    try:
        proc = subprocess.run(
            [sys.executable, "-m", "uavmulti", "validate", "--list"],
            stdout=write,
            stderr=subprocess.PIPE,
            cwd=ROOT,
            timeout=60,
        )
    finally:
        os.close(write)
    assert proc.stderr.decode() == ""
    assert proc.returncode == cli.EXIT_BROKEN_PIPE


def test_a_family_refuses_a_team_size_it_never_draws(tmp_path, capsys):
    out = tmp_path / "r.json"
    argv = ["evaluate", "families/mixed", "--policy", "greedy", "--episodes", "1"]
    assert cli.main([*argv, "--n-uavs", "9", "--out", str(out)]) == 2
    err = _one_line(capsys.readouterr().err)
    assert "--n-uavs 9" in err and "families/mixed draws 1–4 UAVs" in err
    assert not out.exists()
    assert cli.main([*argv, "--n-uavs", "4", "--no-progress", "--out", str(out)]) == 0
    assert (
        "greedy on families/mixed: 4 UAVs per episode, 1 episode (seed 0)"
        in capsys.readouterr().out
    )
    # a family widened by --set takes the wider range
    wide = ["--set", "family__uavs=[1,9]", "--n-uavs", "9", "--no-progress"]
    assert cli.main([*argv, *wide, "--out", str(out)]) == 0
    # one scenario takes any team size, as before
    one = ["evaluate", "paper/small_var_k4", "--policy", "greedy", "--episodes", "1"]
    assert cli.main([*one, "--n-uavs", "9", "--no-progress", "--out", str(out)]) == 0


def test_the_team_size_check_reads_the_family_distribution():
    fam = load_scenario("families/teams")  # 2–4 UAVs
    for k in (2, 3, 4):
        check_team_size(fam, k)
    for k in (1, 5):
        with pytest.raises(CLIError, match=rf"^--n-uavs {k}: the scenario family families/teams"):
            check_team_size(fam, k)
    check_team_size(fam, None)
    check_team_size(load_scenario("paper/small_var_k4"), 40)  # a scenario: any N >= 1
    choice = fam.replace(family__uavs={"choice": [1, 3]})
    check_team_size(choice, 3)
    with pytest.raises(CLIError, match=r"draws \{1, 3\} UAVs"):
        check_team_size(choice, 2)


def test_train_refuses_a_team_size_the_family_never_draws(tmp_path, capsys):
    run = tmp_path / "run"
    assert cli.main(["train", "families/mixed", "--n-uavs", "5", "--out", str(run)]) == 2
    assert "--n-uavs 5: the scenario family families/mixed draws 1–4 UAVs" in _one_line(
        capsys.readouterr().err
    )
    assert not run.exists()


def test_set_n_uavs_points_to_the_flag(tmp_path, capsys):
    argv = ["evaluate", "paper/small_var_k4", "--policy", "greedy", "--set", "n_uavs=3"]
    assert cli.main([*argv, "--out", str(tmp_path / "r.json")]) == 2
    assert "--set n_uavs: give the team size with --n-uavs K" in _one_line(capsys.readouterr().err)


def test_counted_nouns_are_singular_for_one():
    one = load_scenario("paper/small_var_k4").replace(
        users__clusters=[{"weight": 1.0, "mean": [500, 500], "std": 10}], n_users=1, slots=1
    )
    line = describe_scenario(one)
    assert "1 UAV, 1 user, 1 cluster, 1 slot, " in line, line
    many = describe_scenario(load_scenario("multi/k4_two_uavs"))
    assert ": 2 UAVs, 100 users, 4 clusters, " in many, many


def test_a_family_summary_counts_in_the_singular_for_one():
    one = load_scenario("families/wide").replace(family__clusters__count=1, n_users=1)
    assert ": a scenario family: 1 cluster (" in one.summary()
    assert ", 1 user, 1 UAV, 67 slots, " in one.summary()
    assert ", 1–4 UAVs, 20–67 slots, " in load_scenario("families/mixed").summary()
