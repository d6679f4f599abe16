"""Streamed results: per-episode JSON Lines beside the results file, format 1 and format 2."""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import textwrap
import tracemalloc
from pathlib import Path

import pytest

from uavmulti.analysis.evaluation import evaluate
from uavmulti.analysis.figures import plot_results
from uavmulti.analysis.results import (
    FORMAT_INLINE,
    FORMAT_STREAMED,
    check_results,
    episodes_path,
    iter_episodes,
    load_results,
    read_episodes,
    summarize,
)
from uavmulti.io import to_jsonable, write_json

SCN = "multi/k4_two_uavs"
KW = dict(episodes=7, seed=4, overrides={"slots": 12})


def _json(x):
    return json.loads(json.dumps(to_jsonable(x), allow_nan=False))


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """The same episodes three ways: in memory, format 1 (inline) and format 2 (streamed)."""
    d = tmp_path_factory.mktemp("stream")
    mem = evaluate(SCN, "greedy", **KW)
    inline = evaluate(SCN, "greedy", out=d / "inline.json", **KW)
    streamed = evaluate(SCN, "greedy", out=d / "streamed.json", inline_episodes=0, **KW)
    return d, mem, inline, streamed


def test_episodes_path_sits_beside_the_results_file():
    assert episodes_path("a/r.json") == Path("a/r.episodes.jsonl")
    assert episodes_path("a/r") == Path("a/r.episodes.jsonl")


def test_lines_equal_the_in_memory_episodes_bit_for_bit(runs):
    d, mem, _, _ = runs
    per = _json(mem["per_episode"])
    for name in ("inline", "streamed"):
        recs = list(iter_episodes(d / f"{name}.episodes.jsonl"))
        assert len(recs) == 7
        for i, rec in enumerate(recs):
            assert list(rec) == list(per)  # same fields, same order
            for k, v in rec.items():
                assert v == per[k][i], (name, i, k)
                if isinstance(v, float):
                    assert v.hex() == float(per[k][i]).hex()


def test_inline_file_is_format_1_and_unchanged(runs):
    d, mem, inline, _ = runs
    on_disk = json.loads((d / "inline.json").read_text())
    assert on_disk["format"] == FORMAT_INLINE and "episodes_file" not in on_disk
    assert on_disk == _json(mem) == _json(inline)
    assert read_episodes(d / "inline.episodes.jsonl", skip=()) == on_disk["per_episode"]


def test_streamed_summary_equals_the_inline_summary_bit_for_bit(runs):
    d, _, inline, streamed = runs
    on_disk = json.loads((d / "streamed.json").read_text())
    assert on_disk["format"] == FORMAT_STREAMED and "per_episode" not in on_disk
    assert on_disk["episodes_file"] == "streamed.episodes.jsonl"
    assert on_disk["summary"] == _json(inline["summary"])
    assert json.dumps(on_disk["summary"]) == json.dumps(_json(inline["summary"]))
    # and it is summarize() of the lines read back
    per = read_episodes(d / "streamed.episodes.jsonl")
    assert _json(summarize(per, on_disk["n_users"])) == on_disk["summary"]
    counts = on_disk["distinct_users_counts"]
    du = inline["per_episode"]["distinct_users"]
    assert len(counts) == on_disk["n_users"] + 1 and sum(counts) == 7
    assert counts == [du.count(n) for n in range(on_disk["n_users"] + 1)]
    assert {k: v for k, v in on_disk.items() if k not in ("format", "episodes_file",
            "distinct_users_counts")} == {
        k: v for k, v in _json(inline).items() if k not in ("format", "per_episode")
    }  # fmt: skip
    assert streamed["summary"] == inline["summary"] and "per_episode" not in streamed


def test_summary_with_gap_fields_is_the_same_streamed(tmp_path):
    kw = dict(episodes=2, seed=0, overrides={"slots": 6}, gap=True, oracle_time_limit=10)
    a = evaluate("paper/large_var_k4", "greedy", out=tmp_path / "a.json", **kw)
    b = evaluate("paper/large_var_k4", "greedy", out=tmp_path / "b.json", inline_episodes=1, **kw)
    assert "gap_ratio_mean" in a["summary"] and "oracle_proved_fraction" in a["summary"]
    assert json.dumps(_json(b["summary"])) == json.dumps(_json(a["summary"]))


def test_load_results_reads_both_formats_alike(runs):
    d, _, _, _ = runs
    one, two = load_results(d / "inline.json"), load_results(d / "streamed.json")
    assert two["per_episode"] == {k: v for k, v in one["per_episode"].items() if k != "trajectory"}
    full = load_results(d / "streamed.json", skip=())
    assert full["per_episode"] == one["per_episode"]


