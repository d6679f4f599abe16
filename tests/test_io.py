"""Atomic writes (a failing writer leaves the old file intact and no temporary behind), the
usual file mode without touching the umask, and the one figure maker and saver."""

from __future__ import annotations

import json
import math
import os
import stat
from pathlib import Path

import numpy as np
import pytest

from uavmulti.io import (
    atomic_path,
    atomic_write_bytes,
    atomic_write_text,
    new_figure,
    read_json,
    save_figure,
    to_jsonable,
    write_json,
)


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


@pytest.fixture
def umask():
    """Set the process umask for a test (and restore it); returns a setter."""
    old = os.umask(0o022)

    def set_mask(mask: int) -> int:
        os.umask(mask)
        return mask

    yield set_mask
    os.umask(old)


def _no_umask(*_args):
    raise AssertionError("os.umask called: it changes the umask of every thread")


@pytest.mark.parametrize("mask", [0o022, 0o077, 0o002])
def test_files_get_the_usual_mode_and_the_umask_is_never_touched(
    tmp_path, monkeypatch, umask, mask
):
    umask(mask)
    monkeypatch.setattr(os, "umask", _no_umask)
    write_json(tmp_path / "r.json", {"a": 1})
    atomic_write_bytes(tmp_path / "b.bin", b"x")
    with atomic_path(tmp_path / "m.zip", suffix=".zip") as tmp:
        assert stat.S_IMODE(tmp.stat().st_mode) == 0o666 & ~mask  # already while writing
        tmp.write_bytes(b"PK")
    fig = new_figure(1, 1)
    save_figure(fig, tmp_path / "f.png")
    for name in ("r.json", "b.bin", "m.zip", "f.png"):
        assert stat.S_IMODE((tmp_path / name).stat().st_mode) == 0o666 & ~mask, name
    monkeypatch.undo()
    assert os.umask(mask) == mask  # the umask the test set is still in force


def test_temporary_names_do_not_clash(tmp_path):
    p = tmp_path / "r.json"
    with atomic_path(p) as a, atomic_path(p) as b:
        assert a != b and a.parent == b.parent == tmp_path
        assert a.name.startswith(".r.json.") and a.exists() and b.exists()
        a.write_text("1")
        b.write_text("2")
    assert p.read_text() == "1"  # the outer writer finished last
    assert [q.name for q in tmp_path.iterdir()] == ["r.json"]


def _draw():
    fig = new_figure(3, 2, dpi=50)
    fig.add_subplot().plot([0, 1, 2], [0, 1, 0])
    return fig


def test_new_figure_is_an_agg_figure_without_pyplot():
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    fig = new_figure(3, 2, dpi=50)
    assert isinstance(fig.canvas, FigureCanvasAgg)
    assert tuple(fig.get_size_inches()) == (3, 2) and fig.dpi == 50
    assert new_figure(3, 2, layout="constrained").get_layout_engine() is not None


def test_save_figure_atomic_and_reproducible(tmp_path):
    p = save_figure(_draw(), tmp_path / "sub" / "a.png")
    assert p == tmp_path / "sub" / "a.png" and p.read_bytes().startswith(b"\x89PNG")
    assert b"Software" not in p.read_bytes()  # no version stamp: same figure, same bytes
    save_figure(_draw(), tmp_path / "sub" / "b.png")
    assert (tmp_path / "sub" / "b.png").read_bytes() == p.read_bytes()
    assert sorted(q.name for q in p.parent.iterdir()) == ["a.png", "b.png"]
    assert save_figure(_draw(), tmp_path / "c.svg").read_text().lstrip().startswith("<?xml")
    # an extension matplotlib does not know: a PNG under that name (as before)
    assert save_figure(_draw(), tmp_path / "d.out").read_bytes().startswith(b"\x89PNG")


def test_save_figure_failure_keeps_the_old_file(tmp_path):
    p = tmp_path / "a.png"
    p.write_bytes(b"old")

    class Broken:
        canvas = new_figure().canvas

        def savefig(self, *_a, **_k):
            raise OSError("disk full")

    with pytest.raises(OSError, match="disk full"):
        save_figure(Broken(), p)
    assert p.read_bytes() == b"old" and [q.name for q in tmp_path.iterdir()] == ["a.png"]


@pytest.mark.parametrize("error", [OSError, KeyboardInterrupt])
def test_an_interrupted_save_figure_removes_its_temporary(tmp_path, error):
    class Stopped:
        canvas = new_figure().canvas

        def savefig(self, path, **_k):
            assert Path(path).is_file()  # the temporary exists while the figure is drawn
            raise error

    with pytest.raises(error):
        save_figure(Stopped(), tmp_path / "a.png")
    assert list(tmp_path.iterdir()) == []


