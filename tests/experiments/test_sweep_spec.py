"""The sweep file: every bad case is one line naming the file and the field, before any cell."""

from __future__ import annotations

from pathlib import Path

import pytest

from uavmulti.experiments.cells import expand
from uavmulti.experiments.spec import SweepError, load_sweep

ROOT = Path(__file__).resolve().parents[2]

GOOD = """\
name: t
scenarios: [paper/large_var_k4, paper/mobile_k4]
seeds: [0, 1]
policies: [greedy, random]
evaluate: {episodes: 3, seed: 1000}
"""


def _write(tmp_path: Path, text: str) -> Path:
    p = tmp_path / "sweep.yaml"
    p.write_text(text, encoding="utf-8")
    return p


def test_good_sweep_loads(tmp_path: Path) -> None:
    sweep = load_sweep(_write(tmp_path, GOOD))
    assert [s.name for s in sweep.scenarios] == ["paper/large_var_k4", "paper/mobile_k4"]
    assert sweep.seeds == (0, 1) and sweep.episodes == 3 and sweep.eval_seed == 1000
    assert [p.label for p in sweep.policies] == ["greedy", "random"]


@pytest.mark.parametrize(
    ("change", "field"),
    [
        (("[greedy, random]", "[greedy, nope]"), "policies[1]: unknown policy 'nope'"),
        (("seeds: [0, 1]", "seeds: []"), "seeds"),
        (("seeds: [0, 1]", "seeds: [0, 0]"), "seeds: 0 is given twice"),
        (("seeds: [0, 1]", "seeds: [-1]"), "seeds[0]"),
        (("seeds: [0, 1]", "seeds: ['0']"), "seeds[0]"),
        (("paper/mobile_k4]", "paper/no_such]"), "scenarios[1]: paper/no_such: no such scenario"),
        (("episodes: 3", "episodes: 0"), "evaluate.episodes"),
        (("episodes: 3", "episodes: 2.5"), "evaluate.episodes"),
        (("episodes: 3", "episodes: true"), "evaluate.episodes"),
        (("seed: 1000", "seed: 1000, bogus: 1"), "evaluate.bogus: unknown field"),
        (("name: t", "name: t\nextra: 1"), "extra: unknown field"),
        (("name: t\n", ""), "name: required field is missing"),
        (("name: t", "name: 'a b'"), "name"),
        (("[greedy, random]", "[]"), "policies"),
        (("[greedy, random]", "[greedy, greedy]"), "label 'greedy' is given twice"),
        (("[greedy, random]", "[{policy: dqn}]"), "policies[0]: a dqn policy needs train"),
        (
            ("[greedy, random]", "[{policy: dqn, train: {episodes: 0}}]"),
            "policies[0].train: episodes: expected a positive number",
        ),
        (
            ("[greedy, random]", "[{policy: dqn, train: {bogus: 1}}]"),
            "policies[0].train.bogus: unknown training option",
        ),
        (
            ("[greedy, random]", "[{policy: dqn, train: {seed: 3}}]"),
            "policies[0].train.seed: set by the sweep",
        ),
        (
            ("[greedy, random]", "[{policy: dqn, train: {preset: nope}}]"),
            "policies[0].train: preset: unknown preset 'nope'",
        ),
        (
            ("[greedy, random]", "[{policy: greedy, train: {episodes: 3}}]"),
            "policies[0].train: only a dqn or learned policy is trained",
        ),
        (
            ("[greedy, random]", "[{policy: learned, train: {timesteps: 99}}]"),
            "policies[0].algo: a trained learned policy needs one of dqn, ppo, maskable_ppo",
        ),
        (
            ("[greedy, random]", "[{policy: learned, algo: a2c, train: {}}]"),
            "policies[0].algo: unknown learner 'a2c'",
        ),
        (
            ("[greedy, random]", "[{policy: learned, algo: 3, train: {}}]"),
            "policies[0].algo: unknown learner 3",
        ),
        (
            ("[greedy, random]", "[{policy: dqn, algo: ppo, train: {}}]"),
            "policies[0].algo: only a trained learned policy names its learner",
        ),
        (
            ("[greedy, random]", "[{policy: learned, algo: ppo, options: {model: m.zip}}]"),
            "policies[0].algo: only a trained learned policy names its learner",
        ),
        (
            ("[greedy, random]", "[{policy: dqn, train: {algo: ppo}}]"),
            "policies[0].train.algo: name the learner beside the policy",
        ),
        (
            ("[greedy, random]", "[{policy: learned, algo: ppo, train: {lr: 0.01}}]"),
            "policies[0].train.lr: not a setting of the learner ppo",
        ),
        (
            ("[greedy, random]", "[{policy: dqn, train: {ppo_epochs: 2}}]"),
            "policies[0].train.ppo_epochs: not a setting of the learner dqn",
        ),
        (
            ("[greedy, random]", "[{policy: learned, algo: ppo, train: {ppo_lr: -1}}]"),
            "policies[0].train: ppo_lr: expected a finite number > 0",
        ),
        (
            ("[greedy, random]", "[{policy: learned, algo: ppo, train: {preset: generalist}}]"),
            "policies[0].train: demo_episodes: learning from demonstrations is for --algo dqn",
        ),
        (
            ("[greedy, random]", "[{policy: learned, algo: ppo, train: {}, options: {model: x}}]"),
            "policies[0].options.model: not an option a learned cell takes",
        ),
        (("[greedy, random]", "[{policy: learned}]"), "policies[0]: a learned policy needs train"),
        (
            ("[greedy, random]", "[{policy: lookahead, options: {depth: 2}}]"),
            "policies[0].options: lookahead: unknown option 'depth'",
        ),
        (
            ("[greedy, random]", "[{policy: greedy, scenarios: [paper/small_var_k4]}]"),
            "policies[0].scenarios[0]",
        ),
        (("seeds: [0, 1]", "seeds: [0, 1]\nn_uavs: [0]"), "n_uavs[0]"),
        (("seeds: [0, 1]", "seeds: [0, 1]\nseeds: [2]"), "duplicate key 'seeds'"),
        (
            ("[greedy, random]", "[{policy: dqn, options: {model: absent.zip}}]"),
            "policies[0].options.model: absent.zip: no such file",
        ),
    ],
)
def test_bad_sweep_is_one_line_naming_file_and_field(
    tmp_path: Path, change: tuple[str, str], field: str
) -> None:
    old, new = change
    assert old in GOOD
    path = _write(tmp_path, GOOD.replace(old, new, 1))
    with pytest.raises(SweepError) as info:
        load_sweep(path)
    msg = str(info.value)
    assert "\n" not in msg
    assert msg.startswith(str(path)), msg
    assert field in msg, msg


