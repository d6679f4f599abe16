"""The ``uavmulti`` command line: subprocess runs (exit codes, one-line errors) and in-process calls."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from uavmulti import bundled_scenarios
from uavmulti.cli import app as cli

ROOT = Path(__file__).resolve().parents[2]
RESULTS_KEYS = {"scenario", "policy", "n_uavs", "episodes", "seed", "per_episode", "summary"}
RESULTS_PER_EPISODE = {"distinct_users", "avg_delay", "fairness"}
RESULTS_SUMMARY = {"distinct_users_mean", "distinct_users_ci95", "avg_delay_mean"}


def run_cli(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if k != "UAVMULTI_DEBUG"}
    env["MPLBACKEND"] = "Agg"
    return subprocess.run(
        [sys.executable, "-m", "uavmulti", *args],
        capture_output=True,
        text=True,
        cwd=cwd or ROOT,
        env=env,
        timeout=120,
    )


def assert_one_line_error(proc: subprocess.CompletedProcess, *needles: str) -> str:
    assert proc.returncode == 2, (proc.returncode, proc.stdout, proc.stderr)
    err = proc.stderr.strip()
    assert "Traceback" not in proc.stderr
    assert len(err.splitlines()) == 1, err
    assert err.startswith("uavmulti: error: "), err
    for n in needles:
        assert n in err, (n, err)
    return err


# --------------------------------------------------------------------------- help and parsing
@pytest.mark.parametrize("command", ["validate", "evaluate", "train", "plot", "render"])
def test_every_subcommand_has_help(command, capsys):
    assert cli.main([command, "--help"]) == 0
    out = capsys.readouterr().out
    assert out.startswith(f"usage: uavmulti {command}")


def test_top_level_help_lists_the_subcommands(capsys):
    assert cli.main(["--help"]) == 0
    out = capsys.readouterr().out
    for command in ("validate", "evaluate", "train", "plot", "render"):
        assert command in out


def test_no_command_is_a_usage_error(capsys):
    assert cli.main([]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("uavmulti: error:") and len(err.splitlines()) == 1


def test_parse_overrides_reads_yaml_values():
    got = cli.parse_overrides(
        ["slots=20", "reward_mode=team", "fairness=false", "start=[[500, 500]]"]
    )
    assert got == {"slots": 20, "reward_mode": "team", "fairness": False, "start": [(500, 500)]}
    with pytest.raises(cli.CLIError, match="key=value"):
        cli.parse_overrides(["slots"])


def test_keyboard_interrupt_exits_130(monkeypatch, capsys):
    def boom(args):
        raise KeyboardInterrupt

    monkeypatch.setattr(cli, "cmd_validate", boom)
    assert cli.main(["validate", "paper/large_var_k4"]) == 130
    assert "interrupted" in capsys.readouterr().err


def test_train_is_listed_and_its_help_works(capsys):
    # with uavmulti.cli.train_args present this shows its options; without it, a stub that fails cleanly
    assert cli.main(["train", "--help"]) == 0
    assert "usage: uavmulti train" in capsys.readouterr().out


def test_train_stub_fails_with_one_line(monkeypatch, capsys):
    import importlib

    real = importlib.import_module

    def fake(name, *a, **k):
        if name == "uavmulti.cli.train_args":
            raise ModuleNotFoundError(
                "No module named 'uavmulti.cli.train_args'", name="uavmulti.cli.train_args"
            )
        return real(name, *a, **k)

    monkeypatch.setattr(cli.importlib, "import_module", fake)
    assert cli.main(["train", "paper/large_var_k4", "--episodes", "3"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("uavmulti: error: train:") and len(err.splitlines()) == 1


# --------------------------------------------------------------------------- validate
@pytest.mark.slow
def test_validate_every_bundled_scenario():
    names = bundled_scenarios()
    assert len(names) >= 15
    proc = run_cli("validate", *names)
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.strip().splitlines()
    assert len(lines) == len(names)
    for name, line in zip(names, lines, strict=True):
        assert line.startswith(f"{name}: ")
        assert "slots" in line and "R = " in line and "users" in line
        assert ("mobile users" in line) == ("mobile" in name or "moving" in name), line
    assert proc.stderr == ""


def test_validate_names_a_file_path(tmp_path, capsys):
    src = ROOT / "uavmulti" / "scenarios" / "paper" / "mobile_k4.yaml"
    dst = tmp_path / "mine.yaml"
    dst.write_text(src.read_text().replace("name: paper/mobile_k4", "name: mine"))
    assert cli.main(["validate", str(dst)]) == 0
    out = capsys.readouterr().out
    assert out.startswith("mine: 1 UAV, 100 users, 4 clusters, 67 slots, R = 50 m")
    assert "mobile users (1 m/slot" in out


GOOD = "name: mine\nusers:\n  clusters:\n    - {weight: 1.0, mean: [500, 500], variance: 100}\n"
BAD_FILES = {
    "unknown_key": (GOOD + "colour: blue\n", "colour"),
    "yaml_syntax": ("name: mine\nusers: [unclosed\n", "YAML syntax error"),
    "empty": ("", "empty file"),
    "negative_radius": (GOOD + "uavs:\n  coverage_radius: -5\n", "uavs.coverage_radius"),
}


@pytest.mark.slow
@pytest.mark.parametrize("case", sorted(BAD_FILES))
def test_validate_bad_file_is_one_line_exit_2(tmp_path, case):
    text, needle = BAD_FILES[case]
    path = tmp_path / f"{case}.yaml"
    path.write_text(text)
    assert_one_line_error(run_cli("validate", str(path)), str(path), needle)


@pytest.mark.slow
def test_validate_good_file_by_subprocess_is_exit_0(tmp_path):
    path = tmp_path / "good.yaml"
    path.write_text(GOOD)
    proc = run_cli("validate", str(path))
    assert proc.returncode == 0 and proc.stdout.startswith("mine: 1 UAV"), proc.stderr


def test_validate_missing_file(capsys):
    assert cli.main(["validate", "no/such_scenario"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("uavmulti: error: no/such_scenario") and len(err.splitlines()) == 1


# --------------------------------------------------------------------------- evaluate
@pytest.mark.slow
def test_evaluate_writes_results_byte_identical(tmp_path):
    outs = []
    for i in range(2):
        out = tmp_path / f"greedy{i}.json"
        proc = run_cli(
            "evaluate", "paper/large_var_k4", "--policy", "greedy", "--episodes", "3",
            "--seed", "7", "--out", str(out), "--no-progress",
        )  # fmt: skip
        assert proc.returncode == 0, proc.stderr
        assert "distinct users" in proc.stdout and f"wrote {out}" in proc.stdout
        outs.append(out.read_bytes())
    assert outs[0] == outs[1]
    data = json.loads(outs[0])
    assert RESULTS_KEYS <= set(data)
    assert RESULTS_PER_EPISODE <= set(data["per_episode"])
    assert RESULTS_SUMMARY <= set(data["summary"])
    assert data["policy"] == "greedy" and data["episodes"] == 3 and data["seed"] == 7
    assert data["per_episode"]["seed"] == [7, 8, 9]
    assert all(len(data["per_episode"][k]) == 3 for k in RESULTS_PER_EPISODE)


def test_evaluate_set_and_n_uavs_are_applied(tmp_path, capsys):
    out = tmp_path / "r.json"
    argv = ["evaluate", "paper/mobile_k4", "--policy", "greedy-seq", "--episodes", "2", "--n-uavs", "2",
            "--set", "slots=6", "--out", str(out), "--no-progress"]  # fmt: skip
    assert cli.main(argv) == 0
    data = json.loads(out.read_text())
    assert data["n_uavs"] == 2 and data["slots"] == 6
    assert all(len(c) == 6 for c in data["per_episode"]["coverage_curve"])
    assert data["overrides"] == {"slots": 6}
    table = capsys.readouterr().out
    assert "greedy-seq on paper/mobile_k4: 2 UAVs, 2 episodes (seeds 0..1)" in table


@pytest.mark.slow
def test_evaluate_bad_policy_is_exit_2(tmp_path):
    out = tmp_path / "x.json"
    err = assert_one_line_error(
        run_cli("evaluate", "paper/large_var_k4", "--policy", "nope", "--out", str(out)), "nope"
    )
    assert "greedy" in err  # names the choices
    assert not out.exists()


@pytest.mark.parametrize(
    ("setting", "needle"),
    [("foo=3", "foo"), ("slots=-3", "slots"), ("slots", "key=value"), ("reward_mode=both", "mode")],
)
def test_evaluate_bad_set_is_exit_2(tmp_path, capsys, setting, needle):
    out = tmp_path / "x.json"
    argv = ["evaluate", "paper/large_var_k4", "--policy", "greedy", "--episodes", "1",
            "--set", setting, "--out", str(out), "--no-progress"]  # fmt: skip
    assert cli.main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("uavmulti: error: ") and len(err.splitlines()) == 1 and needle in err, err
    assert not out.exists()


@pytest.mark.slow
def test_evaluate_bad_set_by_subprocess_has_no_traceback(tmp_path):
    proc = run_cli(
        "evaluate", "paper/large_var_k4", "--policy", "greedy", "--set", "slots=zero",
        "--out", str(tmp_path / "x.json"),
    )  # fmt: skip
    assert_one_line_error(proc, "slots")


def _greedy_evaluate(out: Path, *extra: str) -> list[str]:
    return ["evaluate", "paper/large_var_k4", "--policy", "greedy", "--out", str(out), *extra]


@pytest.mark.parametrize(
    "extra",
    [["--episodes", "0"], ["--seed", "x"], ["--n-uavs", "0"], ["--model", "missing.zip"]],
)
def test_evaluate_bad_arguments_are_exit_2(tmp_path, capsys, extra):
    assert cli.main(_greedy_evaluate(tmp_path / "x.json", *extra)) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("uavmulti: error: ") and len(err.splitlines()) == 1, err


def test_evaluate_out_must_be_json(tmp_path, capsys):
    assert cli.main(_greedy_evaluate(tmp_path / "x.txt")) == 2
    assert ".json" in capsys.readouterr().err


# --------------------------------------------------------------------------- plot
def _small_results(tmp_path: Path, policy: str, scenario: str = "paper/large_var_k4") -> Path:
    out = tmp_path / f"{policy}.json"
    argv = ["evaluate", scenario, "--policy", policy, "--episodes", "4", "--set", "slots=12",
            "--out", str(out), "--no-progress"]  # fmt: skip
    assert cli.main(argv) == 0
    return out


@pytest.mark.slow
def test_plot_two_results_files(tmp_path):
    a, b = _small_results(tmp_path, "greedy"), _small_results(tmp_path, "random")
    fig = tmp_path / "figures"
    proc = run_cli("plot", str(a), str(b), "--out", str(fig))
    assert proc.returncode == 0, proc.stderr
    for name in ("ccdf.png", "delay_cdf.png", "coverage_curve.png"):
        data = (fig / name).read_bytes()
        assert data.startswith(b"\x89PNG") and len(data) > 5000
        assert f"wrote {fig / name}" in proc.stdout
    assert not (fig / "gap.png").exists()  # no gap_ratio in these files
    md = (fig / "summary.md").read_text()
    assert "| greedy | paper/large_var_k4 | 1 | 4 |" in md and "| random |" in md
    assert sorted(p.name for p in fig.iterdir()) == sorted(
        ["ccdf.png", "delay_cdf.png", "coverage_curve.png", "summary.md"]
    )  # no temporary files left


@pytest.mark.slow
def test_plot_bad_results_file_names_file_and_field(tmp_path):
    good = _small_results(tmp_path, "greedy")
    data = json.loads(good.read_text())
    del data["per_episode"]["avg_delay"]
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(data))
    assert_one_line_error(
        run_cli("plot", str(good), str(bad), "--out", str(tmp_path / "f")),
        str(bad),
        "per_episode.avg_delay",
    )
    assert not (tmp_path / "f" / "ccdf.png").exists()


@pytest.mark.parametrize("content", ["{not json", "[1, 2]", '{"policy": "greedy"}'])
def test_plot_unreadable_results_file(tmp_path, capsys, content):
    bad = tmp_path / "bad.json"
    bad.write_text(content)
    assert cli.main(["plot", str(bad), "--out", str(tmp_path / "f")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"uavmulti: error: {bad}") and len(err.splitlines()) == 1, err


def test_plot_missing_results_file(tmp_path, capsys):
    assert cli.main(["plot", str(tmp_path / "none.json"), "--out", str(tmp_path / "f")]) == 2
    assert "none.json" in capsys.readouterr().err


# --------------------------------------------------------------------------- render
@pytest.mark.slow
def test_render_png_and_gif(tmp_path):
    from PIL import Image

    png = tmp_path / "traj.png"
    proc = run_cli(
        "render", "paper/large_var_k4", "--policy", "greedy", "--seed", "0", "--set", "slots=25",
        "--out", str(png),
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    assert "distinct users" in proc.stdout
    with Image.open(png) as im:
        assert im.format == "PNG" and im.size[0] > 400 and im.size[1] > 400

    gif = tmp_path / "traj.gif"
    argv = ["render", "paper/mobile_k4", "--policy", "random", "--seed", "1", "--n-uavs", "2",
            "--set", "slots=5", "--out", str(gif)]  # fmt: skip
    assert cli.main(argv) == 0
    with Image.open(gif) as im:
        assert im.format == "GIF" and im.n_frames == 6  # the start and 5 slots


def test_render_bad_output_suffix(tmp_path, capsys):
    argv = ["render", "paper/large_var_k4", "--policy", "greedy", "--out", str(tmp_path / "x.jpg")]
    assert cli.main(argv) == 2
    assert ".png or .gif" in capsys.readouterr().err


@pytest.mark.slow
def test_progress_in_a_pipe_is_whole_lines(tmp_path):
    proc = run_cli(
        "evaluate", "paper/small_var_k4", "--policy", "greedy", "--episodes", "20",
        "--out", str(tmp_path / "r.json"),
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    assert "\r" not in proc.stderr
    lines = proc.stderr.splitlines()
    assert len(lines) == 10 and all(ln.startswith("greedy on paper/small_var_k4: ") for ln in lines)
    assert lines[5].startswith("greedy on paper/small_var_k4: 12/20 episodes (60 %, ")


@pytest.mark.slow
def test_the_command_exits_after_an_interrupt_even_with_a_thread_left_running() -> None:
    """A stopped process pool can leave a thread that never ends; after "interrupted" (130)
    the command must still exit, and other statuses still go through SystemExit."""
    import subprocess
    import sys

    code = (
        "import sys, threading, time\n"
        "from uavmulti.cli import app\n"
        "threading.Thread(target=time.sleep, args=(600,)).start()  # not a daemon\n"
        "app.main = lambda: int(sys.argv[1])\n"
        "try:\n"
        "    app.run()\n"
        "except SystemExit as exc:\n"
        "    print('exit', exc.code)\n"
        "    import os; os._exit(0)\n"
    )
    r = subprocess.run([sys.executable, "-c", code, "130"], capture_output=True, timeout=60)
    assert r.returncode == 130 and r.stdout == b""
    r = subprocess.run([sys.executable, "-c", code, "2"], capture_output=True, timeout=60)
    assert r.stdout.decode().strip() == "exit 2"
