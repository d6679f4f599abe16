"""Hostile scenario files through the CLI, in process: every file of this folder is refused by
``validate`` and by ``evaluate`` with the same single line ``uavmulti: error: FILE: ...``, exit 2;
never a traceback, an "internal error", a warning or a hang. The files under ``accepted/`` are
odd but valid: both commands run them.

Each corpus file starts with a ``# tries:`` comment saying what it attempts. Cases that cannot
be a file in the repository (a directory, a missing path, a pipe, a device, a file over the
size limit, an unreadable file) are made here.
"""

from __future__ import annotations

import os
import time
from pathlib import Path

import pytest

from uavmulti.cli.app import main
from uavmulti.scenario import ScenarioError, load_scenario, yamlfile
from uavmulti.scenario.limits import MAX_FILE_BYTES

HERE = Path(__file__).resolve().parent
CORPUS = sorted(HERE.glob("*.yaml"))
ACCEPTED = sorted((HERE / "accepted").glob("*.yaml"))
BASE = "name: t\nusers:\n  clusters:\n    - {weight: 1.0, mean: [500, 500], variance: 100}\n"


def run_cli(capsys, *argv: str) -> tuple[int, str, str]:
    capsys.readouterr()
    rc = main(list(argv))
    out = capsys.readouterr()
    return rc, out.out, out.err


def refused_line(capsys, path: Path, tmp_path: Path) -> str:
    """Refused by validate and by evaluate with the same one line; returns it."""
    lines = []
    for argv in (
        ("validate", str(path)),
        (
            "evaluate",
            str(path),
            "--policy",
            "greedy",
            "--episodes",
            "2",
            "--out",
            str(tmp_path / "x.json"),
        ),
    ):
        t0 = time.perf_counter()
        rc, out, err = run_cli(capsys, *argv)
        assert time.perf_counter() - t0 < 10, f"{argv[0]} took too long"
        assert rc == 2, (argv[0], rc, err)
        assert err.endswith("\n") and err.count("\n") == 1, f"not one line: {err!r}"
        assert err.startswith("uavmulti: error: "), err
        assert str(path) in err, "the message must name the file"
        assert "Traceback" not in err and "internal error" not in err
        assert out == ""
        lines.append(err)
    assert lines[0] == lines[1], "validate and evaluate must say the same"
    assert not (tmp_path / "x.json").exists()
    return lines[0]


def test_corpus_is_large_and_documented():
    assert len(CORPUS) >= 25
    for p in [*CORPUS, *ACCEPTED]:
        head = p.read_bytes().removeprefix(b"\xef\xbb\xbf").split(b"\n", 1)[0]
        assert head.startswith((b"# tries: ", b"# accepts: ")), p.name


@pytest.mark.filterwarnings("error")
@pytest.mark.parametrize("path", CORPUS, ids=[p.stem for p in CORPUS])
def test_hostile_file_is_refused_in_one_line(capsys, tmp_path, path):
    refused_line(capsys, path, tmp_path)


# what each family of files must name (a field, or the YAML problem)
EXPECTED = {
    "size_users_count": "users.count: one episode would need about",
    "size_cells_per_side": "area.cells_per_side: one episode would need about",
    "size_slots": "uavs.slots: one episode would need about",
    "size_history": "observation.history: one episode would need about",
    "size_team_uavs": "uavs.count: one episode would need about",
    "number_side_inf": "area.side: expected a finite number",
    "number_mean_nan": "users.clusters[0].mean[0]: expected a finite number",
    "number_velocity_inf": "users.clusters[0].velocity[0]: expected a finite number",
    "number_as_string": "area.side: expected a number, got a string",
    "number_as_bool": "users.count: expected a number, got a boolean",
    "mixture_no_mass_inside": "users.clusters: users.out_of_area=resample: the mixture puts "
    "almost no mass inside the area",
    "yaml_duplicate_top_key": "line 6, column 1: duplicate key 'name' (first given on line 2)",
    "yaml_duplicate_nested_key": "line 8, column 3: duplicate key 'side' (first given on line 7)",
    "yaml_alias_bomb": "YAML aliases (*a) are not allowed",
    "yaml_deep_nesting": "nested deeper than 32 levels",
    "yaml_python_tag": "could not determine a constructor for the tag",
    "bytes_latin1": "not UTF-8 text (byte 0xe9",
    "top_level_list": "expected a mapping of scenario fields, got a list",
}


@pytest.mark.parametrize("stem, text", sorted(EXPECTED.items()))
def test_hostile_message_names_the_field(capsys, tmp_path, stem, text):
    assert text in refused_line(capsys, HERE / f"{stem}.yaml", tmp_path)


@pytest.mark.filterwarnings("error")
@pytest.mark.parametrize("path", ACCEPTED, ids=[p.stem for p in ACCEPTED])
def test_odd_but_valid_file_runs(capsys, tmp_path, path):
    rc, out, err = run_cli(capsys, "validate", str(path))
    assert rc == 0 and err == "", err
    out_file = tmp_path / "r.json"
    rc, out, err = run_cli(
        capsys,
        "evaluate",
        str(path),
        "--policy",
        "greedy",
        "--episodes",
        "2",
        "--out",
        str(out_file),
    )
    assert rc == 0, err
    assert "error" not in err and "Warning" not in err
    assert out_file.is_file()


