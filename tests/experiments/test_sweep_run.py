"""Running sweeps: resume recomputes nothing finished; the table is the same on every backend
and worker count (wall times aside); the summary's statistics."""

from __future__ import annotations

import json
import math
import shutil
from pathlib import Path

import pytest

from uavmulti.experiments import runner
from uavmulti.experiments.aggregate import bootstrap_ci, iqm, stratified_bootstrap_ci
from uavmulti.experiments.cells import expand
from uavmulti.experiments.runner import run_sweep
from uavmulti.experiments.spec import load_sweep
from uavmulti.experiments.store import CELLS, WORK, write_cell
from uavmulti.experiments.table import read_table

TINY = """\
name: tiny
scenarios: [paper/large_var_k4, paper/mobile_k4]
seeds: [0, 1]
policies: [greedy, random]
evaluate: {episodes: 3, seed: 1000}
"""


def _sweep(tmp_path: Path, text: str = TINY):
    p = tmp_path / "tiny.yaml"
    p.write_text(text, encoding="utf-8")
    return load_sweep(p)


def _mtimes(out: Path) -> dict[str, int]:
    return {str(p.relative_to(out)): p.stat().st_mtime_ns for p in (out / CELLS).rglob("*")}


@pytest.mark.slow
def test_resume_recomputes_nothing_finished(tmp_path: Path) -> None:
    sweep = _sweep(tmp_path)
    out = tmp_path / "run"
    cells = expand(sweep)
    # an interrupted run: two cells finished, one left half-written in its temporary folder
    first = run_sweep(sweep, out, workers=1, log=None)
    assert first.complete and len(first.computed) == 8
    table = (out / "table.csv").read_bytes()
    keep = {cells[0].id, cells[5].id}
    for c in cells:
        if c.id not in keep:
            shutil.rmtree(out / CELLS / c.id)
    (out / WORK / "uavmulti-cell-dead_1").mkdir(parents=True)  # a killed worker's folder
    before = _mtimes(out)
    second = run_sweep(sweep, out, workers=1, log=None)
    assert sorted(second.skipped) == sorted(keep)
    assert sorted(second.computed) == sorted(c.id for c in cells if c.id not in keep)
    after = _mtimes(out)
    for c in keep:  # the finished cells were not touched
        for name, t in before.items():
            if name.startswith(c):
                assert after[name] == t
    assert not (out / WORK).exists()
    assert read_table(out / "table.csv", drop_wall=True) == read_table_bytes(table, tmp_path)
    third = run_sweep(sweep, out, workers=1, log=None)
    assert third.computed == [] and len(third.skipped) == 8
    assert _mtimes(out) == after


def read_table_bytes(data: bytes, tmp_path: Path) -> list[dict[str, str]]:
    p = tmp_path / "copy.csv"
    p.write_bytes(data)
    return read_table(p, drop_wall=True)


def test_changed_sweep_under_the_same_id_is_refused(tmp_path: Path) -> None:
    sweep = _sweep(tmp_path)
    out = tmp_path / "run"
    cell = expand(sweep)[0]
    other = json.loads(json.dumps(cell.definition()))
    other["episodes"] = 99
    write_cell(out, cell.id, {"cell.json": json.dumps({"cell": other}).encode()})
    with pytest.raises(ValueError, match=r"computed with other settings \(episodes\)"):
        run_sweep(sweep, out, workers=1, log=None)


def test_out_that_is_a_file_is_refused(tmp_path: Path) -> None:
    (tmp_path / "f").write_text("x")
    with pytest.raises(ValueError, match="not a folder"):
        run_sweep(_sweep(tmp_path), tmp_path / "f", log=None)


