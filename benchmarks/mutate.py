"""Mutation testing of the modules whose numbers users report, with mutmut; writes the report.

Run from the repository root (``make mutate`` runs it with the project's venv; mutmut comes with
the ``mutation`` extra)::

    .venv/bin/python benchmarks/mutate.py --sample 150 --seed 0       # a deterministic sample
    .venv/bin/python benchmarks/mutate.py --modules uavmulti/experiments/stats.py
    .venv/bin/python benchmarks/mutate.py --sample 150 --seed 0 --survivors   # after new tests
    .venv/bin/python benchmarks/mutate.py --report-only               # rewrite the report
    .venv/bin/python benchmarks/mutate.py --dry-run                   # what it would run

What is mutated and which tests run is configured in ``setup.cfg`` (section ``[mutmut]``): the
simulator, the scenario limits and checks, the oracle, the metrics, the results files and
evaluation, the sweep statistics, claims and runner; the fast tests of those layers. mutmut
copies the package into ``mutants/`` (ignored by git), runs the selected tests once to learn
which tests call which function, and then runs, per mutant, only the tests that call the mutated
function (``-x``: the first failure kills it). Results are kept in ``mutants/``: a later run
tests only mutants not yet tested and those of functions that changed since (``--survivors``:
also retest the chosen mutants that survived, after adding tests; ``--rerun``: retest all the
chosen ones).

The sample: every mutant of the chosen modules, sorted by name, then ``--sample N`` of them
drawn with ``random.Random(--seed)``; the same sources, N and seed give the same mutants. A run
saves the names it drew in ``benchmarks/measured/mutation/sample.json`` with its ``--sample``,
``--seed`` and ``--modules``; ``--report-only`` and ``--survivors`` with the same three reuse
those names, so the report stays about the mutants that were tested even after the sources
(and so the generated mutants) changed.

The report (``benchmarks/measured/mutation/report.md``) gives per module the mutants tested,
killed (a test failed or timed out), survived and not covered (no selected test calls the
function), and lists every survivor with its diff and its verdict from
``benchmarks/measured/mutation/verdicts.json`` (``{"mutant name": {"verdict": "equivalent",
"reason": "..."}}``; a survivor with no verdict is marked "to review"). The score is killed /
(tested - equivalent). A survivor that a new test kills is no longer a survivor after the rerun.
"""

from __future__ import annotations

import argparse
import configparser
import fnmatch
import json
import random
import subprocess
import sys
from collections import Counter
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
MEASURED = ROOT / "benchmarks" / "measured" / "mutation"
REPORT = MEASURED / "report.md"
VERDICTS = MEASURED / "verdicts.json"
SAMPLE = MEASURED / "sample.json"
MUTANTS = ROOT / "mutants"
#: mutmut exit codes by outcome (mutmut 3.8: mutmut.stats.status_by_exit_code).
KILLED = {1, 3, 36, -24, 24, 152, 255}  # a test failed, pytest errored, or the mutant timed out
SURVIVED = {0}
NO_TESTS = {5, 33}
#: The verdict of a survivor that a test added since kills (seeded by hand; a rerun confirms).
NEW_TEST = "killed by a new test"


def _only_mutate() -> list[str]:
    cfg = configparser.ConfigParser()
    cfg.read(ROOT / "setup.cfg", encoding="utf-8")
    return [p for p in cfg.get("mutmut", "only_mutate").split("\n") if p]


def _mutmut(*args: str) -> list[str]:
    """The command that runs mutmut's command line with this interpreter."""
    return [sys.executable, "-c", "from mutmut.__main__ import cli; cli()", *args]


_PREPARE = """
import sys
from mutmut.__main__ import (CatchOutput, collect_or_load_stats, copy_also_copy_files,
    copy_src_dir, create_mutants, setup_source_paths, store_lines_covered_by_tests)
from mutmut.mutation.trampoline import set_mutant_under_test
from mutmut.workers.isolation import get_mutant_runner
jobs = int(sys.argv[1])
set_mutant_under_test("mutant_generation")
with CatchOutput(spinner_title="Generating mutants"):
    copy_src_dir(); copy_also_copy_files(); setup_source_paths()
    store_lines_covered_by_tests(); create_mutants(jobs)
print("generated")
collect_or_load_stats(get_mutant_runner(jobs), apply_config_invalidation=True)
print("stats ready")
"""


def _module_of(name: str) -> str:
    """``uavmulti.sim.step.x_f__mutmut_3`` -> ``uavmulti/sim/step.py``."""
    return name.split(".x")[0].replace(".", "/") + ".py"


