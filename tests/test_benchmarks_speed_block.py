"""README.md's speed block is what the committed measurement of ``benchmarks/env_throughput.py``
renders, and the script's Markdown table and block insertion work on hand-made figures."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path
from types import ModuleType

import pytest

ROOT = Path(__file__).resolve().parents[1]
MEASURED = ROOT / "benchmarks" / "measured" / "env_throughput.md"


def _script() -> ModuleType:
    name = "env_throughput_under_test"
    if name not in sys.modules:
        spec = importlib.util.spec_from_file_location(
            name, ROOT / "benchmarks" / "env_throughput.py"
        )
        assert spec is not None and spec.loader is not None
        module = importlib.util.module_from_spec(spec)
        sys.modules[name] = module
        sys.path.insert(0, str(ROOT / "benchmarks"))  # as when it runs: it imports _timing
        try:
            spec.loader.exec_module(module)
        finally:
            sys.path.remove(str(ROOT / "benchmarks"))
    return sys.modules[name]


def test_the_readme_speed_block_is_the_committed_measurement() -> None:
    from uavmulti.experiments.readme import current_block

    bench = _script()
    readme = ROOT / "README.md"
    block = current_block(readme.read_text(encoding="utf-8"), bench.README_BLOCK, readme)
    assert block == bench.readme_block(MEASURED, readme), (
        "README.md's speed block is not what benchmarks/measured/env_throughput.md gives: run "
        "`python benchmarks/env_throughput.py --readme README.md --from "
        "benchmarks/measured/env_throughput.md`"
    )
    # the committed run measured every configuration, with the ratios to MPE2
    text = MEASURED.read_text(encoding="utf-8")
    for scn in bench.SCENARIOS:
        for n in bench.N_VALUES:
            assert f"| {scn} | random, N={n} |" in text
        assert f"| {scn} | greedy, N=1 |" in text
    assert f"| mpe2 {bench.MPE2_ENV} | random, 3 agents |" in text


def _measured(bench: ModuleType):
    scn = bench.SCENARIOS[0]
    steps = {(scn, 1): 1000.0, (scn, 4): 2000.0}
    return bench.Measured(
        steps=steps,
        ratios={c: v / 50.0 for c, v in steps.items()},
        greedy={scn: 612.4},
        mpe=50.0,
    )


def test_markdown_table_of_hand_made_figures(monkeypatch: pytest.MonkeyPatch) -> None:
    bench = _script()
    monkeypatch.setattr(bench, "SCENARIOS", (bench.SCENARIOS[0],))
    m = _measured(bench)
    scn = bench.SCENARIOS[0]
    text = bench.markdown(m, "python benchmarks/env_throughput.py --x", "a test box", 3, "cpu")
    lines = text.splitlines()
    assert lines[0].startswith("Measured ") and "on a test box, Python " in lines[0]
    assert "`python benchmarks/env_throughput.py --x`" in lines[0] and "3 repeats" in lines[0]
    assert "CPU time" in lines[0]
    assert f"| {scn} | random, N=1 | 1,000 | steps/s | 20.0x |" in lines
    assert f"| {scn} | random, N=4 | 2,000 | steps/s | 40.0x |" in lines
    assert f"| {scn} | greedy, N=1 | 612 | episodes/s |  |" in lines
    assert f"| mpe2 {bench.MPE2_ENV} | random, 3 agents | 50 | steps/s | 1.0x |" in lines
    # 20x meets the N = 1 target (>= 20x), 40x the N = 4 one, 612 the greedy one
    assert lines[-1].startswith("Targets: ") and "FAIL" not in lines[-1]
    m.ratios[(scn, 1)] = 19.9
    assert "N=1 >= 20x MPE2: 19.9x FAIL" in bench.markdown(m, "c", "b", 1, "wall")


def test_the_block_goes_between_the_markers(tmp_path: Path) -> None:
    bench = _script()
    measured = tmp_path / "bench" / "m.md"
    measured.parent.mkdir()
    measured.write_text("Measured here.\n\n| a | b |\n", encoding="utf-8")
    readme = tmp_path / "R.md"
    outside = (
        "# R\n\n## Speed\n\n<!-- sweep:speed:begin -->\nold\n<!-- sweep:speed:end -->\n\nafter\n"
    )
    readme.write_text(outside, encoding="utf-8")
    assert bench.update_readme(measured, readme) is True
    text = readme.read_text(encoding="utf-8")
    head = (
        "<!-- generated from bench/m.md by `python benchmarks/env_throughput.py --readme R.md "
        "--from bench/m.md`; do not edit by hand -->"
    )
    assert text == outside.replace("old\n", head + "\nMeasured here.\n\n| a | b |\n")
    assert bench.update_readme(measured, readme) is False  # the same file: nothing to change
    readme.write_text("no markers\n", encoding="utf-8")
    with pytest.raises(ValueError, match="expected one line <!-- sweep:speed:begin -->"):
        bench.update_readme(measured, readme)
