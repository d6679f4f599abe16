"""Results files against hostile contents (uavmulti.analysis.results_checks): an episodes file
that points anywhere or never ends, sizes no scenario can have, fields of the wrong type, values
out of their range. Each is refused in one line naming the file and the field, before the
reader spends memory on it; ``uavmulti plot`` ends with exit status 2."""

from __future__ import annotations

import copy
import json
import os
import signal
from pathlib import Path
from typing import Any

import pytest

from uavmulti.analysis.evaluation import evaluate
from uavmulti.analysis.results import load_results
from uavmulti.analysis.results_checks import line_limit, size_limits
from uavmulti.cli.app import main


@pytest.fixture(scope="module")
def streamed(tmp_path_factory) -> Path:
    """A real format-2 results file (3 episodes) and its lines."""
    out = tmp_path_factory.mktemp("streamed") / "r.json"
    evaluate("paper/large_var_k4", "greedy", episodes=3, out=out, inline_episodes=1,
             overrides={"slots": 12})  # fmt: skip
    return out


@pytest.fixture(scope="module")
def inline(tmp_path_factory) -> dict[str, Any]:
    out = tmp_path_factory.mktemp("inline") / "r.json"
    evaluate("paper/large_var_k4", "greedy", episodes=4, out=out, overrides={"slots": 12})
    return json.loads(out.read_text())


def _copy(streamed: Path, folder: Path, **changes: Any) -> Path:
    """The streamed results file copied into ``folder`` with header fields changed."""
    folder.mkdir(parents=True, exist_ok=True)
    data = json.loads(streamed.read_text()) | changes
    lines = streamed.with_name("r.episodes.jsonl")
    (folder / "r.episodes.jsonl").write_bytes(lines.read_bytes())
    p = folder / "r.json"
    p.write_text(json.dumps(data))
    return p


def _refused(p: Path, match: str, named: Path | None = None) -> str:
    """``load_results(p)`` refused in one line starting with ``named`` (by default ``p``: the
    lines of an episodes file are named by that file and the line)."""
    with pytest.raises(ValueError, match=match) as info:
        load_results(p)
    msg = str(info.value)
    assert "\n" not in msg and msg.startswith(f"{named or p}: "), msg
    return msg


def _plot_refuses(p: Path, tmp_path: Path, capsys, match: str) -> None:
    code = main(["plot", str(p), "--out", str(tmp_path / "figs")])
    err = capsys.readouterr().err.strip()
    assert code == 2 and "\n" not in err and err.startswith("uavmulti: error: "), err
    assert match in err and "internal error" not in err
    assert not (tmp_path / "figs" / "ccdf.png").exists()


def test_the_real_files_load(streamed: Path, inline: dict[str, Any], tmp_path: Path) -> None:
    assert load_results(streamed)["per_episode"]["distinct_users"]
    p = tmp_path / "i.json"
    p.write_text(json.dumps(inline))
    assert load_results(p)["episodes"] == 4


# ------------------------------------------------------------------------- the episodes file
@pytest.mark.parametrize(
    "name",
    ["/dev/zero", "../../etc/passwd", "../r.episodes.jsonl", "sub/r.episodes.jsonl", "..", "."],
)
def test_an_episodes_file_outside_the_folder_is_refused(
    streamed: Path, tmp_path: Path, name: str, capsys
) -> None:
    p = _copy(streamed, tmp_path / "a" / "b", episodes_file=name)
    (tmp_path / "a" / "b" / "sub").mkdir()
    _refused(p, "episodes_file: .* is not a file name in the results file's folder")
    _plot_refuses(p, tmp_path, capsys, "episodes_file")


@pytest.mark.parametrize("target", ["/dev/zero", "/etc/passwd", "../outside.jsonl"])
def test_a_symlink_out_of_the_folder_is_refused(
    streamed: Path, tmp_path: Path, target: str
) -> None:
    folder = tmp_path / "f"
    p = _copy(streamed, folder, episodes_file="link.jsonl")
    (tmp_path / "outside.jsonl").write_bytes((folder / "r.episodes.jsonl").read_bytes())
    os.symlink(target, folder / "link.jsonl")
    _refused(p, "episodes_file: 'link.jsonl' links outside the results file's folder")


def test_a_symlink_within_the_folder_is_read(streamed: Path, tmp_path: Path) -> None:
    p = _copy(streamed, tmp_path, episodes_file="link.jsonl")
    os.symlink("r.episodes.jsonl", tmp_path / "link.jsonl")
    assert len(load_results(p)["per_episode"]["distinct_users"]) == 3