def _meta() -> dict[str, int | None]:
    """Every generated mutant of the configured modules -> its mutmut exit code (None: untested)."""
    out: dict[str, int | None] = {}
    for pattern in _only_mutate():
        for path in sorted(ROOT.glob(pattern)):
            meta = MUTANTS / (str(path.relative_to(ROOT)) + ".meta")
            if meta.is_file():
                out.update(json.loads(meta.read_text(encoding="utf-8"))["exit_code_by_key"])
    return out


def _covered() -> set[str]:
    """The mangled function names (``module.x_f``) some selected test calls."""
    stats = json.loads((MUTANTS / "mutmut-stats.json").read_text(encoding="utf-8"))
    return {k for k, v in stats["tests_by_mangled_function_name"].items() if v}


def _mangled(name: str) -> str:
    return name.rsplit("__mutmut_", 1)[0]


def choose(names: list[str], modules: list[str] | None, sample: int | None, seed: int) -> list[str]:
    """The chosen mutants: of ``modules`` (glob patterns of paths; None: all), sorted, then a
    sample of ``sample`` of them drawn with ``seed`` (None: all), sorted again."""
    pool = sorted(
        n for n in names if not modules or any(fnmatch.fnmatch(_module_of(n), m) for m in modules)
    )
    if sample is not None and sample < len(pool):
        pool = sorted(random.Random(seed).sample(pool, sample))
    return pool


def _sample_key(args: argparse.Namespace) -> dict[str, Any]:
    return {"sample": args.sample, "seed": args.seed, "modules": args.modules}


def saved_sample(args: argparse.Namespace) -> list[str] | None:
    """The names a run with the same ``--sample``, ``--seed`` and ``--modules`` drew and saved
    (:data:`SAMPLE`); None when there is none (or it was another draw's)."""
    if not SAMPLE.is_file():
        return None
    saved = json.loads(SAMPLE.read_text(encoding="utf-8"))
    if {k: saved.get(k) for k in ("sample", "seed", "modules")} != _sample_key(args):
        return None
    return list(saved["mutants"])


def save_sample(chosen: list[str], args: argparse.Namespace) -> None:
    from uavmulti.io import atomic_write_text

    text = json.dumps({**_sample_key(args), "mutants": chosen}, indent=1) + "\n"
    atomic_write_text(SAMPLE, text)


def _diff(name: str) -> str:
    from mutmut.mutation.diff_apply import get_diff_for_mutant

    lines = get_diff_for_mutant(name, path=_module_of(name)).splitlines()
    return "\n".join(line for line in lines[2:] if line.startswith(("+", "-")))


def write_report(chosen: list[str], args: argparse.Namespace) -> tuple[int, int]:
    """Write the report over ``chosen``; (killed, tested - equivalent)."""
    codes = _meta()
    verdicts = json.loads(VERDICTS.read_text(encoding="utf-8")) if VERDICTS.is_file() else {}
    per: dict[str, Counter] = {}
    survivors: list[str] = []
    for n in chosen:
        c = per.setdefault(_module_of(n), Counter())
        code = codes.get(n)
        if code is None:
            c["untested"] += 1
        elif code in NO_TESTS:
            c["no tests"] += 1
        elif code in KILLED:
            c["killed"] += 1
        elif code in SURVIVED:
            v = verdicts.get(n, {}).get("verdict")
            c[{"equivalent": "equivalent", NEW_TEST: "new test"}.get(v, "survived")] += 1
            survivors.append(n)
        else:
            c["other"] += 1
    cols = ("killed", "new test", "survived", "equivalent", "no tests", "untested", "other")
    lines = [
        "# Mutation testing",
        "",
        f"Made by `benchmarks/mutate.py {' '.join(a for a in args.argv if a != '--report-only')}` "
        "(mutmut; configuration in "
        "`setup.cfg`). `killed`: a test failed (or timed out) in the run; `new test`: survived "
        "the run, and a test added since kills it (the mutant written in by hand, the test run; "
        "`--survivors` reruns them); `no tests`: no selected test calls the function (counted as "
        "not killed); `untested`: not run yet. Score: (killed + new test) / (tested − "
        "equivalent); `run score`: killed / (tested − equivalent), the tests as they were.",
        "",
        f"Mutants in the sample: {len(chosen)} (seed {args.seed}) of {len(codes)} generated in "
        "the configured modules.",
        "",
        "| module | " + " | ".join(cols) + " | score | run score |",
        "|---|" + "---|" * (len(cols) + 2),
    ]
    tot: Counter = Counter()
    for mod in sorted(per):
        c = per[mod]
        tot.update(c)
        lines.append(f"| {mod} | " + " | ".join(str(c[k]) for k in cols) + _scores(c))
    lines.append("| **all** | " + " | ".join(str(tot[k]) for k in cols) + _scores(tot))
    tested = len(chosen) - tot["untested"]
    lines += [
        "",
        f"Tested: {tested} of the {len(chosen)} mutants of the sample"
        + ("." if tested == len(chosen) else "; the rest are untested (a run stopped early)."),
    ]
    reviewed = [n for n in chosen if n in verdicts and n not in survivors]
    lines += ["", "## Surviving mutants", ""]
    if not survivors:
        lines.append("None.")
    for n in survivors:
        lines += _entry(n, verdicts.get(n, {}), "survives")
    lines += [
        "",
        "## Survivors of earlier runs, killed since",
        "",
        "Each survived a run; the test named was added for it and kills it (status from the "
        "latest run).",
        "",
    ]
    if not reviewed:
        lines.append("None.")
    for n in reviewed:
        status = "killed" if codes.get(n) in KILLED else f"exit code {codes.get(n)}"
        lines += _entry(n, verdicts[n], status)
    REPORT.parent.mkdir(parents=True, exist_ok=True)
    from uavmulti.io import atomic_write_text

    atomic_write_text(REPORT, "\n".join(lines).rstrip() + "\n")
    return tot["killed"] + tot["new test"], _denominator(tot)


