"""benchmarks/mutate.py keeps the sample it drew: a report rewritten later, after the sources
(and so the generated mutants) changed, is still about the mutants that were tested."""

from __future__ import annotations

import argparse
import json
import runpy
from pathlib import Path

BENCH = Path(__file__).resolve().parents[1] / "benchmarks" / "mutate.py"


def test_the_drawn_sample_is_saved_and_reused_only_for_the_same_draw(tmp_path: Path) -> None:
    ns = runpy.run_path(str(BENCH))
    save, saved, choose = ns["save_sample"], ns["saved_sample"], ns["choose"]
    save.__globals__["SAMPLE"] = tmp_path / "sample.json"  # the functions' own module globals
    args = argparse.Namespace(sample=2, seed=0, modules=None)
    names = [f"uavmulti.sim.step.x_f__mutmut_{i}" for i in range(10)]
    assert saved(args) is None  # nothing saved yet
    chosen = choose(names, None, 2, 0)
    save(chosen, args)
    assert json.loads((tmp_path / "sample.json").read_text())["mutants"] == chosen
    # the sources change: other mutants are generated, a new draw would differ
    assert choose([n + "1" for n in names], None, 2, 0) != chosen
    assert saved(args) == chosen
    for other in (dict(sample=3), dict(seed=1), dict(modules=["uavmulti/sim/*.py"])):
        assert saved(argparse.Namespace(**{**vars(args), **other})) is None