def _alarm(seconds: int) -> None:
    def hang(*_: Any) -> None:
        raise TimeoutError("blocked on a FIFO")

    signal.signal(signal.SIGALRM, hang)
    signal.alarm(seconds)


def test_a_fifo_or_a_folder_is_refused_without_blocking(streamed: Path, tmp_path: Path) -> None:
    p = _copy(streamed, tmp_path, episodes_file="fifo")
    os.mkfifo(tmp_path / "fifo")
    _alarm(20)
    try:
        _refused(p, "episodes_file: 'fifo' is not a regular file")
        (tmp_path / "dir").mkdir()
        p.write_text(json.dumps(json.loads(p.read_text()) | {"episodes_file": "dir"}))
        _refused(p, "episodes_file: 'dir' is not a regular file")
    finally:
        signal.alarm(0)


def test_a_results_file_that_is_a_device_or_fifo_is_refused(tmp_path: Path, capsys) -> None:
    os.mkfifo(tmp_path / "r.json")
    _alarm(20)
    try:
        for p in (Path("/dev/zero"), tmp_path / "r.json"):
            _refused(p, "not a regular file")
            _plot_refuses(p, tmp_path, capsys, "not a regular file")
    finally:
        signal.alarm(0)


def test_lines_beyond_the_declared_episodes_are_refused(streamed: Path, tmp_path: Path) -> None:
    p = _copy(streamed, tmp_path, episodes=2, distinct_users_counts=None)
    _refused(p, "line 3: more lines than the 2 episodes", p.with_name("r.episodes.jsonl"))


def test_an_episodes_file_larger_than_its_header_allows_is_refused(
    streamed: Path, tmp_path: Path
) -> None:
    p = _copy(streamed, tmp_path)
    data = json.loads(p.read_text())
    most = 3 * line_limit(data)
    with open(tmp_path / "r.episodes.jsonl", "ab") as fh:
        fh.truncate(most + 1)  # sparse: costs no disk
    _refused(p, f"episodes_file: 'r.episodes.jsonl' has {most + 1} bytes, more than 3 episode")


def test_a_line_that_never_ends_is_refused(streamed: Path, tmp_path: Path) -> None:
    p = _copy(streamed, tmp_path)
    data = json.loads(p.read_text())
    lines = (tmp_path / "r.episodes.jsonl").read_bytes().splitlines(keepends=True)
    long = b'{"seed": 0, "pad": "' + b"x" * line_limit(data) + b'"}\n'
    (tmp_path / "r.episodes.jsonl").write_bytes(long + b"".join(lines[1:]))
    _refused(p, "line 1: longer than the", p.with_name("r.episodes.jsonl"))


