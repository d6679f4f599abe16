"""Training from the command line: one dataclass of arguments and one way to a TrainConfig for
``uavmulti train`` and the ``train/`` scripts, flags that depend on nothing installed, exit
statuses, and resuming a finished run."""

from __future__ import annotations

import argparse
import importlib.util
import json
import subprocess
import sys
import types
from dataclasses import fields
from pathlib import Path

import pytest

from uavmulti.cli.app import main
from uavmulti.cli.dataclass_cli import field_docs, parse_dataclass
from uavmulti.cli.train_args import TrainArgs, add_train_arguments, config_from_args
from uavmulti.rl.config import preset

ROOT = Path(__file__).resolve().parents[2]


def _script(name: str):
    spec = importlib.util.spec_from_file_location(name, ROOT / "train" / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod
    spec.loader.exec_module(mod)
    return mod


def test_cli_arguments_to_config() -> None:
    parser = add_train_arguments(argparse.ArgumentParser())
    args = parser.parse_args(
        "paper/small_var_k4 --net cnn --episodes 50 --out runs/x --n-uavs 3 --obs paper "
        "--seed 2 --set slots=20 --set reward_mode=team --no-progress".split()
    )
    cfg = config_from_args(args)
    assert (cfg.scenario, cfg.net, cfg.episodes, cfg.out, cfg.n_uavs, cfg.obs, cfg.seed) == (
        "paper/small_var_k4",
        "cnn",
        50,
        "runs/x",
        3,
        "paper",
        2,
    )
    assert cfg.overrides == {"slots": 20, "reward_mode": "team"} and cfg.progress is False
    assert config_from_args(parser.parse_args(["paper/mobile_k4"])) == config_from_args(
        TrainArgs(scenario="paper/mobile_k4")
    )
    with pytest.raises(SystemExit):
        parser.parse_args(["paper/mobile_k4", "--net", "transformer"])
    with pytest.raises(ValueError, match="key=value"):
        config_from_args(TrainArgs(set=["slots"]))


def test_scripts_share_the_arguments_and_document_every_flag() -> None:
    single, multi = _script("single_uav"), _script("multi_uav")
    shared = {f.name for f in fields(TrainArgs)}
    for mod in (single, multi):
        assert issubclass(mod.Args, TrainArgs)
        assert shared <= {f.name for f in fields(mod.Args)}
        assert {f.name for f in fields(mod.Args)} == set(field_docs(mod.Args))
    args = multi.parse_args(["--n-uavs", "2", "--slots", "30", "--set", "reward_mode=team"])
    assert (args.obs, args.net, args.episodes, args.scenario) == (
        "team",
        "mlp",
        3000,
        "multi/k8_four_uavs",
    )
    cfg = config_from_args(
        args, multi.scenario_overrides(args), baselines=multi.BASELINES, batch_size=128
    )
    assert cfg.overrides == {"reward_mode": "team", "slots": 30} and cfg.n_uavs == 2
    assert cfg.baselines == ["greedy-seq", "greedy", "lookahead", "random"]


def test_flags_do_not_depend_on_what_is_installed(monkeypatch) -> None:
    """An installed tyro (here a stand-in that fails when used) changes nothing."""
    single = _script("single_uav")
    argv = ["--seed", "3", "--no-progress", "--paper", "--set", "slots=20"]
    plain = single.parse_args(argv)
    fake = types.ModuleType("tyro")
    fake.cli = lambda *a, **k: pytest.fail("tyro was used")  # type: ignore[attr-defined]
    monkeypatch.setitem(sys.modules, "tyro", fake)
    assert single.parse_args(argv) == plain
    assert (plain.seed, plain.progress, plain.paper, plain.set) == (3, False, True, ["slots=20"])
    for path in [*ROOT.glob("train/*.py"), *ROOT.glob("uavmulti/cli/*.py")]:
        assert "tyro" not in path.read_text(encoding="utf-8"), path


def test_field_docs_are_inherited_and_overridden() -> None:
    multi = _script("multi_uav")
    docs = field_docs(multi.Args)
    assert docs["seed"] == field_docs(TrainArgs)["seed"]
    assert docs["scenario"] != field_docs(TrainArgs)["scenario"]
    assert parse_dataclass(TrainArgs, ["--episodes", "5"]).episodes == 5


def test_script_reports_bad_input_with_exit_2(capsys) -> None:
    mod = _script("single_uav")
    assert mod.main(["--scenario", "paper/nope", "--episodes", "1"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error:") and "\n" not in err


@pytest.mark.slow
def test_single_uav_script_tiny_budget(tmp_path: Path) -> None:
    out = tmp_path / "run"
    proc = subprocess.run(
        [
            sys.executable,
            str(ROOT / "train" / "single_uav.py"),
            "--episodes",
            "3",
            "--eval-episodes",
            "2",
            "--out",
            str(out),
            "--no-progress",
        ],
        capture_output=True,
        text=True,
        timeout=300,
        cwd=tmp_path,
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert str(out / "report.md") in proc.stdout and "seed 0" in proc.stdout
    for name in (
        "model.zip",
        "learning_curve.csv",
        "learning_curve.png",
        "results_dqn.json",
        "results_greedy.json",
        "results_random.json",
        "report.md",
        "checkpoints/state.json",
    ):
        assert (out / name).is_file(), name
    assert len((out / "learning_curve.csv").read_text().splitlines()) == 4
    res = json.loads((out / "results_greedy.json").read_text())
    assert res["episodes"] == 2 and res["scenario"] == "paper/large_var_k4"


@pytest.mark.slow
def test_resume_of_a_finished_run_says_so_and_exits_0(tmp_path: Path, capsys) -> None:
    run = tmp_path / "run"
    argv = ["train", "paper/large_var_k4", "--set", "slots=20", "--episodes", "2"]
    argv += ["--eval-episodes", "2", "--out", str(run), "--no-progress"]
    assert main(argv) == 0
    capsys.readouterr()
    model = (run / "model.zip").read_bytes()
    report = (run / "report.md").read_bytes()
    assert main([*argv, "--resume"]) == 0  # was: internal error: AttributeError
    captured = capsys.readouterr()
    err = captured.err.strip()
    assert len(err.splitlines()) == 1 and "already finished (2 episodes" in err, err
    assert "nothing to do" in err
    assert (run / "model.zip").read_bytes() == model and (run / "report.md").read_bytes() == report
    # stopped during the evaluation: a resume only writes the missing report
    (run / "report.md").unlink()
    assert main([*argv, "--resume"]) == 0
    assert (run / "report.md").is_file() and (run / "model.zip").read_bytes() == model


def test_device_and_the_generalist_preset_from_the_command_line() -> None:
    parser = add_train_arguments(argparse.ArgumentParser())
    cfg = config_from_args(parser.parse_args(["paper/mobile_k4", "--preset", "generalist"]))
    assert (cfg.preset, cfg.obs, cfg.reward, cfg.n_envs, cfg.device) == (
        "generalist",
        "demand",
        "coverage",
        8,
        "auto",
    )
    cfg = config_from_args(parser.parse_args(["paper/mobile_k4", "--device", "cpu"]))
    assert cfg.device == "cpu" and cfg.preset == "default"
    with pytest.raises(SystemExit):
        parser.parse_args(["paper/mobile_k4", "--device", "gpu"])
    # the train/ scripts share the flag
    for name in ("single_uav", "multi_uav"):
        assert _script(name).parse_args(["--device", "cpu"]).device == "cpu"


def test_train_on_cuda_without_a_gpu_is_one_line(tmp_path: Path, capsys, monkeypatch) -> None:
    import torch

    monkeypatch.setattr(torch.cuda, "is_available", lambda: False)
    run = tmp_path / "run"
    argv = ["train", "paper/large_var_k4", "--device", "cuda", "--out", str(run), "--no-progress"]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("uavmulti: error: device: 'cuda'"), err
    assert not run.exists()


def test_a_budget_in_transitions_from_the_command_line() -> None:
    import argparse

    from uavmulti.cli.train_args import add_train_arguments, config_from_args

    parser = add_train_arguments(argparse.ArgumentParser())
    cfg = config_from_args(parser.parse_args(["paper/large_var_k4", "--timesteps", "5000"]))
    assert cfg.timesteps == 5000
    gen = config_from_args(parser.parse_args(["families/mixed", "--preset", "generalist"]))
    assert gen.timesteps == 500_000
    short = config_from_args(
        parser.parse_args(["families/mixed", "--preset", "generalist", "--episodes", "8"])
    )
    assert (short.timesteps, short.episodes) == (None, 8)


def test_demonstrations_on_more_worlds_from_the_command_line() -> None:
    import argparse

    parser = add_train_arguments(argparse.ArgumentParser())
    base = ["families/city", "--preset", "generalist"]

    def also(*more: str) -> list[str]:
        return config_from_args(parser.parse_args([*base, *more])).demo_also

    assert also() == preset("generalist", scenario="families/city").demo_also
    assert also("--demo-also", "families/paper_like") == ["families/paper_like"]
    assert also("--demo-also", " families/paper_like, paper/mobile_k4 ,") == [
        "families/paper_like",
        "paper/mobile_k4",
    ]
    assert also("--demo-also", "") == []
    probes = config_from_args(parser.parse_args([*base, "--demo-also-probes", "8"]))
    assert probes.demo_also_probes == 8
    assert config_from_args(parser.parse_args(base)).demo_also_probes == 0


def test_the_demonstrations_weight_from_the_command_line() -> None:
    import argparse

    parser = add_train_arguments(argparse.ArgumentParser())
    base = ["families/city", "--preset", "generalist"]
    cfg = config_from_args(parser.parse_args(base))
    assert cfg.demo_weight == preset("generalist", scenario="families/city").demo_weight
    assert config_from_args(parser.parse_args([*base, "--demo-weight", "0.2"])).demo_weight == 0.2
    assert config_from_args(parser.parse_args([*base, "--demo-weight", "0"])).demo_weight == 0.0
    with pytest.raises(SystemExit):
        parser.parse_args([*base, "--demo-weight", "-1"])


def _train_help() -> str:
    parser = add_train_arguments(argparse.ArgumentParser(prog="train"))
    return " ".join(parser.format_help().split())


def _flag_help(text: str, flag: str) -> str:
    """The help of one ``flag`` in the flattened help ``text``."""
    metavar = flag.lstrip("-").replace("-", "_").upper()
    heads = (f"{flag} {metavar} ", f"{flag}, --no-{flag[2:]} ")
    head = max(heads, key=text.rfind)
    start = text.rfind(head) + len(head)
    end = text.find(" --", start)
    return text[start : end if end >= 0 else len(text)]


def test_the_help_quotes_the_presets_figures() -> None:
    from uavmulti.rl.config import preset

    gen, default, paper = preset("generalist"), preset("default"), preset("paper")
    text = _train_help()
    steps = _flag_help(text, "--pretrain-steps")
    assert f"{gen.pretrain_steps:,} for generalist" in steps
    assert f"{default.pretrain_steps} for default and paper" in steps
    assert f"{gen.demo_episodes} for generalist" in _flag_help(text, "--demo-episodes")
    assert f"the generalist's: {gen.timesteps:,}" in _flag_help(text, "--timesteps")
    assert f"{default.episodes:,} for default, {paper.episodes:,} for paper" in text
    assert (
        f"{default.n_envs} for default, {paper.n_envs} for paper, {gen.n_envs} for generalist"
        in _flag_help(text, "--n-envs")
    )
    assert f"{gen.pretrain_steps:,} pre-training steps, {gen.dagger_rounds} DAgger rounds" in text
    assert "40000" not in text and "40,000" not in text


def test_the_help_follows_a_changed_preset(monkeypatch) -> None:
    from uavmulti.rl.config import PRESETS

    monkeypatch.setitem(PRESETS["generalist"], "pretrain_steps", 12_345)
    monkeypatch.setitem(PRESETS["paper"], "n_envs", 3)
    text = _train_help()
    assert "12,345 for generalist" in _flag_help(text, "--pretrain-steps")
    assert "3 for paper" in _flag_help(text, "--n-envs")
    assert "12,345 pre-training steps" in _flag_help(text, "--bundled-table")


def test_the_generalist_docs_quote_the_preset() -> None:
    import re

    from uavmulti.rl.config import preset

    gen = preset("generalist")
    text = " ".join((ROOT / "docs" / "generalist.md").read_text(encoding="utf-8").split())

    def number(s: str) -> float:
        return float(s.replace(",", ""))

    quoted = re.findall(r"`(\w+)` \(([\d.,]+)\)", text)  # "`pretrain_steps` (30,000)"
    assert {name for name, _ in quoted} >= {"demo_episodes", "pretrain_steps", "dagger_rounds"}
    for name, value in quoted:
        assert number(value) == getattr(gen, name), (name, value)
    claims = {
        r"`pretrain_steps` \([\d,]+\) gradient steps of batch (\d+)": [gen.batch_size],
        r"the network flies (\d+) more episodes": [gen.demo_episodes],
        r"([\d,]+) more pre-training steps": [gen.pretrain_steps],
        r"(\d+)k transitions on (\d+) env copies": [gen.timesteps / 1000, gen.n_envs],
        r"ε from ([\d.]+) to ([\d.]+)": [gen.exploration_initial_eps, gen.exploration_final_eps],
        r"minibatch of (\d+) demonstrations \(`demo_batch`": [gen.demo_batch],
        r"Probes every ([\d,]+) transitions \((\d+) family episodes": [
            gen.eval_every,
            gen.probe_episodes,
        ],
    }
    for pattern, expected in claims.items():
        m = re.search(pattern, text)
        assert m is not None, pattern
        assert [number(g) for g in m.groups()] == expected, (pattern, m.groups())


def test_the_demo_batch_is_documented_as_what_it_is() -> None:
    from uavmulti.cli.dataclass_cli import field_docs
    from uavmulti.rl.config import TrainConfig

    docs = field_docs(TrainConfig)
    assert "beside each replay minibatch" in docs["demo_batch"]
    assert "pre-training draws ``batch_size``" in docs["demo_batch"]
    assert "demonstrations in pre-training" in docs["batch_size"]


def test_training_flags_check_their_values() -> None:
    parser = add_train_arguments(argparse.ArgumentParser())
    for flag, value in (("--seed", "-1"), ("--n-uavs", "0"), ("--lr", "-1"), ("--n-envs", "0")):
        with pytest.raises(SystemExit):
            parser.parse_args(["paper/small_var_k4", flag, value])
    ok = parser.parse_args(["paper/small_var_k4", "--seed", "0", "--eval-episodes", "0"])
    assert (ok.seed, ok.eval_episodes, ok.bundled_table) == (0, 0, None)


def test_the_evaluation_seed_is_the_presets_unless_given() -> None:
    from uavmulti.rl.config import preset

    parser = add_train_arguments(argparse.ArgumentParser())

    def eval_seed(*argv: str) -> int:
        return config_from_args(parser.parse_args(list(argv))).eval_seed

    assert preset("generalist").eval_seed == 7_000_000
    assert eval_seed("families/mixed", "--preset", "generalist") == 7_000_000
    assert eval_seed("families/mixed", "--preset", "generalist", "--eval-seed", "5") == 5
    assert eval_seed("families/mixed", "--preset", "generalist", "--eval-seed", "0") == 0
    # the default preset (what `make run` trains) is unchanged
    assert eval_seed("paper/large_var_k4") == preset("default").eval_seed == 0
    assert eval_seed("paper/large_var_k4", "--eval-seed", "5") == 5
    # the train/ scripts resolve it the same way
    single = _script("single_uav")
    assert config_from_args(single.parse_args(["--preset", "generalist"])).eval_seed == 7_000_000
    text = _flag_help(_train_help(), "--eval-seed")
    assert "0 for default and paper, 7,000,000 for generalist" in text, text


def test_no_command_line_default_shadows_a_preset() -> None:
    """A flag with a value of its own (not None: the preset's) is one no preset changes."""
    from uavmulti.rl.config import PRESETS, VARYING_LATTICE, TrainConfig

    config = {f.name for f in fields(TrainConfig)}
    changed = {k for table in (PRESETS, VARYING_LATTICE) for p in table.values() for k in p}
    own = {f.name for f in fields(TrainArgs) if f.name in config and f.default is not None}
    assert own, "TrainArgs has no fields of its own default"
    assert not own & changed, sorted(own & changed)
