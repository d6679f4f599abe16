"""The run report's figures, and the library's hands off the caller's matplotlib state."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from uavmulti.analysis.report import plot_learning_curve, render_report

# Imports every given module, makes every kind of figure the package makes, and prints the
# backend before and after, and whether pyplot was ever imported.
_PROBE = r"""
import importlib, json, sys, tempfile
from pathlib import Path
import matplotlib
before = matplotlib.get_backend()
for name in sys.argv[1:]:
    importlib.import_module(name)
from uavmulti.analysis.evaluation import evaluate
from uavmulti.analysis.figures import plot_results
from uavmulti.analysis.report import plot_learning_curve, render_report
from uavmulti.analysis.scaling import scaling_figures
from uavmulti.envs.coverage import CoverageParallelEnv
from uavmulti.envs.rendering import save_episode_png
out = Path(tempfile.mkdtemp())
res = evaluate("paper/large_var_k4", "greedy", episodes=2, overrides={"slots": 5}, out=out / "r.json")
plot_results([out / "r.json"], out / "fig")
plot_learning_curve([{"episode": i, "distinct_users": i} for i in range(30)], out / "lc.png")
env = CoverageParallelEnv("paper/large_var_k4", slots=3)
env.reset(seed=0)
save_episode_png(env, out / "ep.png")
row = {"distinct_users": 1.0, "distinct_users_ci95": 0.1, "p_all_users": 0.0,
       "p_all_users_low": 0.0, "p_all_users_high": 0.5, "avg_delay": 2.0, "avg_delay_ci95": 0.1,
       "avg_delay_undefined": 0, "fairness": 0.5, "fairness_ci95": 0.1, "episodes": 2}
scaling_figures({"scenario": "s", "eval_episodes": 2, "ns": [1, 2], "n_users": 100,
                 "policies": ["greedy"], "results": {"greedy": {"1": row, "2": row}}}, out / "sc")
pyplot = "matplotlib.pyplot" in sys.modules
print(json.dumps({"before": before, "after": matplotlib.get_backend(), "pyplot": pyplot,
                  "files": sorted(p.name for p in out.rglob("*.png"))}))
