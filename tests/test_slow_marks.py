"""Every test that trains a model or starts a Python process is marked slow.

``make test-fast`` (``pytest -m "not slow"``) leaves those out; a new test that trains or runs a
script end to end and forgets the mark would make the fast run slow again. Found by reading each
test's source (and that of the module-level helpers it calls, one level deep).
"""

from __future__ import annotations

import ast
from pathlib import Path

TESTS = Path(__file__).resolve().parent
#: Calls that train a model or start a process.
SLOW_CALLS = {
    "train",
    "train_run",
    "learn",
    "run",
    "Popen",
    "check_output",
    "check_call",
}
#: ``run`` counts only as ``subprocess.run``.
_ATTR_OWNER = {"run": "subprocess"}


def _slow_calls(fn: ast.AST) -> set[str]:
    out = set()
    for node in ast.walk(fn):
        if not isinstance(node, ast.Call):
            continue
        f = node.func
        if isinstance(f, ast.Attribute) and f.attr in SLOW_CALLS:
            owner = _ATTR_OWNER.get(f.attr)
            if owner is None or (isinstance(f.value, ast.Name) and f.value.id == owner):
                out.add(f.attr)
        elif isinstance(f, ast.Name) and f.id in SLOW_CALLS - {"run"}:
            out.add(f.id)
    return out


def _called_names(fn: ast.AST) -> set[str]:
    return {
        n.func.id for n in ast.walk(fn) if isinstance(n, ast.Call) and isinstance(n.func, ast.Name)
    }


def _is_slow(fn: ast.FunctionDef, module_marked: bool) -> bool:
    return module_marked or any("slow" in ast.unparse(d) for d in fn.decorator_list)


def unmarked_slow_tests() -> list[str]:
    found = []
    for path in sorted(TESTS.rglob("test_*.py")):
        tree = ast.parse(path.read_text(encoding="utf-8"))
        funcs = {n.name: n for n in tree.body if isinstance(n, ast.FunctionDef)}
        module_marked = any(
            isinstance(n, ast.Assign)
            and any(isinstance(t, ast.Name) and t.id == "pytestmark" for t in n.targets)
            and "slow" in ast.unparse(n.value)
            for n in tree.body
        )
        for name, fn in funcs.items():
            if not name.startswith("test_") or _is_slow(fn, module_marked):
                continue
            calls = _slow_calls(fn)
            for helper in _called_names(fn) & set(funcs):
                if not helper.startswith("test_"):
                    calls |= _slow_calls(funcs[helper])
            if calls:
                found.append(f"{path.relative_to(TESTS)}::{name} ({', '.join(sorted(calls))})")
    return found


def test_tests_that_train_or_start_processes_are_marked_slow() -> None:
    assert unmarked_slow_tests() == []


def test_the_check_finds_an_unmarked_training(tmp_path: Path) -> None:
    src = "def helper():\n    return train(cfg)\n\ndef test_x():\n    helper()\n"
    tree = ast.parse(src)
    fn = tree.body[1]
    assert _called_names(fn) == {"helper"} and _slow_calls(tree.body[0]) == {"train"}
    assert _slow_calls(ast.parse("subprocess.run(['x'])")) == {"run"}
    assert _slow_calls(ast.parse("env.run(3)")) == set()
