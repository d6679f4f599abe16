"""The check of every cell before any runs: ids that never collide, names that fit, training
and model options, and the size of the evaluation."""

from __future__ import annotations

import json
import re
import string
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from uavmulti.cli.app import main
from uavmulti.experiments import cells as cells_module
from uavmulti.experiments import check
from uavmulti.experiments.cells import expand, run_cell
from uavmulti.experiments.check import MAX_EPISODE_BYTES, check_sweep
from uavmulti.experiments.runner import run_sweep
from uavmulti.experiments.spec import MAX_NAME, SweepError, id_part, load_sweep, slug
from uavmulti.experiments.store import CELLS
from uavmulti.experiments.table import read_table
from uavmulti.scenario import SCENARIO_DIR

BASE = """\
name: t
scenarios: [paper/large_var_k4]
seeds: [0]
policies: [{policy}]
evaluate: {{episodes: {episodes}}}
"""


def _file(tmp_path: Path, policy: str = "greedy", episodes: int = 2, text: str | None = None):
    path = tmp_path / "t.yaml"
    path.write_text(text or BASE.format(policy=policy, episodes=episodes), encoding="utf-8")
    return path


def _scenario_named(tmp_path: Path, name: str, file: str) -> None:
    text = (SCENARIO_DIR / "paper" / "large_var_k4.yaml").read_text(encoding="utf-8")
    (tmp_path / file).write_text(text.replace("name: paper/large_var_k4", f"name: {name}", 1))


# ------------------------------------------------------------------------------------- cell ids

COLLIDING = """\
name: t
scenarios: [p.yaml, pq.yaml]
seeds: [0]
policies:
  - {policy: greedy, label: q__k1__random, scenarios: [p.yaml]}
  - {policy: random, scenarios: [pq.yaml]}
evaluate: {episodes: 2}
"""

PART = st.text(string.ascii_letters + string.digits + "_.-", min_size=1, max_size=8)


@given(PART, PART, PART, PART)
def test_cell_ids_are_injective(s1: str, l1: str, s2: str, l2: str) -> None:
    a = f"{id_part(s1)}__k1__{id_part(l1)}__s0"
    b = f"{id_part(s2)}__k1__{id_part(l2)}__s0"
    assert (a == b) == ((s1, l1) == (s2, l2))
    # the parts can be read back: the separator only ever stands between them
    assert a.split("__") == [id_part(s1), "k1", id_part(l1), "s0"]


def test_plain_names_keep_their_ids() -> None:
    assert id_part("paper/large_var_k4") == "paper-large_var_k4"
    assert id_part("dqn-default") == "dqn-default"
    assert id_part(".tmp-x") == ".tmp-x"
    assert id_part("a__b") == "a++b" and id_part("_a") == "+a" and id_part("b_") == "b+"


@pytest.mark.slow
def test_colliding_names_get_their_own_cells_and_resume(tmp_path: Path) -> None:
    # before: "p" with the greedy label "q__k1__random" and "p__k1__q" with random both gave
    # p__k1__q__k1__random__s0, so greedy's numbers sat under random's row
    _scenario_named(tmp_path, "p", "p.yaml")
    _scenario_named(tmp_path, "p__k1__q", "pq.yaml")
    sweep = load_sweep(_file(tmp_path, text=COLLIDING))
    ids = [c.id for c in expand(sweep)]
    assert ids == ["p__k1__q++k1++random__s0", "p++k1++q__k1__random__s0"]
    out = tmp_path / "run"
    assert run_sweep(sweep, out, workers=1, log=None).complete
    rows = read_table(out / "table.csv")
    assert [(r["cell"], r["policy"]) for r in rows] == [
        (ids[0], "q__k1__random"),
        (ids[1], "random"),
    ]
    ran = [json.loads((out / CELLS / i / "results.json").read_text())["policy"] for i in ids]
    assert ran == ["greedy", "random"]
    again = run_sweep(sweep, out, workers=1, log=None)
    assert sorted(again.skipped) == sorted(ids) and again.computed == []