@pytest.mark.slow
def test_one_and_two_local_workers_give_the_same_table(tmp_path: Path) -> None:
    text = TINY.replace(
        "policies: [greedy, random]",
        "policies: [greedy, random, {policy: dqn, train: {episodes: 3, eval_every: 0}}]",
    )
    sweep = _sweep(tmp_path, text)
    run_sweep(sweep, tmp_path / "w1", workers=1, log=None)
    run_sweep(sweep, tmp_path / "w2", workers=2, log=None)
    t1 = read_table(tmp_path / "w1" / "table.csv", drop_wall=True)
    t2 = read_table(tmp_path / "w2" / "table.csv", drop_wall=True)
    assert len(t1) == 12 and t1 == t2
    assert "train_wall_s" in read_table(tmp_path / "w1" / "table.csv")[0]
    for c in expand(sweep):
        a = (tmp_path / "w1" / CELLS / c.id / "results.json").read_bytes()
        assert a == (tmp_path / "w2" / CELLS / c.id / "results.json").read_bytes()
    dqn = tmp_path / "w1" / CELLS / "paper-mobile_k4__k1__dqn-default__s1"
    assert (dqn / "model.zip").is_file()
    info = json.loads((dqn / "results.json").read_text())["policy_info"]
    assert info["model"] == "model.zip"
    summary = (tmp_path / "w1" / "summary.md").read_text()
    assert summary == (tmp_path / "w2" / "summary.md").read_text()
    figures = sorted((tmp_path / "w1" / "figures").glob("*.png"))
    assert len(figures) == 2 * 3  # per scenario: learning curves, ccdf, delay cdf
    for fig in figures:  # the same bytes on 1 and 2 workers
        assert fig.read_bytes() == (tmp_path / "w2" / "figures" / fig.name).read_bytes()
    assert "| paper/mobile_k4 | 1 | dqn-default | 2 |" in summary


@pytest.mark.slow
def test_ray_gives_the_same_table_as_local(tmp_path: Path) -> None:
    pytest.importorskip("ray", reason="ray is not installed (the ray backend is optional)")
    sweep = _sweep(tmp_path)
    run_sweep(sweep, tmp_path / "local", workers=1, log=None)
    outcome = run_sweep(sweep, tmp_path / "ray", backend="ray", workers=2, log=None)
    assert outcome.complete and not outcome.failed
    assert read_table(tmp_path / "ray" / "table.csv", drop_wall=True) == read_table(
        tmp_path / "local" / "table.csv", drop_wall=True
    )


def test_bad_backend_arguments(tmp_path: Path) -> None:
    sweep = _sweep(tmp_path)
    with pytest.raises(ValueError, match="unknown backend 'spark'"):
        run_sweep(sweep, tmp_path / "o", backend="spark", log=None)
    with pytest.raises(ValueError, match="--address is for --backend ray"):
        run_sweep(sweep, tmp_path / "o2", address="auto", log=None)


def test_iqm_and_bootstrap() -> None:
    assert iqm([1, 2, 3, 4, 100]) == 3.0  # one value cut at each end
    assert iqm([1, 2, 3, 4, 5, 6, 7, 1000]) == 4.5
    assert math.isnan(iqm([]))
    lo, hi = bootstrap_ci([1.0, 2.0, 3.0, 4.0])
    assert 1.0 <= lo < 2.5 < hi <= 4.0
    assert bootstrap_ci([1.0, 2.0, 3.0, 4.0]) == (lo, hi)  # a fixed generator
    assert all(math.isnan(v) for v in bootstrap_ci([5.0]))
    # stratified: a scenario's values never mix with another's: constant groups, no spread
    assert stratified_bootstrap_ci([[1.0, 1.0], [3.0, 3.0]]) == (2.0, 2.0)


