"""Every script in benchmarks/ runs to the end with tiny sizes and prints its table.

The benchmarks measure and assert nothing themselves; these runs make a script that no longer
runs (a renamed import, a dependency that changed) fail the test suite. Each one starts a Python
process, so they are marked slow; they still run in ``make test``.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
BENCH = ROOT / "benchmarks"
TIMEOUT_S = 240

#: script -> (tiny arguments, text every successful run prints). ``{tmp}``: a fresh folder.
CASES: dict[str, tuple[list[str], list[str]]] = {
    "city.py": (
        ["--episodes", "1", "--worlds", "city/a2g_3km_k12", "--policies", "greedy-seq,coordinated"]
        + ["--out", "{tmp}/city.md"],
        [
            "| city/a2g_3km_k12 | 12 | 800 | coordinated |",
            "× coordinated | points / slot | reversals | ms / UAV decision |",
            "coordinated: worst × greedy-seq",
            "greedy-seq: worst × greedy-seq 1.000 mean × coordinated ",
        ],
    ),
    "env_throughput.py": (
        ["--repeats", "1", "--steps", "200", "--mpe-steps", "50", "--greedy-episodes", "2"],
        ["mpe2 simple_spread_v4", "greedy, N=1", "N=4 >= 10x MPE2"],
    ),
    "multi_speed.py": (
        ["--ns", "1,2", "--steps", "50", "--repeats", "1", "--train", "--train-episodes", "1"],
        ["map+prior", "training N=4 obs=team mlp"],
    ),
    "train_speed.py": (
        ["--nets", "mlp", "--presets", "default", "--steps", "20", "--env-seconds", "0.1"],
        ["raw env (paper/large_var_k4", "SuperSuit -> SB3 vector env", "| default | mlp |"],
    ),
    "generalist.py": (
        ["--no-model", "--episodes", "2", "--oracle-episodes", "0"]
        + ["--scenarios", "paper/large_var_k4", "--out", "{tmp}"],
        ["| paper/large_var_k4 | greedy |", "lookahead h=2", "## Targets"],
    ),
    "eval_memory.py": (["--episodes", "2", "4"], ["peak RSS ratio"]),
    "pretrained_card.py": (
        ["--export", "uavmulti/models/generalist.zip", "--model", "{tmp}/g.zip"]
        + ["--out", "{tmp}/card.json", "--episodes", "1"],
        ["exported uavmulti/models/generalist.zip", "card.json"],
    ),
    "mutate.py": (["--dry-run"], ["uavmulti/experiments/stats.py", "mutation/report.md"]),
    "obs_speed.py": (
        ["--steps", "200", "--repeats", "1"],
        ["× paper time", "| paper/large_var_k4", "| demand ", "demand step <= 3x paper step"],
    ),
    "oracle_speed.py": (
        ["--episodes", "1", "--groups", "paper", "multi", "--slots", "8", "--effort", "0.05"],
        ["## paper", "## multi", "paper/large_var_k4 K=1 T=8", "multi/k8_four_uavs K=4 T=8"],
    ),
    "planner_quality.py": (
        ["--episodes", "1", "--scenarios", "paper/large_var_k4", "--horizons", "1"],
        ["| paper/large_var_k4 |", "lookahead h=1", "users / greedy"],
    ),
    "golden.py": (
        ["--out", "{tmp}", "--only", "greedy_paper_large_var_k4", "--episodes", "1"],
        ["greedy_paper_large_var_k4: written", "2 written, 0 failed"],
    ),
    "ab_speed.py": (
        ["--base", ".", "--repeats", "1", "--steps", "50", "--greedy-episodes", "1"]
        + ["--only", "large_var_k4"],
        ["paper/large_var_k4 random N=1", "paper/large_var_k4 greedy N=1", "x base: worst"],
    ),
    "radio_speed.py": (
        ["--repeats", "1", "--steps", "100", "--greedy-episodes", "1", "--ns", "1"],
        ["| disk ", "| gauss-markov ", "random, N=1", "greedy, N=1", "x disk: worst"],
    ),
    "sinr_speed.py": (
        ["--repeats", "1", "--steps", "50"],
        ["| disk ", "| sinr reuse 1 ", "| sinr reuse 4 ", "sinr >= 0.3x disk"],
    ),
    "buildings_speed.py": (
        ["--repeats", "1", "--steps", "50", "--no-city"],
        ["| a2g K=1 ", "| buildings K=4 ", "buildings >= 0.3x a2g"],
    ),
    "energy_speed.py": (
        ["--repeats", "1", "--steps", "50", "--worlds", "paper/large_var_k4"],
        ["| paper/large_var_k4     |  4 | energy          |", "energy >= 0.9x off"],
    ),
    "pyramid_speed.py": (
        ["--repeats", "1", "--steps", "50"],
        ["| city/downtown_5km_k16  | demand_pyramid |", "| paper/large_var_k4     | demand "],
    ),
    "city_bound.py": (
        ["--episodes", "1", "multi/k8_four_uavs"],
        ["| world | seed | coordinated | oracle plan |", "| multi/k8_four_uavs | 0 |"],
    ),
    "sweep_speed.py": (
        ["--repeats", "1", "--episodes", "1", "--dqn-episodes", "1", "--backends", "w1,w2,ray"]
        + ["--from", "tests/experiments/data/paper_results"],
        ["runs identical (wall times aside): yes", "Ray overhead per cell", "| 64 |"],
    ),
    "multi_quality.py": (
        [
            "--scenario",
            "multi/k4_two_uavs",
            "--starts",
            "scenario",
            "--obs",
            "team",
            "--episodes",
            "2",
            "--eval-episodes",
            "2",
            "--set",
            "learning_starts=20",
            "--out",
            "{tmp}",
        ],
        ["| scenario | greedy-seq |", "| scenario | dqn team s0 |"],
    ),
}


def test_every_benchmark_script_has_a_smoke_run() -> None:
    """Every script; the modules the scripts share (``_timing.py``) are not scripts."""
    scripts = sorted(p.name for p in BENCH.glob("*.py") if not p.name.startswith("_"))
    assert scripts == sorted(CASES)


@pytest.mark.slow
@pytest.mark.parametrize("script", sorted(CASES))
def test_benchmark_runs_with_tiny_sizes(script: str, tmp_path: Path) -> None:
    args, expected = CASES[script]
    args = [a.replace("{tmp}", str(tmp_path / "out")) for a in args]
    env = {**os.environ, "PYTHONHASHSEED": "0", "MPLBACKEND": "Agg"}
    proc = subprocess.run(
        [sys.executable, str(BENCH / script), *args],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=TIMEOUT_S,
        env=env,
        check=False,
    )
    out = proc.stdout + proc.stderr
    assert proc.returncode == 0, out[-3000:]
    for text in expected:
        assert text in proc.stdout, (text, proc.stdout[-3000:])