def test_cells_sharing_an_id_would_be_refused(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # the ids of the colliding case without the escaping: the check refuses them up front
    _scenario_named(tmp_path, "p", "p.yaml")
    _scenario_named(tmp_path, "p__k1__q", "pq.yaml")
    sweep = load_sweep(_file(tmp_path, text=COLLIDING))
    monkeypatch.setattr(cells_module, "id_part", slug)
    with pytest.raises(SweepError, match=r"t\.yaml: the cells \(p, q__k1__random\) and "):
        check_sweep(sweep)


def test_a_file_name_too_long_is_refused_before_any_cell(tmp_path: Path) -> None:
    label = "l" * (MAX_NAME - len("paper-large_var_k4__k1____s0") + 1)
    sweep = load_sweep(_file(tmp_path, f"{{policy: greedy, label: {label}}}"))
    with pytest.raises(SweepError, match=r"policies\[0\]\.label: the file name .* 256 bytes"):
        check_sweep(sweep)
    ok = load_sweep(_file(tmp_path, f"{{policy: greedy, label: {label[:-1]}}}"))
    check_sweep(ok)  # 255 bytes: fits


# ------------------------------------------------------------------------- options, up front


@pytest.mark.parametrize(
    ("policy", "message"),
    [
        (
            "{policy: dqn, train: {buffer_size: 100000000000, episodes: 2}}",
            r"policies\[0\]\.train: paper/large_var_k4: buffer_size: 100000000000 transitions "
            r"of \(10, 5\) observations need about 38.2 TiB, more than this machine's",
        ),
        (
            "{policy: dqn, train: {lr: .inf, episodes: 2}}",
            r"policies\[0\]\.train: lr: expected a finite number, got inf",
        ),
        (
            "{policy: dqn, train: {episodes: 2, lr_final: .nan}}",
            r"policies\[0\]\.train: lr_final: expected a finite number, got nan",
        ),
        (
            "{policy: dqn, options: {model: bad.zip}}",
            r"policies\[0\]\.options: paper/large_var_k4: model .*bad.zip: not a model zip",
        ),
    ],
)
def test_bad_options_are_refused_in_one_line_before_any_cell(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], policy: str, message: str
) -> None:
    (tmp_path / "bad.zip").write_bytes(b"not a zip")
    path, out = _file(tmp_path, policy), tmp_path / "out"
    assert main(["sweep", str(path), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1, err
    assert err.startswith(f"uavmulti: error: {path}: ")
    assert re.search(message, err), err
    assert not out.exists()


def test_a_family_dqn_without_a_team_size_is_refused(tmp_path: Path) -> None:
    text = BASE.format(policy="{policy: dqn, train: {episodes: 2}}", episodes=2).replace(
        "paper/large_var_k4", "families/mixed"
    )
    with pytest.raises(SweepError, match=r"policies\[0\]\.train: families/mixed: n_uavs: the"):
        check_sweep(load_sweep(_file(tmp_path, text=text)))


def test_a_benchmarl_learner_on_another_network_is_refused(tmp_path: Path) -> None:
    pytest.importorskip("benchmarl")
    text = BASE.format(policy="{policy: learned, algo: mappo, train: {net: cnn}}", episodes=2)
    with pytest.raises(SweepError) as info:
        check_sweep(load_sweep(_file(tmp_path, text=text)))
    assert "policies[0].train: paper/large_var_k4: net cnn: --algo mappo trains an mlp" in str(
        info.value
    )


def test_cuda_without_a_gpu_is_refused(tmp_path: Path) -> None:
    torch = pytest.importorskip("torch")
    if torch.cuda.is_available():
        pytest.skip("this machine has a CUDA GPU")
    for policy, field in [
        ("{policy: dqn, train: {device: cuda, episodes: 2}}", "train"),
        ("{policy: dqn, train: {episodes: 2}, options: {device: cuda}}", "options.device"),
    ]:
        with pytest.raises(SweepError, match=rf"policies\[0\]\.{field}: .*'cuda' asked for"):
            check_sweep(load_sweep(_file(tmp_path, policy)))


# ------------------------------------------------------------------------- evaluation budget


def test_a_huge_evaluation_is_estimated_and_refused(tmp_path: Path) -> None:
    sweep = load_sweep(_file(tmp_path, episodes=10**9))
    with pytest.raises(SweepError, match=r"evaluate\.episodes: 1,000,000,000 episodes per cell "):
        check_sweep(sweep)
    estimate = check_sweep(sweep, allow_large=True)
    assert estimate.startswith("1 cell, 1,000,000,000 evaluation episodes: about ")
    # one line of the episodes file of paper/large_var_k4 is about a kilobyte: ~1 TB in all
    size = float(estimate.split("about ")[1].split(" GiB")[0].replace(",", ""))
    assert 500 < size < 2000


def test_the_estimate_matches_what_a_cell_writes(tmp_path: Path) -> None:
    sweep = load_sweep(_file(tmp_path, episodes=3))
    line, _ = check._episode_cost(sweep.scenarios[0].source, None, sweep.eval_seed)
    # the random policy's line against greedy's: the same fields, numbers of similar width
    files = run_cell(expand(sweep)[0], str(tmp_path))
    written = len(files["results.episodes.jsonl"]) / 3
    assert 0.8 < line / written < 1.25
    assert MAX_EPISODE_BYTES == 20 << 30


@pytest.mark.slow
def test_allow_large_lets_the_cli_pass_the_bound(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(check, "MAX_EPISODE_BYTES", 100)  # two episodes pass it
    path, out = _file(tmp_path), tmp_path / "out"
    assert main(["sweep", str(path), "--out", str(out), "--workers", "1"]) == 2
    assert "--allow-large" in capsys.readouterr().err and not out.exists()
    argv = ["sweep", str(path), "--out", str(out), "--workers", "1", "--allow-large"]
    assert main(argv) == 0
    assert "1 cell, 2 evaluation episodes: about" in capsys.readouterr().err
    assert (out / CELLS).is_dir()