# ------------------------------------------------------------------------- sizes, types, values
def test_the_size_limits_follow_the_memory_budget(monkeypatch) -> None:
    monkeypatch.setenv("UAVMULTI_MEMORY_BUDGET_MB", "1")
    assert size_limits() == (2**20 // 166, 2**20)
    monkeypatch.delenv("UAVMULTI_MEMORY_BUDGET_MB")
    users, _ = size_limits()
    assert users == 2048 * 2**20 // 166


@pytest.mark.parametrize(
    ("changes", "match"),
    [
        # sizes no scenario can have under the memory budget, refused before anything is read
        ({"n_users": 300_000_000}, "n_users: 300000000 users, more than any scenario"),
        ({"slots": 10**9}, "slots, n_uavs: 1000000000 slots of 1 UAV"),
        ({"n_uavs": 10**8}, "slots, n_uavs: 12 slots of 100000000 UAV"),
        # fields of the wrong type
        ({"scenario": ["list"]}, "scenario: expected a name"),
        ({"policy": {"a": 1}}, "policy: expected a name"),
        ({"n_uavs": "2"}, "n_uavs: expected a positive integer"),
        ({"episodes": True}, "episodes: expected a positive integer"),
        ({"slots": -1}, "slots: expected a positive integer"),
        ({"n_users": 1.5}, "n_users: expected a positive integer"),
        ({"seed": None}, "seed: expected an integer"),
        ({"overrides": []}, "overrides: expected an object"),
        ({"summary": "x"}, "summary: expected an object"),
        ({"episodes": 5}, "4 episodes, the file says 5"),
    ],
)
def test_header_fields_of_a_wrong_type_or_size_are_refused(
    inline: dict[str, Any], tmp_path: Path, changes: dict[str, Any], match: str, capsys
) -> None:
    p = tmp_path / "r.json"
    p.write_text(json.dumps(inline | changes))
    _refused(p, match)
    _plot_refuses(p, tmp_path, capsys, match.split(":")[0])


def _per(inline: dict[str, Any], field: str, value: Any, at: int = 0) -> dict[str, Any]:
    data = copy.deepcopy(inline)
    data["per_episode"][field][at] = value
    return data


@pytest.mark.parametrize(
    ("field", "value", "match"),
    [
        ("distinct_users", -5, "distinct_users: expected integers from 0 to N = 100"),
        ("distinct_users", 101, "distinct_users: expected integers from 0 to N = 100"),
        ("distinct_users", 3.0, "distinct_users: expected integers"),
        ("avg_delay", -1.0, "avg_delay: expected numbers from 0 to T = 12"),
        ("avg_delay", 12.5, "avg_delay: expected numbers from 0 to T = 12"),
        ("fairness", 1.5, "fairness: expected numbers from 0 to 1"),
        ("fairness", None, "fairness: expected numbers from 0 to 1"),
        ("coverage_curve", [0, 101], "coverage_curve: expected per episode a list of integers"),
        ("coverage_curve", "x", "coverage_curve: expected per episode a list of integers"),
    ],
)
def test_values_out_of_their_range_are_refused(
    inline: dict[str, Any], tmp_path: Path, field: str, value: Any, match: str, capsys
) -> None:
    p = tmp_path / "r.json"
    p.write_text(json.dumps(_per(inline, field, value)))
    _refused(p, f"per_episode.{match}")
    _plot_refuses(p, tmp_path, capsys, f"per_episode.{field}")


def test_the_bounds_are_inclusive(inline: dict[str, Any], tmp_path: Path) -> None:
    data = _per(_per(inline, "distinct_users", 100), "distinct_users", 0, at=1)
    data = _per(_per(data, "avg_delay", 12.0), "fairness", 1.0)
    p = tmp_path / "r.json"
    p.write_text(json.dumps(data))
    assert load_results(p)["per_episode"]["distinct_users"][:2] == [100, 0]


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ('{"n_users": ' + "9" * 5000 + "}", "not a JSON results file"),
        ("[" * 100_000 + "]" * 100_000, "not a JSON results file"),
        ('{"n_users": 1e400}', "n_users: expected a positive integer"),
        ('{"fairness": NaN}', None),
    ],
)
def test_json_that_python_cannot_hold_is_refused(
    inline: dict[str, Any], tmp_path: Path, text: str, match: str | None
) -> None:
    p = tmp_path / "r.json"
    if match is None:  # a NaN literal among the values
        body = json.dumps(inline).replace('"fairness": [', '"fairness": [NaN, ', 1)
        data = json.loads(body)
        data["per_episode"]["fairness"].pop()
        p.write_text(json.dumps(data))
        _refused(p, "fairness: expected numbers from 0 to 1")
        return
    if text.startswith('{"n_users": 1e'):
        text = json.dumps(inline).replace('"n_users": 100', '"n_users": 1e400')
    p.write_text(text)
    _refused(p, match)


def test_a_streamed_line_out_of_range_is_refused(streamed: Path, tmp_path: Path) -> None:
    p = _copy(streamed, tmp_path)
    lines = (tmp_path / "r.episodes.jsonl").read_text().splitlines()
    rec = json.loads(lines[1]) | {"distinct_users": -5}
    lines[1] = json.dumps(rec)
    (tmp_path / "r.episodes.jsonl").write_text("\n".join(lines) + "\n")
    _refused(p, "per_episode.distinct_users: expected integers from 0 to N")


def test_a_missing_n_users_is_looked_up_only_among_bundled_names(
    inline: dict[str, Any], tmp_path: Path
) -> None:
    data = {k: v for k, v in inline.items() if k != "n_users"}
    p = tmp_path / "r.json"
    p.write_text(json.dumps(data))
    assert load_results(p)["n_users"] == 100
    (tmp_path / "s.yaml").write_text("name: s\n")
    p.write_text(json.dumps(data | {"scenario": str(tmp_path / "s.yaml")}))
    _refused(p, "missing field 'n_users' .* is not a bundled name")


def test_a_family_run_is_bounded_by_the_familys_largest_draw(tmp_path: Path) -> None:
    """A family's header holds one draw's N and T; its episodes are checked against the
    family's largest draw (150 users, 67 slots for families/mixed)."""
    out = tmp_path / "f.json"
    r = evaluate("families/mixed", "greedy", episodes=4, out=out)
    users = r["per_episode"]["distinct_users"]
    assert max(users) > r["n_users"]  # the case this bound is for
    assert load_results(out)["per_episode"]["distinct_users"] == users
    data = json.loads(out.read_text())
    data["per_episode"]["distinct_users"][0] = 151
    out.write_text(json.dumps(data))
    _refused(out, "distinct_users: expected integers from 0 to N = 150")
