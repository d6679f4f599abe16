"""The episodes file beside a results file (uavmulti.analysis.episodes_file)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from uavmulti.analysis.episodes_file import read_episodes, read_streamed_episodes
from uavmulti.analysis.evaluation import evaluate


def test_a_line_missing_a_field_of_line_one_is_named(tmp_path: Path) -> None:
    p = tmp_path / "r.episodes.jsonl"
    p.write_text('{"distinct_users": 1, "avg_delay": 2.0}\n{"distinct_users": 2}\n')
    with pytest.raises(ValueError, match=r"line 2: missing field 'avg_delay' \(line 1 has it\)"):
        read_episodes(p)
    assert read_episodes(p, keep=("distinct_users",)) == {"distinct_users": [1, 2]}


def test_streamed_episodes_keep_only_what_is_asked_and_a_familys_sizes(tmp_path: Path) -> None:
    out = tmp_path / "f.json"
    evaluate("families/mixed", "greedy", episodes=3, out=out, inline_episodes=1,
             overrides={"slots": 6})  # fmt: skip
    data = json.loads(out.read_text())
    per = read_streamed_episodes(out, data, keep=("distinct_users", "avg_delay", "fairness"))
    assert set(per) == {"distinct_users", "avg_delay", "fairness", "n_uavs", "n_users", "slots"}
    assert all(len(v) == 3 for v in per.values())
    full = read_streamed_episodes(out, data)
    assert "trajectory" not in full and full["n_users"] == per["n_users"]
    with pytest.raises(
        ValueError, match=r"f.json: episodes_file: 3 episode lines, the file says 4"
    ):
        counts = [data["distinct_users_counts"][0] + 1, *data["distinct_users_counts"][1:]]
        read_streamed_episodes(out, data | {"episodes": 4, "distinct_users_counts": counts})
    (tmp_path / "f.episodes.jsonl").unlink()
    with pytest.raises(ValueError, match=r"f.json: episodes_file: no such file"):
        read_streamed_episodes(out, data)
