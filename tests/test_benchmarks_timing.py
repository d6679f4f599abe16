"""benchmarks/_timing.py, what the speed benchmarks share: the arguments, the positive-count
check, the random-action timing loop (on a hand-made env and clock), and that importing a
benchmark script changes nothing (torch's thread count above all)."""

from __future__ import annotations

import argparse
import importlib.util
import subprocess
import sys
import time
from pathlib import Path
from types import ModuleType

import pytest

ROOT = Path(__file__).resolve().parents[1]
BENCH = ROOT / "benchmarks"


def _timing() -> ModuleType:
    name = "_timing_under_test"
    if name not in sys.modules:
        spec = importlib.util.spec_from_file_location(name, BENCH / "_timing.py")
        assert spec is not None and spec.loader is not None
        module = importlib.util.module_from_spec(spec)
        sys.modules[name] = module
        spec.loader.exec_module(module)
    return sys.modules[name]


def _parser() -> argparse.ArgumentParser:
    t = _timing()
    ap = argparse.ArgumentParser(prog="bench")
    t.add_timing_arguments(ap, steps=300, steps_help="env steps")
    t.add_clock_argument(ap)
    t.add_threads_argument(ap)
    return ap


def test_the_arguments_and_their_defaults() -> None:
    t = _timing()
    ap = _parser()
    args = ap.parse_args([])
    assert (args.repeats, args.steps, args.clock, args.threads) == (5, 300, "wall", 1)
    args = ap.parse_args(["--repeats", "2", "--steps", "7", "--clock", "cpu", "--threads", "3"])
    assert (args.repeats, args.steps, args.clock, args.threads) == (2, 7, "cpu", 3)
    assert t.CLOCKS[args.clock] is time.process_time and t.CLOCKS["wall"] is time.perf_counter
    with pytest.raises(SystemExit):
        ap.parse_args(["--clock", "gpu"])
    other = argparse.ArgumentParser()
    t.add_clock_argument(other, default="cpu")
    assert other.parse_args([]).clock == "cpu" and "default: cpu" in other.format_help()


@pytest.mark.parametrize(
    ("values", "message"),
    [
        ({"repeats": 0, "steps": 5}, "bench: error: --repeats and --steps must be positive"),
        ({"threads": -1}, "bench: error: --threads must be positive"),
        (
            {"repeats": 1, "steps": 1, "greedy_episodes": 0, "ns": 1},
            "bench: error: --repeats, --steps, --greedy-episodes and --ns must be positive",
        ),
    ],
)
def test_a_count_below_one_is_one_line_and_exit_2(values, message, capsys) -> None:
    with pytest.raises(SystemExit) as exc:
        _timing().require_positive(_parser(), **values)
    assert exc.value.code == 2
    assert capsys.readouterr().err.strip().splitlines()[-1] == message


def test_positive_counts_pass() -> None:
    assert _timing().require_positive(_parser(), repeats=1, steps=10**6) is None


class _Env:
    """Episodes of ``length`` steps of two agents with 4 actions; records what it is given."""

    possible_agents = ("a", "b")

    def __init__(self, length: int) -> None:
        self.length, self.t, self.agents = length, 0, []
        self.resets: list[int] = []
        self.actions: list[dict[str, int]] = []

    def action_space(self, agent: str) -> argparse.Namespace:
        return argparse.Namespace(n=4)

    def reset(self, seed: int) -> None:
        self.resets.append(seed)
        self.t, self.agents = 0, list(self.possible_agents)

    def step(self, actions: dict[str, int]) -> None:
        self.actions.append(actions)
        self.t += 1
        if self.t == self.length:
            self.agents = []


def test_the_timing_loop_steps_resets_and_divides_by_the_clock() -> None:
    env = _Env(length=3)
    ticks = iter([10.0, 12.5])  # the loop reads the clock twice: 2.5 s for 10 steps
    rate = _timing().random_steps_per_s(env, 10, seed=7, clock=lambda: next(ticks))
    assert rate == 10 / 2.5
    assert len(env.actions) == 10
    assert env.resets == [7, 8, 9, 10]  # the first, then after steps 3, 6 and 9
    assert all(set(a) == {"a", "b"} and set(a.values()) <= {0, 1, 2, 3} for a in env.actions)
    again = _Env(length=3)
    _timing().random_steps_per_s(again, 10, seed=7, clock=iter([0.0, 1.0]).__next__)
    assert again.actions == env.actions  # drawn from the seed, the same every time
    narrow = _Env(length=100)
    _timing().random_steps_per_s(narrow, 50, n_actions=1, clock=iter([0.0, 1.0]).__next__)
    assert {v for a in narrow.actions for v in a.values()} == {0}


@pytest.mark.slow
def test_importing_the_benchmark_scripts_changes_nothing() -> None:
    """Every script imported in one process: torch's thread count (set to 3 first) and numpy's
    global generator are as they were, and nothing ran (no output)."""
    code = f"""
import sys
sys.path.insert(0, {str(BENCH)!r})
import numpy as np
import torch
torch.set_num_threads(3)
np.random.seed(5)
before = np.random.get_state()[1].tolist()
import importlib
for path in sorted(__import__("pathlib").Path({str(BENCH)!r}).glob("*.py")):
    importlib.import_module(path.stem)
assert torch.get_num_threads() == 3, torch.get_num_threads()
assert np.random.get_state()[1].tolist() == before
print("imported", len(sorted(__import__("pathlib").Path({str(BENCH)!r}).glob("*.py"))))
"""
    proc = subprocess.run(
        [sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=240
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    n = len(list(BENCH.glob("*.py")))
    assert proc.stdout.strip() == f"imported {n}", proc.stdout[-2000:]


@pytest.mark.slow
def test_a_script_puts_torchs_thread_count_back(tmp_path, monkeypatch) -> None:
    """``multi_quality.py`` runs on ``--threads`` torch threads and leaves the count as it found
    it (it used to leave 1 behind)."""
    import torch

    monkeypatch.syspath_prepend(str(BENCH))
    spec = importlib.util.spec_from_file_location(
        "multi_quality_under_test", BENCH / "multi_quality.py"
    )
    assert spec is not None and spec.loader is not None
    script = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(script)
    seen: list[int] = []
    real = script._run
    monkeypatch.setattr(
        script, "_run", lambda args: seen.append(torch.get_num_threads()) or real(args)
    )
    before = torch.get_num_threads()
    torch.set_num_threads(3)
    try:
        argv = ["--scenario", "multi/k4_two_uavs", "--starts", "scenario", "--no-train"]
        argv += ["--eval-episodes", "1", "--out", str(tmp_path), "--threads", "2"]
        assert script.main(argv) == 0
        assert seen == [2] and torch.get_num_threads() == 3
    finally:
        torch.set_num_threads(before)