"""


def _probe(*modules: str) -> dict:
    env = {**os.environ, "MPLBACKEND": "svg"}  # a caller's choice, not the Agg we draw with
    proc = subprocess.run(
        [sys.executable, "-c", _PROBE, *modules],
        capture_output=True,
        text=True,
        env=env,
        timeout=300,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    return json.loads(proc.stdout.strip().splitlines()[-1])


@pytest.mark.slow
def test_figures_leave_the_matplotlib_backend_alone():
    got = _probe("uavmulti.analysis.report", "uavmulti.analysis.figures", "uavmulti.io")
    assert got["before"] == "svg"
    assert got["after"] == "svg"  # no matplotlib.use(...) anywhere on the way
    assert got["pyplot"] is False  # and no pyplot state either
    assert {"ccdf.png", "delay_cdf.png", "lc.png", "ep.png", "scaling.png"} <= set(got["files"])


@pytest.mark.slow
def test_importing_every_module_leaves_the_backend_alone():
    import pkgutil

    import uavmulti

    names = [
        m.name
        for m in pkgutil.walk_packages(uavmulti.__path__, "uavmulti.")
        if not m.name.endswith("__main__")  # runs the CLI
    ]
    assert "uavmulti.analysis.report" in names and "uavmulti.rl.train" in names
    got = _probe(*names)
    assert got["before"] == got["after"] == "svg" and got["pyplot"] is False


def test_learning_curve_png(tmp_path):
    curve = [{"episode": i + 1, "distinct_users": (i * 7) % 40} for i in range(50)]
    p = plot_learning_curve(curve, tmp_path / "sub" / "lc.png", title="t")
    assert p == tmp_path / "sub" / "lc.png"
    data = p.read_bytes()
    assert data.startswith(b"\x89PNG")
    assert int.from_bytes(data[16:20], "big") == 640 and int.from_bytes(data[20:24], "big") == 400
    assert [q.name for q in p.parent.iterdir()] == ["lc.png"]  # no temporary left
    plot_learning_curve(curve, tmp_path / "again.png", title="t")
    assert (tmp_path / "again.png").read_bytes() == data  # same curve, same bytes


def _res(policy: str, users: float, p_all: float, delay: float, **info) -> dict:
    return {
        "scenario": "paper/large_var_k4",
        "policy": policy,
        "n_users": 100,
        "n_uavs": 1,
        "slots": 67,
        "episodes": 10,
        "seed": 0,
        "policy_info": {"name": policy, **info},
        "summary": {
            "distinct_users_mean": users,
            "distinct_users_ci95": 1.0,
            "p_all_users": p_all,
            "avg_delay_mean": delay,
            "avg_delay_undefined": 0,
            "fairness_mean": 0.5,
        },
    }


def _report(
    tmp_path, preset_name: str, obs: str, dqn_users: float, reward: str = "eq1", dqn=(0.2, 12.0)
) -> str:
    from uavmulti.rl.config import preset
    from uavmulti.rl.training_reward import training_reward

    cfg = preset(preset_name, obs=obs, reward=reward)
    results = {
        "dqn": _res("dqn", dqn_users, *dqn, obs_mode=obs),
        "greedy": _res("greedy", 70.0, 0.0, 20.0),
        "lookahead": _res("lookahead", 90.0, 0.5, 10.0, horizon=2),
        "random": _res("random", 30.0, 0.0, 30.0),
    }
    info = {"train_reward": training_reward(reward).record(), "episodes_done": 5}
    return render_report(tmp_path, cfg, results, info, {"train_s": 1.0}, [])


def test_the_report_names_the_observation_kind_and_the_training_reward(tmp_path) -> None:
    text = _report(tmp_path, "generalist", "demand", 80.0, reward="coverage")
    assert "**The DQN is informed (observation `demand`" in text
    assert "trained on the reward `coverage`: new users / 10" in text
    for mode in ("paper", "team", "map"):
        text = _report(tmp_path, "default", mode, 80.0)
        assert f"**The DQN is blind (observation `{mode}`" in text
        assert "trained on the reward `eq1`" in text


def test_the_paper_claim_only_for_the_paper_preset(tmp_path) -> None:
    assert "15-20 %" not in _report(tmp_path, "default", "paper", 80.0)
    assert "**Paper:**" not in _report(tmp_path, "generalist", "demand", 80.0)
    assert "**Paper:** DQN covers 15-20 % more" in _report(tmp_path, "paper", "paper", 80.0)


def test_the_lookahead_row_and_where_a_baseline_beats_the_dqn(tmp_path) -> None:
    text = _report(tmp_path, "default", "paper", 80.0)
    rows = [ln.split(" | ")[0].strip("| ") for ln in text.splitlines() if ln.startswith("| ")]
    assert rows[1:5] == ["dqn", "greedy", "lookahead", "random"]
    beats = [ln for ln in text.splitlines() if "beats the DQN" in ln]
    assert beats == [
        "**lookahead beats the DQN** on distinct users (90.0 vs 80.0), Pr(U = 100) (0.50 vs "
        "0.20), mean first-coverage delay (10.0 vs 12.0)."
    ]
    # a DQN better than every baseline on every count: no such line
    assert "beats the DQN" not in _report(tmp_path, "default", "paper", 95.0, dqn=(0.6, 5.0))
    # the same inputs, the same text
    assert _report(tmp_path, "default", "paper", 80.0) == text


def test_the_default_baselines_include_the_planner() -> None:
    from uavmulti.analysis.report import LOOKAHEAD_HORIZON
    from uavmulti.rl.config import TrainConfig

    assert TrainConfig().baselines == ["greedy", "lookahead", "random"]
    assert LOOKAHEAD_HORIZON == 2


def test_a_family_report_states_the_family_ranges_not_one_draw(tmp_path) -> None:
    from uavmulti.rl.config import preset

    def family_res(policy: str, users: float) -> dict:
        # what evaluate() records for a family: the sizes of the last drawn scenario
        res = _res(policy, users, 0.1, 9.0, obs_mode="demand")
        res.update(scenario="families/mixed", n_uavs=3, n_users=147, slots=55)
        return res

    results = {"dqn": family_res("dqn", 80.0), "greedy": family_res("greedy", 90.0)}
    for n_uavs, team in ((None, "1–4 UAVs"), (3, "3 UAVs"), (1, "1 UAV")):
        cfg = preset("generalist", scenario="families/mixed", n_uavs=n_uavs)
        text = render_report(tmp_path, cfg, results, {"episodes_done": 5}, {"train_s": 1.0}, [])
        header = text.splitlines()[2]
        assert header.startswith(
            f"A scenario family, each episode drawn from it: {team}, 50–150 users, 20–67 slots. "
            "Evaluation: 10 episodes, seeds 0..9"
        ), header
        assert "147" not in text and "UAV(s)" not in text
        assert "Pr(U = N) 0.10 vs 0.10" in text
        assert "**greedy beats the DQN** on distinct users (90.0 vs 80.0)." in text
    # overrides of the run narrow the ranges the header names
    cfg = preset("generalist", scenario="families/mixed", overrides={"n_users": [60, 80]})
    text = render_report(tmp_path, cfg, results, {}, {"train_s": 1.0}, [])
    assert ": 1–4 UAVs, 60–80 users, 20–67 slots." in text.splitlines()[2]
    assert "(n/a episodes, n/a transitions)" in text


def test_one_scenario_report_counts_in_the_singular_for_one(tmp_path) -> None:
    text = _report(tmp_path, "default", "paper", 80.0)
    assert text.splitlines()[2].startswith("1 UAV, 100 users, 67 slots. Evaluation: 10 episodes")
    assert "Pr(U = 100) 0.20 vs 0.00" in text


def test_the_files_section_lists_only_the_folders_the_run_has(tmp_path) -> None:
    # A BenchMARL run keeps neither checkpoints nor TensorBoard logs; a DQN run keeps both.
    text = _report(tmp_path, "default", "paper", 80.0)
    assert "- `model.zip` (with `uavmulti.json`)\n" in text
    assert "checkpoints/" not in text and "tb/" not in text
    (tmp_path / "checkpoints").mkdir()
    text = _report(tmp_path, "default", "paper", 80.0)
    assert "- `model.zip` (with `uavmulti.json`), `checkpoints/`\n" in text
    (tmp_path / "tb").mkdir()
    text = _report(tmp_path, "default", "paper", 80.0)
    assert "- `model.zip` (with `uavmulti.json`), `checkpoints/`, `tb/` (TensorBoard)\n" in text


def test_the_report_says_how_the_team_was_decoded(tmp_path) -> None:
    from uavmulti.rl.config import preset

    results = {"dqn": _res("dqn", 80.0, 0.2, 12.0), "greedy": _res("greedy", 70.0, 0.0, 20.0)}
    info = {"episodes_done": 5}
    for decode, said in [
        ("argmax", "deterministic DQN (argmax Q)."),
        ("distinct", "deterministic DQN (argmax Q, the team decoded so that no two UAVs go to"),
    ]:
        cfg = preset("generalist", team_decode=decode)
        text = render_report(tmp_path, cfg, results, info, {"train_s": 1.0}, [])
        assert said in text


def test_the_best_probe_line_counts_the_probes_on_the_worlds_demonstrated_beside(tmp_path) -> None:
    from uavmulti.rl.config import preset

    results = {"dqn": _res("dqn", 80.0, 0.2, 12.0), "greedy": _res("greedy", 70.0, 0.0, 20.0)}
    best = {"distinct_users": 81.0, "timesteps": 500, "episode": 7}
    info = {"episodes_done": 5, "best_probe": best, "kept_best": True}
    for changes, said in [
        ({}, "Best probe during training (40 episodes, seeds from 10000): 81.0 users"),
        ({"demo_also": ["families/paper_like"]}, "(40 episodes, seeds from 10000)"),
        (
            {"demo_also": ["families/paper_like", "paper/mobile_k4"], "demo_also_probes": 8},
            "(40 episodes and 8 on each of families/paper_like, paper/mobile_k4, seeds from",
        ),
    ]:
        cfg = preset("generalist", **changes)
        assert said in render_report(tmp_path, cfg, results, info, {"train_s": 1.0}, [])