def _entry(name: str, v: dict[str, str], status: str) -> list[str]:
    verdict = v.get("verdict", "to review")
    text = f"Now: {status}. Verdict: **{verdict}**"
    if "test" in v:
        text += f" (`{v['test']}`)"
    if "reason" in v:
        text += f": {v['reason']}"
    return [f"### `{name}`", "", text, "", "```diff", _diff(name), "```", ""]


def _denominator(c: Counter) -> int:
    return c["killed"] + c["new test"] + c["survived"] + c["no tests"] + c["other"]


def _scores(c: Counter) -> str:
    d = _denominator(c)
    if not d:
        return " | n/a | n/a |"
    return f" | {100 * (c['killed'] + c['new test']) / d:.1f} % | {100 * c['killed'] / d:.1f} % |"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--sample", type=int, help="test a deterministic sample of N mutants")
    ap.add_argument("--seed", type=int, default=0, help="the sample's seed (default 0)")
    ap.add_argument("--modules", nargs="+", help="only these modules (paths, glob patterns)")
    ap.add_argument("--jobs", type=int, default=2, help="mutants tested at once (default 2)")
    ap.add_argument("--rerun", action="store_true", help="retest chosen mutants already tested")
    ap.add_argument(
        "--survivors",
        action="store_true",
        help="retest the chosen mutants that survived (new tests)",
    )
    ap.add_argument("--report-only", action="store_true", help="rewrite the report, run nothing")
    ap.add_argument("--dry-run", action="store_true", help="say what would run, run nothing")
    args = ap.parse_args(argv)
    args.argv = sys.argv[1:] if argv is None else argv
    if args.sample is not None and args.sample < 1:
        ap.error(f"--sample: expected a positive number, got {args.sample}")
    if args.dry_run:
        print("modules mutated (setup.cfg [mutmut] only_mutate):")
        for m in _only_mutate():
            print(f"  {m}")
        print("would run:", " ".join(_mutmut("run", "--max-children", str(args.jobs), "...")))
        print(f"report: {REPORT.relative_to(ROOT)}")
        return 0
    if not args.report_only:
        subprocess.run([sys.executable, "-c", _PREPARE, str(args.jobs)], cwd=ROOT, check=True)
    codes = _meta()
    saved = saved_sample(args) if args.report_only or args.survivors else None
    chosen = (
        saved if saved is not None else choose(list(codes), args.modules, args.sample, args.seed)
    )
    if saved is None and not args.report_only:
        save_sample(chosen, args)
    if not args.report_only:
        covered = _covered()
        retest = (lambda c: c in SURVIVED) if args.survivors else (lambda c: c is None)
        todo = [n for n in chosen if _mangled(n) in covered and (args.rerun or retest(codes[n]))]
        print(f"{len(chosen)} mutants chosen, {len(todo)} to test")
        if todo:
            cmd = _mutmut("run", "--max-children", str(args.jobs), *todo)
            subprocess.run(cmd, cwd=ROOT, check=False)
        _mark_no_tests([n for n in chosen if _mangled(n) not in covered])
    killed, denom = write_report(chosen, args)
    print(f"killed {killed} of {denom} non-equivalent mutants; report: {REPORT.relative_to(ROOT)}")
    return 0


def _mark_no_tests(names: list[str]) -> None:
    """Record mutants no selected test reaches as mutmut does (exit code 33)."""
    by_meta: dict[Path, list[str]] = {}
    for n in names:
        by_meta.setdefault(MUTANTS / (_module_of(n) + ".meta"), []).append(n)
    for path, ns in by_meta.items():
        meta = json.loads(path.read_text(encoding="utf-8"))
        for n in ns:
            meta["exit_code_by_key"][n] = 33
        path.write_text(json.dumps(meta, indent=4), encoding="utf-8")


if __name__ == "__main__":
    raise SystemExit(main())