def test_plot_draws_both_kinds_the_same(runs, tmp_path):
    d, _, _, _ = runs
    for name in ("inline", "streamed"):
        plot_results([d / f"{name}.json"], tmp_path / name)
    for fig in ("ccdf.png", "delay_cdf.png", "coverage_curve.png"):
        assert (tmp_path / "inline" / fig).read_bytes() == (
            tmp_path / "streamed" / fig
        ).read_bytes()
    both = plot_results([d / "inline.json", d / "streamed.json"], tmp_path / "both")
    assert len(both) == 4
    md = (tmp_path / "both" / "summary.md").read_text()
    row = [line.rsplit("|", 2)[0] for line in md.splitlines() if line.startswith("| greedy")]
    assert len(row) == 2 and row[0] == row[1]  # same numbers, only the file differs


def test_plot_reads_an_old_format_1_file_without_lines(runs, tmp_path):
    d, _, inline, _ = runs
    old = tmp_path / "old.json"
    old.write_text((d / "inline.json").read_text())
    assert not episodes_path(old).exists()
    assert load_results(old)["per_episode"] == _json(inline["per_episode"])
    assert len(plot_results([old], tmp_path / "fig")) == 4


def test_streamed_dict_without_lines_is_refused_with_a_pointer(runs):
    _, _, _, streamed = runs
    with pytest.raises(ValueError, match="per_episode: not in a format-2 results dict"):
        check_results(streamed)


def test_bad_streamed_files_name_the_file_and_field(runs, tmp_path):
    d, _, _, _ = runs
    meta = json.loads((d / "streamed.json").read_text())
    lines = (d / "streamed.episodes.jsonl").read_text().splitlines(keepends=True)
    p = tmp_path / "s.json"

    def case(data, text, match):
        p.write_text(json.dumps(data))
        if text is None:
            episodes_path(p).unlink(missing_ok=True)
        else:
            episodes_path(p).write_text(text)
        with pytest.raises(ValueError, match=match):
            load_results(p)

    good = {**meta, "episodes_file": "s.episodes.jsonl"}
    case(good, None, r"s\.json: episodes_file: no such file")
    case(good, "".join(lines[:5]), r"s\.json: episodes_file: 5 episode lines, the file says 7")
    case(good, "".join(lines[:3]) + "{oops\n", r"s\.episodes\.jsonl: line 4: not a JSON")
    case(good, "[1]\n", r"line 1: expected a JSON object")
    case(
        {k: v for k, v in good.items() if k != "episodes_file"}, "", "missing field 'episodes_file'"
    )
    case({**good, "format": 3}, "".join(lines), r"s\.json: format: 3 is not a results format")


def test_an_interrupted_evaluation_leaves_no_file(tmp_path):
    def stop(i, _res):
        if i == 3:
            raise KeyboardInterrupt

    for inline in (1000, 0):
        out = tmp_path / f"r{inline}.json"
        with pytest.raises(KeyboardInterrupt):
            evaluate(SCN, "greedy", out=out, on_episode=stop, inline_episodes=inline, **KW)
        assert not out.exists() and not episodes_path(out).exists()
    assert list(tmp_path.iterdir()) == []  # the temporary file is gone too


def test_a_rerun_killed_midway_leaves_the_previous_files_whole(tmp_path):
    out = tmp_path / "r.json"
    evaluate(SCN, "greedy", out=out, inline_episodes=0, **KW)
    before = out.read_bytes(), episodes_path(out).read_bytes()
    with pytest.raises(RuntimeError):
        evaluate(SCN, "greedy", out=out, inline_episodes=0, on_episode=_boom, **KW)
    assert (out.read_bytes(), episodes_path(out).read_bytes()) == before


def _boom(i, _res):
    if i == 2:
        raise RuntimeError("stop")


@pytest.mark.slow
def test_a_killed_process_leaves_no_final_file(tmp_path):
    out = tmp_path / "r.json"
    code = textwrap.dedent(f"""
        import os, signal
        from uavmulti.analysis.evaluation import evaluate
        def kill(i, res):
            if i == 3:
                os.kill(os.getpid(), signal.SIGKILL)
        evaluate({SCN!r}, "greedy", episodes=7, seed=4, out={str(out)!r},
                 overrides={{"slots": 12}}, on_episode=kill, inline_episodes=0)
    """)
    proc = subprocess.run([sys.executable, "-c", code], check=False, capture_output=True)
    assert proc.returncode == -signal.SIGKILL
    assert not out.exists() and not episodes_path(out).exists()
    left = [p.name for p in tmp_path.iterdir()]
    assert all(n.startswith(".r.episodes.jsonl.") and n.endswith(".tmp") for n in left), left