def test_save_figure_removes_what_a_killed_save_of_it_left(tmp_path):
    """A killed writer (SIGKILL) leaves its empty temporary; the next save of that figure
    removes it, and only the temporaries of that figure."""
    left = tmp_path / ".a.png.0a1b2c3d.tmp.png"
    other = tmp_path / ".b.png.0a1b2c3d.tmp.png"
    left.write_bytes(b"")
    other.write_bytes(b"")
    save_figure(_draw(), tmp_path / "a.png")
    assert sorted(q.name for q in tmp_path.iterdir()) == [other.name, "a.png"]
    assert (tmp_path / "a.png").read_bytes().startswith(b"\x89PNG")


@pytest.mark.skipif(os.name != "posix", reason="POSIX locks")
def test_save_figure_keeps_the_temporary_of_a_save_still_running(tmp_path):
    from uavmulti.io import remove_stale_temporaries

    target = tmp_path / "a.png"

    class Slow:
        canvas = new_figure().canvas

        def savefig(self, path, **_k):
            # another writer looking for stale temporaries meanwhile finds this one locked
            assert remove_stale_temporaries(target, suffix=".png") == []
            _draw().savefig(path, format="png")

        def clf(self):
            pass

    save_figure(Slow(), target)
    assert target.read_bytes().startswith(b"\x89PNG") and list(tmp_path.iterdir()) == [target]


# ------------------------------------------------------------------- stale temporaries, regular files
def test_stale_temporaries_of_the_target_only_are_removed(tmp_path):
    from uavmulti.io import remove_stale_temporaries

    target = tmp_path / "r.json"
    stale = [tmp_path / ".r.json.0a1b2c3d.tmp", tmp_path / ".r.json.ffffffff.tmp"]
    kept = [
        tmp_path / ".r.json.0a1b2c3d.tmp.png",  # another suffix
        tmp_path / ".r.json.0a1b2c3.tmp",  # not 8 hex digits
        tmp_path / ".r.json.0A1B2C3D.tmp",  # not what atomic_path makes
        tmp_path / ".r.jsonx.0a1b2c3d.tmp",  # another target
        tmp_path / ".x.r.json.0a1b2c3d.tmp",
        tmp_path / "r.json.0a1b2c3d.tmp",
        tmp_path / ".r.episodes.jsonl.0a1b2c3d.tmp",
    ]
    for p in stale + kept:
        p.write_text("x")
    (tmp_path / ".r.json.00000000.tmp").mkdir()  # a folder of that name
    outside = tmp_path / "outside.txt"
    outside.write_text("keep")
    (tmp_path / ".r.json.11111111.tmp").symlink_to(outside)  # a link of that name
    assert sorted(remove_stale_temporaries(target)) == sorted(stale)
    assert all(p.exists() for p in kept) and not any(p.exists() for p in stale)
    assert (tmp_path / ".r.json.00000000.tmp").is_dir() and outside.read_text() == "keep"
    assert (tmp_path / ".r.json.11111111.tmp").is_symlink()
    assert remove_stale_temporaries(tmp_path / "absent" / "r.json") == []


@pytest.mark.skipif(os.name != "posix", reason="POSIX locks")
def test_the_temporary_of_a_living_writer_is_kept(tmp_path):
    from uavmulti.io import remove_stale_temporaries

    target = tmp_path / "r.json"
    with atomic_path(target, lock=True) as tmp:
        tmp.write_text("in flight")
        assert remove_stale_temporaries(target) == [] and tmp.read_text() == "in flight"
    assert target.read_text() == "in flight"
    with pytest.raises(FileNotFoundError), atomic_path(target) as tmp:
        # without the lock it counts as left by a killed writer, and its rename then fails
        assert remove_stale_temporaries(target) == [tmp] and not tmp.exists()
    assert target.read_text() == "in flight"


def test_open_regular_refuses_devices_fifos_folders_and_links(tmp_path):
    from uavmulti.io import open_regular

    f = tmp_path / "f.txt"
    f.write_text("ok")
    with open_regular(f, "thing") as fh:
        assert fh.read() == b"ok"
    os.mkfifo(tmp_path / "fifo")
    for p in (tmp_path / "fifo", tmp_path, "/dev/zero"):
        with pytest.raises(ValueError, match="not a regular file \\(the thing must be one\\)"):
            open_regular(p, "thing")
    (tmp_path / "link").symlink_to(f)
    assert open_regular(tmp_path / "link", "thing").read() == b"ok"
    with pytest.raises(ValueError, match="link: a symbolic link"):
        open_regular(tmp_path / "link", "thing", follow_symlinks=False)
    with pytest.raises(FileNotFoundError, match="no such thing"):
        open_regular(tmp_path / "absent", "thing")
