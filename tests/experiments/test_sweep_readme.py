"""README tables generated from committed results: the committed README and the fixture are
what their results give, the block is rewritten in place, and bad inputs are one line."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest
from sweep_fixture import README_FIXTURE, RESULTS_FIXTURE, fake_sweep, sweep_file

from uavmulti.cli.app import main
from uavmulti.experiments.readme import (
    collect,
    current_block,
    pending_block,
    readme_block,
    replace_block,
    update_readme,
)
from uavmulti.experiments.runner import aggregate_sweep

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.parametrize("name", ["paper", "radio", "radio_models", "learners", "learners_city"])
def test_the_committed_readme_block_is_what_the_committed_results_give(name: str) -> None:
    readme = ROOT / "README.md"
    results = ROOT / "docs" / "results" / name
    block = current_block(readme.read_text(encoding="utf-8"), name, readme)
    assert block == readme_block(results, readme, name), (
        f"README.md's {name} block is not what docs/results/{name} gives: run "
        f"`uavmulti sweep-readme docs/results/{name} README.md`"
    )
    if not results.exists():
        assert block == pending_block(results, readme, name)


def test_the_fixture_readme_block_is_what_the_fixture_results_give() -> None:
    text = README_FIXTURE.read_text(encoding="utf-8")
    block = current_block(text, "paper_results", README_FIXTURE)
    assert block == readme_block(RESULTS_FIXTURE, README_FIXTURE, "paper_results")
    # the block carries the tables of the committed files, links relative to the README
    repro = (RESULTS_FIXTURE / "reproduction.md").read_text(encoding="utf-8")
    claims = [x for x in repro.split("## Claims")[1].split("## ")[0].splitlines() if x[:1] == "|"]
    assert claims and all(line in block.splitlines() for line in claims)
    assert "](paper_results/figures/paper-mobile_k4__k1__ccdf.png)" in block
    assert "[reproduction.md](paper_results/reproduction.md)" in block
    assert "## The same claims with" not in block  # that section stays in reproduction.md


def _copy(tmp_path: Path) -> tuple[Path, Path]:
    results = tmp_path / "paper_results"
    shutil.copytree(RESULTS_FIXTURE, results)
    readme = tmp_path / README_FIXTURE.name  # the block names the README
    shutil.copy(README_FIXTURE, readme)
    return results, readme


def test_block_rewritten_in_place_and_check(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    results, readme = _copy(tmp_path)
    good = readme.read_bytes()
    assert not update_readme(results, readme, "paper_results")  # up to date: untouched
    edited = good.replace(b"| holds |", b"| holds, typed by hand |", 1)
    assert edited != good
    readme.write_bytes(edited)
    args = ["sweep-readme", str(results), str(readme)]
    assert main([*args, "--check"]) == 1
    assert "block differs" in capsys.readouterr().err
    assert readme.read_bytes() == edited  # --check writes nothing
    assert main(args) == 0
    assert readme.read_bytes() == good  # the text around the block is kept byte for byte
    assert main([*args, "--check"]) == 0
    # a changed result changes the block
    repro = results / "reproduction.md"
    repro.write_text(repro.read_text().replace("| holds |", "| HOLDS |", 1), encoding="utf-8")
    assert update_readme(results, readme, "paper_results")
    assert b"| HOLDS |" in readme.read_bytes()


def test_marker_errors_are_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = Path("R.md")
    with pytest.raises(ValueError, match=r"R\.md: expected one line <!-- sweep:x:begin -->"):
        replace_block("no markers\n", "x", "b", path)
    twice = "<!-- sweep:x:begin -->\n<!-- sweep:x:end -->\n<!-- sweep:x:begin -->\n"
    with pytest.raises(ValueError, match=r"\(found 2 and 1\)"):
        current_block(twice, "x", path)
    with pytest.raises(ValueError, match="comes before"):
        current_block("<!-- sweep:x:end -->\n<!-- sweep:x:begin -->\n", "x", path)
    assert replace_block("a\n<!-- sweep:x:begin -->\nold\n<!-- sweep:x:end -->\nz\n", "x", "n") == (
        "a\n<!-- sweep:x:begin -->\nn\n<!-- sweep:x:end -->\nz\n"
    )
    results, readme = _copy(tmp_path)
    for argv, text in [
        (["sweep-readme", str(results), str(readme), "--name", "other"], "sweep:other:begin"),
        (["sweep-readme", str(results), str(tmp_path / "absent.md")], "absent.md: no such file"),
        (
            ["sweep-readme", str(results), str(readme), "--from", str(tmp_path)],
            "not a sweep folder (no table.csv)",
        ),
        (
            ["sweep-readme", str(results), str(readme), "--from", str(tmp_path), "--check"],
            "give one of them",
        ),
    ]:
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and err.startswith("uavmulti: error: ") and text in err
    (results / "reproduction.md").write_text("# t\n\nstatus\n\n## Claims\n\nno table\n")
    with pytest.raises(ValueError, match=r"reproduction\.md: no section '## Distinct users"):
        readme_block(results, readme, "paper_results")


def test_collect_from_a_sweep_and_a_sweep_without_reproduction(tmp_path: Path) -> None:
    text = """\
name: tiny
scenarios: [paper/large_var_k4]
seeds: [0, 1]
policies: [greedy, random]
evaluate: {episodes: 4, seed: 0}
"""
    sweep = sweep_file(tmp_path, text)
    run = tmp_path / "run"
    fake_sweep(sweep, run)
    aggregate_sweep(sweep, run)
    results = tmp_path / "docs" / "results" / "tiny"
    (results / "figures").mkdir(parents=True)
    (results / "figures" / "stale.png").write_bytes(b"old")
    (results / "reproduction.md").write_text("stale")
    written = collect(run, results)
    assert sorted(p.name for p in written) == sorted(
        ["table.csv", "summary.md", "paper-large_var_k4__k1__ccdf.png"]
        + ["paper-large_var_k4__k1__delay_cdf.png"]
    )
    assert not (results / "figures" / "stale.png").exists()
    assert not (results / "reproduction.md").exists()  # the sweep has none: none kept
    assert (results / "table.csv").read_bytes() == (run / "table.csv").read_bytes()
    readme = tmp_path / "README.md"
    readme.write_text("x\n<!-- sweep:tiny:begin -->\n<!-- sweep:tiny:end -->\n", encoding="utf-8")
    assert main(["sweep-readme", str(results), str(readme)]) == 0
    block = current_block(readme.read_text(encoding="utf-8"), "tiny")
    assert "| paper/large_var_k4 | 1 | greedy | 2 |" in block  # summary.md's table
    assert "[summary.md](docs/results/tiny/summary.md)" in block
