"""Training a generalist ends with one table over the bundled scenarios in its report (a full
run, or one asked with --bundled-table); a small try leaves it out."""

from __future__ import annotations

import pytest

import uavmulti.scenario
from uavmulti.cli import app as cli


@pytest.mark.slow
def test_a_generalist_report_has_the_table_across_scenarios(tmp_path, monkeypatch):
    # two scenarios stand for the bundled ones, to keep the test short
    monkeypatch.setattr(
        uavmulti.scenario,
        "bundled_scenarios",
        lambda: ["paper/large_var_k4", "multi/k4_two_uavs", "city/a2g_3km_k12"],
    )
    run = tmp_path / "gen"
    argv = ["train", "families/mixed", "--preset", "generalist", "--n-uavs", "1"]
    argv += ["--timesteps", "600", "--eval-episodes", "2", "--out", str(run), "--no-progress"]
    argv += ["--demo-episodes", "2", "--pretrain-steps", "10", "--bundled-table"]
    assert cli.main(argv) == 0
    report = (run / "report.md").read_text()
    assert "## Every bundled scenario" in report
    for name in ("paper/large_var_k4", "multi/k4_two_uavs"):
        assert f"| {name} | dqn (informed) |" in report
    assert "city/" not in report  # outside the family the model was trained on: left out
    assert "lookahead h=2" in report and "greedy-seq" in report
    assert (run / "across" / "across.csv").is_file() and (
        run / "across" / "across_users.png"
    ).is_file()


@pytest.mark.slow  # fast in practice, but it calls train_run
def test_training_on_a_family_with_varying_teams_needs_one_team_size(tmp_path):
    from uavmulti.rl.config import preset
    from uavmulti.rl.train import train_run

    cfg = preset("default", scenario="families/mixed", timesteps=300, out=str(tmp_path / "r"))
    with pytest.raises(ValueError, match=r"^n_uavs: the family 'families/mixed' draws 1–4 UAVs"):
        train_run(cfg)
    assert not (tmp_path / "r").exists()


def test_the_cli_trains_a_family_with_its_smallest_team_and_says_so(capsys):
    from uavmulti.cli.train_args import TrainArgs, config_from_args
    from uavmulti.rl.config import copy_teams

    cfg = config_from_args(TrainArgs(scenario="families/mixed", preset="default"))
    assert cfg.n_uavs == 1
    assert (
        "note: families/mixed draws 1–4 UAVs per episode; training with 1"
        in capsys.readouterr().err
    )
    fixed = config_from_args(TrainArgs(scenario="families/mixed", preset="generalist", n_uavs=3))
    assert fixed.n_uavs == 3 and capsys.readouterr().err == "" and copy_teams(fixed) is None
    # the generalist trains every team size of the family at once (all_teams): no note
    every = config_from_args(TrainArgs(scenario="families/mixed", preset="generalist"))
    assert every.n_uavs is None and capsys.readouterr().err == ""
    assert copy_teams(every) == [1, 2, 3, 4, 1, 2, 3, 4]


@pytest.mark.parametrize(
    ("flags", "expected"),
    [
        (["--demo-episodes", "2", "--timesteps", "2000"], False),  # a tiny try
        (["--demo-episodes", "2", "--timesteps", "2000", "--bundled-table"], True),
        ([], True),  # the preset's full budget
        (["--no-bundled-table"], False),
    ],
)
def test_the_bundled_table_only_for_a_full_run_unless_asked(tmp_path, monkeypatch, flags, expected):
    from uavmulti.analysis import report
    from uavmulti.cli import train_args
    from uavmulti.rl.train import TrainOutcome

    called: list[str] = []

    def trained(cfg):
        return TrainOutcome(tmp_path, "finished", cfg, train_wall_s=1.0)

    monkeypatch.setattr(train_args, "train_run", trained)
    monkeypatch.setattr(report, "plot_learning_curve", lambda *a, **k: None)
    monkeypatch.setattr(report, "evaluate_and_report", lambda *a, **k: called.append("report"))
    monkeypatch.setattr(train_args, "_report_across", lambda *a: called.append("table"))
    argv = ["train", "families/mixed", "--preset", "generalist", "--out", str(tmp_path), *flags]
    assert cli.main(argv) == 0
    assert called == (["report", "table"] if expected else ["report"])