def test_missing_or_non_mapping_file(tmp_path: Path) -> None:
    with pytest.raises(SweepError, match="cannot read file"):
        load_sweep(tmp_path / "absent.yaml")
    with pytest.raises(SweepError, match="expected a mapping"):
        load_sweep(_write(tmp_path, "- 1\n"))


def test_scenario_path_relative_to_the_sweep_file(tmp_path: Path) -> None:
    src = ROOT / "uavmulti" / "scenarios" / "paper" / "mobile_k4.yaml"
    (tmp_path / "mine.yaml").write_text(src.read_text(encoding="utf-8"), encoding="utf-8")
    sweep = load_sweep(_write(tmp_path, GOOD.replace("paper/mobile_k4]", "mine.yaml]")))
    assert sweep.scenarios[1].source == str((tmp_path / "mine.yaml").resolve())


@pytest.mark.parametrize(("name", "cells"), [("tiny", 16), ("paper", 160)])
def test_bundled_sweeps_are_valid(name: str, cells: int) -> None:
    sweep = load_sweep(ROOT / "sweeps" / f"{name}.yaml")
    assert len(expand(sweep)) == cells


def test_paper_sweep_has_the_paper_policies() -> None:
    sweep = load_sweep(ROOT / "sweeps" / "paper.yaml")
    assert {s.name for s in sweep.scenarios} == {
        f"paper/{v}_k{k}" for v in ("large_var", "small_var", "mobile") for k in (4, 8)
    }
    assert len(sweep.seeds) == 5
    by = {p.label: p for p in sweep.policies}
    assert set(by) == {"dqn-paper", "dqn-default", "dqn-rnn", "greedy", "random", "oracle"}
    assert by["dqn-paper"].train == {"preset": "paper"}
    assert by["dqn-rnn"].train is not None and by["dqn-rnn"].train["net"] == "rnn"
    assert by["dqn-rnn"].scenarios == ("paper/mobile_k4", "paper/mobile_k8")


@pytest.mark.parametrize(
    ("algo", "module", "extra"),
    [
        ("mappo", "benchmarl", 'BenchMARL: pip install "uavmulti[marl]"'),
        ("maskable_ppo", "sb3_contrib", 'sb3-contrib: pip install "uavmulti[maskable]"'),
    ],
)
def test_a_learner_whose_extra_is_missing_is_refused_in_one_line(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, algo: str, module: str, extra: str
) -> None:
    monkeypatch.setitem(__import__("sys").modules, module, None)  # hidden, installed or not
    text = GOOD.replace("[greedy, random]", f"[{{policy: learned, algo: {algo}, train: {{}}}}]")
    path = _write(tmp_path, text)
    with pytest.raises(SweepError) as info:
        load_sweep(path)
    assert str(info.value) == f"{path}: policies[0].algo {algo} needs {extra}"
