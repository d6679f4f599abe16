"""README tables generated from a sweep's committed results, never typed by hand.

A results folder (``docs/results/paper``) holds the small files of a finished sweep:
``table.csv``, ``summary.md``, ``reproduction.md`` (where the sweep has the paper's claims) and
``figures/*.png`` (:func:`collect` copies them from a sweep's ``--out``). :func:`readme_block`
renders them into the text between two marker lines of the README::

    <!-- sweep:paper:begin -->
    ...generated...
    <!-- sweep:paper:end -->

The block holds the status line, the distinct-users table and the claims table of
``reproduction.md`` (without one: the first table of ``summary.md``), then links to the figures
and files, relative to the README's folder. The same files give the same block, byte for byte.
:func:`update_readme` rewrites the block in place (atomically) or, with ``check``, only says
whether it differs; a test compares the committed README with the committed results, so a
README whose block was edited by hand, or not regenerated after the results changed, fails.
Where the results folder does not exist yet the block is :func:`pending_block`.
"""

from __future__ import annotations

import os
import shutil
from pathlib import Path

from ..io import atomic_write_bytes, atomic_write_text, open_regular
from .figures import FIGURES

__all__ = [
    "MAX_RESULT_FILE_BYTES",
    "RESULT_FILES",
    "begin_marker",
    "collect",
    "current_block",
    "end_marker",
    "pending_block",
    "readme_block",
    "replace_block",
    "update_readme",
]

#: The files a results folder keeps from a sweep's ``--out`` (besides ``figures/*.png``).
RESULT_FILES = ("table.csv", "summary.md", "reproduction.md")
_KINDS = {
    "learning_curve": "learning curves",
    "ccdf": "ccdf of distinct users",
    "delay_cdf": "delay cdf",
    "scaling": "scaling",
}


def begin_marker(name: str) -> str:
    return f"<!-- sweep:{name}:begin -->"


def end_marker(name: str) -> str:
    return f"<!-- sweep:{name}:end -->"


def _rel(path: Path, readme: Path) -> str:
    return Path(os.path.relpath(path.resolve(), readme.resolve().parent)).as_posix()


def _command(results: Path, readme: Path) -> str:
    return f"uavmulti sweep-readme {_rel(results, readme)} {readme.name}"


def _generated_line(results: Path, readme: Path) -> str:
    return (
        f"<!-- generated from {_rel(results, readme)}/ by `{_command(results, readme)}`; "
        "do not edit by hand -->"
    )


def pending_block(results: Path, readme: Path, name: str) -> str:
    """The block while ``results`` does not exist: where the tables will come from."""
    return "\n".join(
        [
            _generated_line(results, readme),
            f"No results of the `{name}` sweep are committed yet: run it, then "
            f"`{_command(results, readme)} --from OUT` copies its tables and figures into "
            f"`{_rel(results, readme)}/` and writes them here.",
        ]
    )


