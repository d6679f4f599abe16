"""The package layout: imports flow one way, and every module stays small enough to read.

Every ``import`` and ``from … import`` inside ``uavmulti`` is read with :mod:`ast` — at module
level, inside functions and under ``TYPE_CHECKING`` alike — so a lazy import cannot hide a
circle. Two graphs are checked: modules, and the layers (subpackages and top-level modules).
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1] / "uavmulti"

#: The layers, lowest first: a layer may import only layers before it (and itself).
LAYERS = (
    ("io", "lattice", "channel", "console", "arg_types"),
    ("scenario",),
    ("sim",),
    ("envs",),
    ("oracle",),
    ("planners",),
    ("rl",),
    ("policies",),
    ("analysis",),
    ("experiments",),
    ("cli",),
)
MAX_LINES = 500


def _module_name(path: Path, root: Path = ROOT) -> str:
    parts = ["uavmulti", *path.relative_to(root).with_suffix("").parts]
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _modules(root: Path = ROOT) -> dict[str, Path]:
    return {_module_name(p, root): p for p in sorted(root.rglob("*.py"))}


def _imports(name: str, path: Path, known: set[str]) -> set[str]:
    """The uavmulti modules ``name`` imports (a package import counts as its ``__init__``)."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    is_pkg = path.name == "__init__.py"
    package = name if is_pkg else name.rpartition(".")[0]
    out: set[str] = set()

    def add(target: str) -> None:
        while target and target not in known:
            target = target.rpartition(".")[0]
        if target and target != name:
            out.add(target)

    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.startswith("uavmulti"):
                    add(alias.name)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - (node.level - 1)]
                mod = ".".join([*base, node.module] if node.module else base)
            else:
                mod = node.module or ""
            if not mod.startswith("uavmulti"):
                continue
            for alias in node.names:  # `from pkg import module` imports the module
                sub = f"{mod}.{alias.name}"
                add(sub if sub in known else mod)
        elif isinstance(node, ast.Call) and getattr(node.func, "attr", None) == "import_module":
            arg = node.args[0] if node.args else None
            if isinstance(arg, ast.Constant) and str(arg.value).startswith("uavmulti"):
                add(str(arg.value))
    return out


def _graph(root: Path = ROOT) -> dict[str, set[str]]:
    """Module -> the uavmulti modules it imports, for the package at ``root``."""
    mods = _modules(root)
    known = set(mods)
    return {name: _imports(name, path, known) for name, path in mods.items()}


def _layer(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else ""


def _find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(v: str) -> list[str] | None:
        state[v] = 1
        stack.append(v)
        for w in sorted(graph.get(v, ())):
            if state.get(w) == 1:
                return [*stack[stack.index(w) :], w]
            if state.get(w) is None and (c := visit(w)):
                return c
        stack.pop()
        state[v] = 2
        return None

    for v in sorted(graph):
        if state.get(v) is None and (c := visit(v)):
            return c
    return None


def test_the_graph_is_read():
    g = _graph()
    assert "uavmulti.envs.coverage" in g
    assert "uavmulti.scenario" in {m.rsplit(".", 1)[0] for m in g["uavmulti.envs.coverage"]} | set(
        g["uavmulti.envs.coverage"]
    )


def import_cycle(root: Path = ROOT) -> list[str] | None:
    """A cycle of imports among the modules of the package at ``root``, or None."""
    # the package root re-exports the public API; its own edges are not part of the flow
    g = {k: {m for m in v if m != "uavmulti"} for k, v in _graph(root).items() if k != "uavmulti"}
    return _find_cycle(g)


def imports_against_the_flow(root: Path = ROOT) -> list[str]:
    """``module -> dependency`` for every import of a higher layer in the package at ``root``."""
    rank = {name: i for i, group in enumerate(LAYERS) for name in group}
    bad = []
    for mod, deps in _graph(root).items():
        src = _layer(mod)
        if src in ("", "__main__"):
            continue
        assert src in rank, f"{mod}: layer {src!r} is not in LAYERS (add it where it belongs)"
        for dep in deps:
            dst = _layer(dep)
            if dst == "":  # the package root: only its version string may be read
                continue
            if rank[dst] > rank[src]:
                bad.append(f"{mod} -> {dep}")
    return sorted(bad)


def test_no_module_import_cycle():
    cycle = import_cycle()
    assert cycle is None, " -> ".join(cycle or [])


def test_layers_import_only_lower_layers():
    bad = imports_against_the_flow()
    assert not bad, "imports against the flow:\n" + "\n".join(bad)


@pytest.mark.parametrize("name", sorted(_modules()))
def test_module_is_small(name):
    lines = _modules()[name].read_text(encoding="utf-8").count("\n")
    assert lines <= MAX_LINES, f"{name}: {lines} lines (limit {MAX_LINES})"


# ------------------------------------------------------------------ the map in docs/extending.md
EXTENDING = ROOT.parent / "docs" / "extending.md"


def _layout_table() -> set[str]:
    """The modules the layout table of docs/extending.md names, as paths under the repository:
    a row's first cell is a module (``uavmulti/io.py``) or a package (``uavmulti/sim/``), whose
    modules are the ``name.py`` written in backticks in the row's second cell."""
    named: set[str] = set()
    for line in EXTENDING.read_text(encoding="utf-8").splitlines():
        cells = [c.strip() for c in line.split("|")]
        if len(cells) < 4 or not re.fullmatch(r"`uavmulti/[\w/.]*`", cells[1]):
            continue
        first = cells[1].strip("`")
        if first.endswith(".py"):
            named.add(first)
        else:
            named.update(first + m for m in re.findall(r"`(\w+\.py)`", cells[2]))
    return named


def test_every_module_is_in_the_layout_table():
    named = _layout_table()
    assert "uavmulti/sim/step.py" in named and "uavmulti/io.py" in named  # the table is read
    modules = {
        p.relative_to(ROOT.parent).as_posix() for p in ROOT.rglob("*.py") if p.name != "__init__.py"
    }
    missing, stale = sorted(modules - named), sorted(named - modules)
    assert not missing, "docs/extending.md's layout table does not name: " + ", ".join(missing)
    assert not stale, "docs/extending.md's layout table names modules that do not exist: " + (
        ", ".join(stale)
    )
