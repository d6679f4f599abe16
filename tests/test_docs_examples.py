"""The python examples of the docs work when followed word for word, and keep the layers.

Every ```` ```python ```` block of ``docs/*.md`` and ``README.md`` is one of two kinds. A block
right after a line ``<!-- example: new file PATH[, imported in INIT] -->`` or ``<!-- example: end
of PATH -->`` is code that goes into the package: it is written to a new module (and ``from .
import MODULE`` appended to ``INIT``) or appended to an existing one, in a copy of the package.
Every other block is a script, run in its own process against that copy once all the code is in
place. The copy must then still pass the layout checks of ``tests/test_layout.py`` (no import
against the flow of the layers, no import cycle).
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from test_layout import import_cycle, imports_against_the_flow

REPO = Path(__file__).resolve().parents[1]
DOCS = [*sorted((REPO / "docs").glob("*.md")), REPO / "README.md"]
MARK = re.compile(
    r"<!-- example: (?:new file (?P<new>[\w/.]+\.py)(?:, imported in (?P<init>[\w/.]+\.py))?"
    r"|end of (?P<end>[\w/.]+\.py)) -->"
)
BLOCK = re.compile(r"^```python\n(.*?)^```$", re.S | re.M)
TIMEOUT_S = 120


def examples(path: Path) -> list[tuple[re.Match[str] | None, str]]:
    """(the placement mark or None for a script, the code) of every python block of ``path``."""
    text = path.read_text(encoding="utf-8")
    out = []
    for block in BLOCK.finditer(text):
        before = text[: block.start()].rstrip("\n").rsplit("\n", 1)[-1]
        mark = MARK.fullmatch(before.strip())
        if before.strip().startswith("<!-- example") and mark is None:
            raise AssertionError(f"{path.name}: unreadable example mark {before!r}")
        out.append((mark, block.group(1)))
    return out


def place(root: Path, mark: re.Match[str], code: str) -> None:
    """Put one block into the package copy under ``root`` as its mark says."""
    if mark["end"]:
        target = root / mark["end"]
        assert target.is_file(), f"{mark['end']}: no such module to add the example to"
        target.write_text(target.read_text(encoding="utf-8") + "\n\n" + code, encoding="utf-8")
        return
    target = root / mark["new"]
    assert not target.exists(), f"{mark['new']}: the example would overwrite a module"
    target.write_text(code, encoding="utf-8")
    if mark["init"]:
        init = root / mark["init"]
        assert init.parent == target.parent, "a module is imported by its own package"
        line = f"from . import {target.stem}  # noqa: F401\n"
        init.write_text(init.read_text(encoding="utf-8") + "\n" + line, encoding="utf-8")


def test_the_docs_have_examples_of_both_kinds():
    found = [ex for doc in DOCS for ex in examples(doc)]
    assert any(m is not None for m, _ in found) and any(m is None for m, _ in found)
    marks = [m for m, _ in examples(REPO / "docs" / "extending.md") if m is not None]
    assert {m["new"] or m["end"] for m in marks} == {
        "uavmulti/policies/stay_then_random.py",
        "uavmulti/envs/observations.py",
        "uavmulti/rl/networks.py",
    }


@pytest.mark.slow
def test_an_absolute_import_of_its_own_package_is_a_cycle(tmp_path):
    """What the policy example warns about: ``from uavmulti.policies import ...`` in a module
    that the package imports is a cycle, and the layout check finds it."""
    shutil.copytree(
        REPO / "uavmulti", tmp_path / "uavmulti", ignore=shutil.ignore_patterns("__pycache__")
    )
    mark = MARK.fullmatch(
        "<!-- example: new file uavmulti/policies/mine.py, imported in uavmulti/policies/__init__.py -->"
    )
    assert mark is not None
    place(tmp_path, mark, "from uavmulti.policies import Policy\n")
    cycle = import_cycle(tmp_path / "uavmulti")
    assert cycle is not None and "uavmulti.policies.mine" in cycle


@pytest.mark.slow
def test_the_examples_work_followed_word_for_word(tmp_path):
    shutil.copytree(
        REPO / "uavmulti", tmp_path / "uavmulti", ignore=shutil.ignore_patterns("__pycache__")
    )
    scripts = []
    for doc in DOCS:
        for mark, code in examples(doc):
            if mark is None:
                scripts.append((doc.name, code))
            else:
                place(tmp_path, mark, code)
    assert import_cycle(tmp_path / "uavmulti") is None
    assert imports_against_the_flow(tmp_path / "uavmulti") == []
    env = {**os.environ, "PYTHONPATH": str(tmp_path), "MPLBACKEND": "Agg"}
    for i, (doc, code) in enumerate(scripts):
        script = tmp_path / f"example_{i}.py"
        script.write_text(code, encoding="utf-8")
        proc = subprocess.run(
            [sys.executable, str(script)],
            cwd=tmp_path,
            env=env,
            capture_output=True,
            text=True,
            timeout=TIMEOUT_S,
            check=False,
        )
        assert proc.returncode == 0, f"{doc}, example {i}:\n{code}\n{proc.stderr[-3000:]}"