def _read(path: Path) -> str:
    try:
        return path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ValueError(f"{path}: no such file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ValueError(f"{path}: cannot read ({exc.__class__.__name__})") from None


def _section(text: str, heading: str, path: Path) -> list[str]:
    """The lines under the ``## heading`` of a markdown text, up to the next ``## ``."""
    lines = text.splitlines()
    try:
        start = lines.index(heading) + 1
    except ValueError:
        raise ValueError(f"{path}: no section {heading!r}") from None
    end = next((i for i in range(start, len(lines)) if lines[i].startswith("## ")), len(lines))
    return lines[start:end]


def _table(lines: list[str], path: Path, where: str) -> list[str]:
    """The first markdown table (consecutive lines starting with ``|``) in ``lines``."""
    start = next((i for i, line in enumerate(lines) if line.startswith("|")), None)
    if start is None:
        raise ValueError(f"{path}: {where}: no table")
    end = next((i for i in range(start, len(lines)) if not lines[i].startswith("|")), len(lines))
    return lines[start:end]


def _status(text: str, path: Path) -> str:
    """The first paragraph line after the title (``N of M cells finished ...``)."""
    lines = text.splitlines()
    if not lines or not lines[0].startswith("# "):
        raise ValueError(f"{path}: expected a '# ' title on the first line")
    line = next((x for x in lines[1:] if x.strip()), "")
    if not line or line.startswith(("#", "|")):
        raise ValueError(f"{path}: no status line under the title")
    return line


def _figures(folder: Path) -> list[Path]:
    """The figures in ``folder`` (none when it is no folder), by name: its ``*.png`` files but
    hidden ones, which are no figures (the ``.<name>.png.<8 hex>.tmp.png`` temporary of a
    figure writer that was killed, :func:`uavmulti.io.save_figure`)."""
    if not folder.is_dir():
        return []
    return sorted(p for p in folder.glob("*.png") if not p.name.startswith("."))


def _figure_links(results: Path, readme: Path) -> list[str]:
    folder = results / FIGURES
    groups: dict[str, list[tuple[int, str]]] = {}
    rank = {kind: i for i, kind in enumerate(_KINDS)}
    for png in _figures(folder):
        stem, sep, kind = png.stem.rpartition("__")
        if not sep:
            stem, kind = png.stem, png.stem
        group, sep, k = stem.rpartition("__k")
        title = f"{group} ({k} UAV{'s' if k != '1' else ''})" if sep and k.isdigit() else stem
        link = f"[{_KINDS.get(kind, kind)}]({_rel(png, readme)})"
        groups.setdefault(title, []).append((rank.get(kind, len(rank)), link))
    if not groups:
        return []
    lines = ["Figures:", ""]
    for title, links in groups.items():
        lines.append(f"- {title}: " + ", ".join(link for _, link in sorted(links)))
    return [*lines, ""]


def readme_block(results: Path, readme: Path, name: str) -> str:
    """The block generated from the results folder ``results`` for ``readme`` (module
    docstring); ``pending_block`` where ``results`` does not exist."""
    if not results.exists():
        return pending_block(results, readme, name)
    if not results.is_dir():
        raise ValueError(f"{results}: not a results folder")
    rel = _rel(results, readme)
    out = [_generated_line(results, readme)]
    repro = results / "reproduction.md"
    if repro.is_file():
        text = _read(repro)
        users = _section(text, "## Distinct users per scenario", repro)
        note = next((x for x in users if x.strip() and not x.startswith("|")), "")
        out += [
            _status(text, repro),
            "",
            f"Distinct users per scenario and policy. {note}",
            "",
            *_table(users, repro, "distinct users"),
            "",
            f"The paper's claims beside ours, about the paper's DQN (`dqn-paper`) and the "
            f"baselines ([every claim, also with our default DQN]({rel}/reproduction.md)):",
            "",
            *_table(_section(text, "## Claims", repro), repro, "claims"),
            "",
        ]
    else:
        summary = results / "summary.md"
        text = _read(summary)
        out += [_status(text, summary), "", *_table(text.splitlines(), summary, "summary"), ""]
    out += _figure_links(results, readme)
    files = [f"[{f}]({rel}/{f})" for f in RESULT_FILES if (results / f).is_file()]
    out.append("Files: " + ", ".join(files) + ".")
    return "\n".join(out)


def _markers(text: str, name: str, path: Path) -> tuple[int, int]:
    """Line indices of the begin and end markers in ``text`` (a one-line error otherwise)."""
    lines = text.splitlines()
    begin = [i for i, x in enumerate(lines) if x.strip() == begin_marker(name)]
    end = [i for i, x in enumerate(lines) if x.strip() == end_marker(name)]
    if len(begin) != 1 or len(end) != 1:
        raise ValueError(
            f"{path}: expected one line {begin_marker(name)} and one line {end_marker(name)} "
            f"(found {len(begin)} and {len(end)})"
        )
    if end[0] < begin[0]:
        raise ValueError(f"{path}: {end_marker(name)} comes before {begin_marker(name)}")
    return begin[0], end[0]


def current_block(text: str, name: str, path: Path = Path("README.md")) -> str:
    """The text between the markers of ``name`` in ``text``."""
    b, e = _markers(text, name, path)
    return "\n".join(text.splitlines()[b + 1 : e])


def replace_block(text: str, name: str, block: str, path: Path = Path("README.md")) -> str:
    """``text`` with the lines between the markers of ``name`` replaced by ``block``."""
    b, e = _markers(text, name, path)
    lines = text.splitlines()
    new = [*lines[: b + 1], *block.splitlines(), *lines[e:]]
    return "\n".join(new) + ("\n" if text.endswith("\n") else "")


def update_readme(results: Path, readme: Path, name: str, check: bool = False) -> bool:
    """Regenerate the block ``name`` of ``readme`` from ``results``; whether it changed (with
    ``check``: whether it would, writing nothing)."""
    text = _read(readme)
    new = replace_block(text, name, readme_block(results, readme, name), readme)
    if new == text:
        return False
    if not check:
        atomic_write_text(readme, new)
    return True


#: The most bytes one file of a results folder may have (a figure is some 100 KB).
MAX_RESULT_FILE_BYTES = 32 << 20
_PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def _read_source(path: Path, kind: str) -> bytes:
    """The bytes of one source file, checked: a regular file, not a symbolic link, within
    :data:`MAX_RESULT_FILE_BYTES`, of its ``kind`` (``png``: a PNG; ``text``: UTF-8)."""
    try:
        with open_regular(path, "result file", follow_symlinks=False) as fh:
            data = fh.read(MAX_RESULT_FILE_BYTES + 1)
    except (FileNotFoundError, ValueError) as exc:
        raise ValueError(f"--from: {exc}") from None
    if len(data) > MAX_RESULT_FILE_BYTES:
        raise ValueError(f"--from: {path}: larger than {MAX_RESULT_FILE_BYTES} bytes")
    if kind == "png" and not data.startswith(_PNG_SIGNATURE):
        raise ValueError(f"--from: {path}: not a PNG image")
    if kind == "text":
        try:
            data.decode("utf-8")
        except UnicodeDecodeError:
            raise ValueError(f"--from: {path}: not UTF-8 text") from None
    return data


def _sources(run: Path) -> tuple[dict[str, bytes], dict[str, bytes]]:
    """Every file :func:`collect` copies from ``run``, read and checked before anything is
    written: (name -> bytes of :data:`RESULT_FILES`, name -> bytes of the figures)."""
    if not run.is_dir():
        raise ValueError(f"--from {run}: not a sweep folder")
    if not (run / "table.csv").is_file() and not (run / "table.csv").is_symlink():
        raise ValueError(f"--from {run}: not a sweep folder (no table.csv)")
    files = {
        name: _read_source(run / name, "text")
        for name in RESULT_FILES
        if name == "table.csv" or (run / name).exists() or (run / name).is_symlink()
    }
    figs = run / FIGURES
    if figs.is_symlink():
        raise ValueError(f"--from: {figs}: a symbolic link (refused: figures must be a folder)")
    pngs = _figures(figs)
    return files, {png.name: _read_source(png, "png") for png in pngs}


def collect(run: Path, results: Path) -> list[Path]:
    """Copy the small result files of the sweep folder ``run`` into ``results``; the files
    written. Every source file is read and checked first (present, a regular file and no
    symbolic link, a PNG for a figure, UTF-8 for the text files; a one-line ``ValueError``
    otherwise, before anything in ``results`` changes); then each is written atomically, and
    only then are the files no longer in ``run`` removed."""
    files, figures = _sources(run)
    written = []
    for name, data in files.items():
        atomic_write_bytes(results / name, data)
        written.append(results / name)
    for name, data in figures.items():
        atomic_write_bytes(results / FIGURES / name, data)
        written.append(results / FIGURES / name)
    for name in RESULT_FILES:
        if name not in files and ((results / name).is_file() or (results / name).is_symlink()):
            (results / name).unlink()
    if (results / FIGURES).is_dir() and not (results / FIGURES).is_symlink():
        for old in (results / FIGURES).glob("*.png"):
            if old.name not in figures:
                old.unlink()
        if not any((results / FIGURES).iterdir()):
            shutil.rmtree(results / FIGURES)
    return written