# ------------------------------------------------------------------ cases made on the fly
def test_directory(capsys, tmp_path):
    d = tmp_path / "folder.yaml"
    d.mkdir()
    assert "is a directory" in refused_line(capsys, d, tmp_path)


def test_missing_file(capsys, tmp_path):
    assert "no such scenario file" in refused_line(capsys, tmp_path / "nope.yaml", tmp_path)


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="needs named pipes")
def test_named_pipe_is_not_opened(capsys, tmp_path):
    fifo = tmp_path / "pipe.yaml"
    os.mkfifo(fifo)  # opening it would block until a writer comes: it must not be opened
    assert "not a regular file" in refused_line(capsys, fifo, tmp_path)


@pytest.mark.skipif(not Path("/dev/zero").exists(), reason="needs /dev/zero")
def test_endless_device(capsys, tmp_path):
    assert "not a regular file" in refused_line(capsys, Path("/dev/zero"), tmp_path)


def test_file_over_the_size_limit(capsys, tmp_path):
    big = tmp_path / "big.yaml"
    big.write_text(BASE + "description: " + "x" * MAX_FILE_BYTES + "\n", encoding="utf-8")
    line = refused_line(capsys, big, tmp_path)
    assert f"({MAX_FILE_BYTES} bytes)" in line


def test_file_just_under_the_size_limit_is_read_and_refused_by_field(tmp_path):
    # the largest file accepted, made of as many YAML nodes as fit: parsed, and refused by the
    # field it puts in the wrong place (how long it takes is not asserted: speed is measured in
    # benchmarks, not tests)
    body = BASE + "description: [" + "0, " * ((MAX_FILE_BYTES - len(BASE) - 40) // 3) + "0]\n"
    assert len(body.encode()) <= MAX_FILE_BYTES
    p = tmp_path / "wide.yaml"
    p.write_text(body, encoding="utf-8")
    with pytest.raises(ScenarioError, match="description"):
        load_scenario(p)


def test_unreadable_file(capsys, tmp_path, monkeypatch):
    p = tmp_path / "secret.yaml"
    p.write_text(BASE, encoding="utf-8")

    def denied(*args, **kwargs):
        raise PermissionError(13, "Permission denied", str(p))

    # chmod 000 does not stop root, so the refusal of open() is simulated
    monkeypatch.setattr(yamlfile, "open", denied, raising=False)
    line = refused_line(capsys, p, tmp_path)
    assert "cannot read file (Permission denied)" in line


@pytest.mark.skipif(os.geteuid() == 0, reason="root reads any file")
def test_unreadable_file_for_real(capsys, tmp_path):
    p = tmp_path / "secret.yaml"
    p.write_text(BASE, encoding="utf-8")
    p.chmod(0)
    try:
        assert "Permission denied" in refused_line(capsys, p, tmp_path)
    finally:
        p.chmod(0o600)


def test_override_is_checked_like_a_file(capsys, tmp_path):
    p = tmp_path / "ok.yaml"
    p.write_text(BASE, encoding="utf-8")
    for argv in (
        ("validate", str(p), "--set", "n_users=100000000000"),
        (
            "evaluate",
            str(p),
            "--policy",
            "greedy",
            "--episodes",
            "2",
            "--set",
            "n_users=100000000000",
            "--out",
            str(tmp_path / "x.json"),
        ),
    ):
        rc, _, err = run_cli(capsys, *argv)
        assert rc == 2 and err.count("\n") == 1
        assert str(p) in err and "users.count: one episode would need about" in err
    for value, text in (
        ("slots=.inf", "uavs.slots"),
        ("coverage_radius=.nan", "finite"),
        ("n_uavs=true", "boolean"),
        ("name=*x", "alias"),
    ):
        rc, _, err = run_cli(capsys, "validate", str(p), "--set", value)
        assert rc == 2 and err.count("\n") == 1 and text in err, err


@pytest.mark.parametrize("stem", ["size_users_count", "number_side_inf", "yaml_duplicate_top_key"])
def test_train_refuses_what_validate_refuses(capsys, tmp_path, stem):
    path = HERE / f"{stem}.yaml"
    rc, _, line = run_cli(capsys, "validate", str(path))
    assert rc == 2
    rc, _, err = run_cli(
        capsys, "train", str(path), "--episodes", "1", "--runs-dir", str(tmp_path / "runs")
    )
    assert rc == 2 and err == line
    assert not any((tmp_path / "runs").rglob("*.zip"))


def test_nul_bytes_in_valid_utf8(capsys, tmp_path):
    p = tmp_path / "nul.yaml"
    p.write_bytes(BASE.encode() + b"description: a\x00b\n")
    assert "it contains NUL bytes" in refused_line(capsys, p, tmp_path)