@pytest.mark.slow
def test_a_failing_cell_is_reported_and_the_others_finish(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # the check before the run refuses such a model; skipped here, the cell fails in its worker
    monkeypatch.setattr(runner, "check_sweep", lambda sweep, allow_large=False: "")
    (tmp_path / "broken.zip").write_bytes(b"not a model")
    text = TINY.replace(
        "policies: [greedy, random]",
        "policies: [greedy, {policy: dqn, label: broken, options: {model: broken.zip}}]",
    ).replace("seeds: [0, 1]", "seeds: [0]")
    sweep = _sweep(tmp_path, text)
    assert sweep.policies[1].options["model"] == str((tmp_path / "broken.zip").resolve())
    outcome = run_sweep(sweep, tmp_path / "run", workers=2, log=None)
    assert not outcome.complete
    assert sorted(outcome.failed) == [
        "paper-large_var_k4__k1__broken__s0",
        "paper-mobile_k4__k1__broken__s0",
    ]
    assert all("\n" not in m for m in outcome.failed.values())
    assert len(outcome.computed) == 2
    assert [r["policy"] for r in read_table(tmp_path / "run" / "table.csv")] == ["greedy"] * 2


@pytest.mark.slow
def test_dqn_trained_on_another_observation_is_evaluated_on_it(tmp_path: Path) -> None:
    text = TINY.replace(
        "policies: [greedy, random]",
        "policies: [{policy: dqn, train: {episodes: 3, eval_every: 0, obs: demand}}]",
    ).replace("seeds: [0, 1]", "seeds: [0]")
    outcome = run_sweep(_sweep(tmp_path, text), tmp_path / "run", workers=1, log=None)
    assert outcome.complete and not outcome.failed, outcome.failed
    res = json.loads(
        (
            tmp_path / "run" / CELLS / "paper-mobile_k4__k1__dqn-default__s0" / "results.json"
        ).read_text()
    )
    assert res["overrides"] == {"obs": "demand"}


SMALL = """\
name: small
scenarios: [paper/large_var_k4]
seeds: [0, 1, 2]
policies: [greedy]
evaluate: {episodes: 1, seed: 1000}
"""


def test_resume_computes_exactly_the_unfinished_cells(tmp_path: Path) -> None:
    """The fast guard of resume: of three cells, the one removed and the one left half-written
    are computed again, the finished one is skipped, and the sweep ends complete."""
    sweep = _sweep(tmp_path, SMALL)
    out = tmp_path / "run"
    cells = expand(sweep)
    first = run_sweep(sweep, out, workers=1, log=None)
    assert first.complete and sorted(first.computed) == sorted(c.id for c in cells)
    results = {c.id: (out / CELLS / c.id / "results.json").read_bytes() for c in cells}
    shutil.rmtree(out / CELLS / cells[1].id)  # lost
    # half-written: a cell's staging folder in the sweep's work folder, as a killed run leaves it
    (out / WORK).mkdir(exist_ok=True)
    shutil.move(out / CELLS / cells[2].id, out / WORK / "stage-00000000deadbeef")
    lines: list[str] = []
    second = run_sweep(sweep, out, workers=1, log=lines.append)
    assert second.skipped == [cells[0].id]
    assert sorted(second.computed) == sorted([cells[1].id, cells[2].id])
    assert second.complete and not second.failed
    assert not (out / WORK).exists()  # the staging folder is gone
    for c in cells:  # recomputed the same, bit for bit
        assert (out / CELLS / c.id / "results.json").read_bytes() == results[c.id]
    assert "removed the unfinished cells of an interrupted run" in lines
    assert any(line.startswith("1 of 3 cells already finished") for line in lines)
    assert len(read_table(out / "table.csv")) == 3


def test_run_sweep_stops_its_backend_after_a_failure_on_one_worker_by_default(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """One local worker unless told otherwise, and the backend's outcomes are closed (its
    workers stopped) when writing a cell fails halfway; nothing is left half-written."""
    import uavmulti.experiments.runner as runner_mod

    sweep = _sweep(tmp_path, SMALL)
    seen: dict[str, object] = {}

    class Outcomes:
        def __init__(self, cells, backend, workers, address, workdir, stop=None):
            seen.update(backend=backend, workers=workers)
            self.items = iter([(c, {"x": b"1"}, None) for c in cells])

        def __iter__(self):
            return self.items

        def close(self) -> None:
            seen["closed"] = True

    def broken_write(out, cell_id, files):
        raise OSError("disk full")

    monkeypatch.setattr(runner_mod, "run_cells", Outcomes)
    monkeypatch.setattr(runner_mod, "write_cell", broken_write)
    with pytest.raises(OSError, match="disk full"):
        run_sweep(sweep, tmp_path / "run", log=None)
    assert seen == {"backend": "local", "workers": 1, "closed": True}
    assert not list((tmp_path / "run" / CELLS).glob(".tmp-*"))


@pytest.mark.slow
def test_every_learner_trains_in_its_cell_and_resume_keeps_it(tmp_path: Path) -> None:
    """``{policy: learned, algo: ..., train: {...}}`` cells train their learner, evaluate its
    model as ``--policy learned`` does, aggregate beside the DQN's, and are never recomputed."""
    algos = ["ppo", "maskable_ppo"]
    for algo, module in [("mappo", "benchmarl"), ("vdn", "benchmarl")]:
        try:
            __import__(module)
        except ImportError:
            continue
        algos.append(algo)
    learned = "".join(
        f"  - {{policy: learned, algo: {a}, train: {{timesteps: 300, n_envs: 1, eval_every: 0}}}}\n"
        for a in algos
    )
    text = (
        "name: learners\nscenarios: [multi/k8_four_uavs]\nseeds: [0]\npolicies:\n  - greedy\n"
        "  - {policy: dqn, train: {timesteps: 300, n_envs: 1, eval_every: 0}}\n"
        f"{learned}evaluate: {{episodes: 2, seed: 7}}\n"
    )
    sweep = _sweep(tmp_path, text)
    out = tmp_path / "run"
    first = run_sweep(sweep, out, workers=1, log=None)
    assert first.complete and len(first.computed) == 2 + len(algos)
    for algo in ["dqn", *algos]:
        cell = out / CELLS / f"multi-k8_four_uavs__k4__{algo}-default__s0"
        assert (cell / "model.zip").is_file() and (cell / "learning_curve.csv").is_file()
        results = json.loads((cell / "results.json").read_text())
        assert results["policy"] == algo and results["policy_info"]["model"] == "model.zip"
        info = json.loads((cell / "train_info.json").read_text())
        assert info["config"]["algo"] == algo and info["timesteps"] >= 300
        assert json.loads((cell / "cell.json").read_text())["train_wall_s"] > 0
    rows = read_table(out / "table.csv", drop_wall=True)
    assert [r["policy"] for r in rows] == [
        "greedy",
        "dqn-default",
        *(f"{a}-default" for a in algos),
    ]
    summary = (out / "summary.md").read_text()
    for algo in algos:
        assert f"| multi/k8_four_uavs | 4 | {algo}-default | 1 |" in summary
    before = _mtimes(out)
    again = run_sweep(sweep, out, workers=1, log=None)
    assert again.computed == [] and _mtimes(out) == before


_STOPPED_IN_A_FIGURE = """\
import os, signal, sys
from pathlib import Path
from matplotlib.figure import Figure
from uavmulti.experiments import runner
from uavmulti.experiments.spec import load_sweep

signals = int(sys.argv[3])
draw = Figure.savefig

def savefig(self, fname, **kwargs):
    global signals
    assert Path(fname).is_file()  # the temporary beside the figure, still empty
    while signals:
        signals -= 1
        os.kill(os.getpid(), signal.SIGTERM)  # `timeout`, a batch scheduler
    draw(self, fname, **kwargs)

Figure.savefig = savefig
try:
    runner.aggregate_sweep(load_sweep(sys.argv[1]), sys.argv[2])
except KeyboardInterrupt:
    sys.exit(130)
"""


@pytest.mark.slow
@pytest.mark.parametrize("signals", [1, 2])
def test_sigterm_in_the_middle_of_a_figure_of_aggregate_only_leaves_no_temporary(
    tmp_path: Path, signals: int
) -> None:
    """One SIGTERM: the aggregate is written whole, then the command stops; a second one
    stops it at once, inside the figure, whose temporary is removed."""
    import subprocess
    import sys

    from sweep_fixture import PAPER, fake_sweep, sweep_file

    sweep = sweep_file(tmp_path, PAPER)
    out = tmp_path / "out"
    fake_sweep(sweep, out)
    script = [sys.executable, "-c", _STOPPED_IN_A_FIGURE, str(tmp_path / "sweep.yaml")]
    r = subprocess.run(
        [*script, str(out), str(signals)], capture_output=True, text=True, timeout=120
    )
    assert r.returncode == 130, r.stderr
    assert (out / "table.csv").is_file()  # written before the figures
    assert [p.name for p in out.rglob("*") if ".tmp" in p.name] == []  # no temporary anywhere
    figures = sorted((out / "figures").iterdir())
    assert all(f.read_bytes().startswith(b"\x89PNG") for f in figures)
    whole = sorted(p.name for p in figures)
    if signals == 1:  # every figure (3 scenarios × 3 kinds), and the summary
        assert len(whole) == 9 and (out / "summary.md").is_file(), whole
    else:
        assert whole == []  # stopped in the first figure