def _traced_peak(episodes: int, inline: int, folder: Path) -> int:
    out = folder / f"m{episodes}_{inline}.json"
    evaluate(SCN, "greedy", episodes=3, seed=0, out=out, overrides={"slots": 20})  # warm caches
    tracemalloc.start()
    try:
        evaluate(
            SCN, "greedy", episodes=episodes, seed=0, out=out, overrides={"slots": 20},
            inline_episodes=inline,
        )  # fmt: skip
        return tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


def test_streamed_memory_does_not_grow_with_episodes(tmp_path):
    small, large = _traced_peak(8, 0, tmp_path), _traced_peak(80, 0, tmp_path)
    assert large <= 1.1 * small, (small, large)
    # the in-memory layout does grow: the measure can tell the two apart
    held = _traced_peak(80, 1000, tmp_path)
    assert held > 1.5 * large, (large, held)


@pytest.mark.slow
def test_peak_rss_of_200_and_2000_streamed_episodes_within_10_percent():
    bench = Path(__file__).resolve().parents[2] / "benchmarks" / "eval_memory.py"
    proc = subprocess.run(
        [sys.executable, str(bench), "--episodes", "200", "2000", "--inline-episodes", "0"],
        check=True, capture_output=True, text=True, env={**os.environ},
    )  # fmt: skip
    ratio = float(proc.stdout.split("episodes: ")[1].split()[0])
    assert math.isfinite(ratio) and ratio <= 1.1, proc.stdout


def test_results_file_has_the_bytes_of_write_json(runs, tmp_path):
    d, _, inline, streamed = runs
    for name, res in (("inline", inline), ("streamed", streamed)):
        write_json(tmp_path / f"{name}.json", res)
        assert (tmp_path / f"{name}.json").read_bytes() == (d / f"{name}.json").read_bytes()


@pytest.mark.parametrize(("episodes", "fmt"), [(2, FORMAT_INLINE), (3, FORMAT_STREAMED)])
def test_inline_episodes_is_the_last_run_kept_inline(tmp_path, episodes, fmt):
    """ "Up to ``inline_episodes`` episodes": a run of exactly that many is format 1 with its
    per-episode lists; one more is format 2, the episodes only in the lines file."""
    out = tmp_path / "r.json"
    kw = dict(seed=4, overrides={"slots": 4})
    res = evaluate(SCN, "greedy", episodes=episodes, out=out, inline_episodes=2, **kw)
    on_disk = json.loads(out.read_text(encoding="utf-8"))
    assert res["format"] == on_disk["format"] == fmt
    assert ("per_episode" in on_disk) == (fmt == FORMAT_INLINE)
    assert len(list(iter_episodes(episodes_path(out)))) == episodes
    assert on_disk["episodes"] == load_results(out)["episodes"] == episodes


def test_streamed_summary_counts_the_episodes_that_cover_everyone(tmp_path):
    """Pr(U = N) of a format-2 file equals the in-memory one on a world where greedy covers all
    users (every user on one point next to the start)."""
    from conftest import point_scenario

    scn = point_scenario(uavs={"slots": 6})
    mem = evaluate(scn, "greedy", episodes=3, seed=0)
    streamed = evaluate(
        scn, "greedy", episodes=3, seed=0, out=tmp_path / "s.json", inline_episodes=0
    )
    assert streamed["format"] == FORMAT_STREAMED
    assert mem["summary"]["p_all_users"] == 1.0
    assert streamed["summary"] == mem["summary"]
    assert load_results(tmp_path / "s.json")["summary"] == mem["summary"]


def test_a_format_2_file_that_carries_its_episodes_is_read_as_it_is(tmp_path):
    """A format-2 dict with its ``per_episode`` lists already in it (a loaded file written back)
    needs no lines file."""
    evaluate(SCN, "greedy", out=tmp_path / "s.json", inline_episodes=0, **KW)
    data = load_results(tmp_path / "s.json", skip=())
    del data["_path"], data["episodes_file"]
    write_json(tmp_path / "copy.json", data)
    back = load_results(tmp_path / "copy.json", skip=())
    assert back["format"] == FORMAT_STREAMED
    assert back["per_episode"]["distinct_users"] == data["per_episode"]["distinct_users"]
