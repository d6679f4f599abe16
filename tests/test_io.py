"""Atomic writes: a failing writer leaves the old file intact and no temporary behind."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from uavmulti.io import atomic_path, atomic_write_text, read_json, to_jsonable, write_json


def test_atomic_write_replaces(tmp_path):
    p = tmp_path / "sub" / "f.txt"
    atomic_write_text(p, "one")
    atomic_write_text(p, "two")
    assert p.read_text() == "two"
    assert [q.name for q in p.parent.iterdir()] == ["f.txt"]


def test_failing_writer_leaves_old_file_intact(tmp_path):
    p = tmp_path / "results.json"
    write_json(p, {"a": 1})
    before = p.read_bytes()
    with pytest.raises(RuntimeError, match="boom"):
        with atomic_path(p) as tmp:
            tmp.write_text('{"a": 2, "half": ')
            raise RuntimeError("boom")
    assert p.read_bytes() == before
    assert [q.name for q in tmp_path.iterdir()] == ["results.json"]  # temporary removed


def test_failing_writer_creates_nothing(tmp_path):
    p = tmp_path / "model.zip"
    with pytest.raises(OSError):
        with atomic_path(p, suffix=".zip") as tmp:
            assert tmp.name.endswith(".zip") and tmp.parent == tmp_path
            raise OSError("disk full")
    assert list(tmp_path.iterdir()) == []


def test_write_json_nan_and_numpy(tmp_path):
    p = tmp_path / "r.json"
    data = {
        "x": np.float32(1.5),
        "n": np.int64(3),
        "arr": np.arange(3),
        "nan": math.nan,
        "t": (1, 2),
    }
    write_json(p, data)
    assert read_json(p) == {"x": 1.5, "n": 3, "arr": [0, 1, 2], "nan": None, "t": [1, 2]}
    text = p.read_text()
    assert "NaN" not in text and text.endswith("\n")
    write_json(tmp_path / "again.json", data)
    assert (tmp_path / "again.json").read_bytes() == p.read_bytes()


def test_to_jsonable_inf():
    assert to_jsonable([math.inf, -math.inf, 1.0]) == [None, None, 1.0]
    assert json.dumps(to_jsonable({1: np.bool_(True)})) == '{"1": true}'
