"""What the package writes for people: progress reports, and counted nouns.

Progress of long loops is a bar on a terminal and plain lines in a pipe or a log.

:func:`progress_bar` is the one place that decides how progress is shown. When the stream
(stderr by default) is a terminal, it is a tqdm bar redrawn in place. Anywhere else (a pipe, a
file, a CI log) a bar's ``\\r`` redraws would leave thousands of fragments, so progress is
written as whole lines instead, each ending in a newline: one when each tenth of the total is
reached (and at the end), and one at most every ``interval`` seconds in between when a tenth
takes longer, e.g. ``greedy on paper/small_var_k4: 120/200 episodes (60 %, 14 s)``.

Both kinds have the same small interface (:class:`Progress`): ``update``, ``set_postfix``,
``n`` and ``close``; they are context managers, and closing one ends its output cleanly, so a
message printed after it starts on a line of its own.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable, Mapping
from typing import Any, Protocol, TextIO

__all__ = ["LINE_INTERVAL_S", "LineProgress", "Progress", "plural", "progress_bar"]

#: Longest wait, in seconds, between two progress lines while a tenth of the work is running.
LINE_INTERVAL_S = 60.0


def plural(count: int, word: str, words: str | None = None) -> str:
    """``"1 cluster"``, ``"2 clusters"``: ``count`` and the word, plural unless it is 1."""
    return f"{count} {word if count == 1 else (words or word + 's')}"


class Progress(Protocol):
    """What a progress report offers (a tqdm bar and :class:`LineProgress` alike)."""

    n: int

    def update(self, n: int = 1) -> Any: ...

    def set_postfix(
        self, ordered_dict: Mapping[str, Any] | None = None, refresh: bool = True
    ) -> Any: ...

    def close(self) -> None: ...


class LineProgress:
    """Progress as whole lines on ``stream`` (see the module docstring)."""

    def __init__(
        self,
        total: int | None,
        desc: str,
        unit: str,
        initial: int = 0,
        stream: TextIO | None = None,
        interval: float = LINE_INTERVAL_S,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.total = total
        self.desc = desc
        self.unit = unit
        self.n = int(initial)
        self.stream = stream if stream is not None else sys.stderr
        self.interval = interval
        self._clock = clock
        self._t0 = self._last = clock()
        self._tenth = self._tenths(self.n)
        self._said = self.n  # progress already reported (the start is not a line)
        self._postfix = ""
        self._closed = False

    def _tenths(self, n: int) -> int:
        return 10 * n // self.total if self.total else 0

    def line(self) -> str:
        """The line describing the progress now."""
        done = f"{self.n}/{self.total}" if self.total else str(self.n)
        units = self.unit if (self.total or self.n) == 1 else self.unit + "s"
        secs = self._clock() - self._t0
        share = f"{100 * self.n // self.total} %, " if self.total else ""
        return f"{self.desc}: {done} {units} ({share}{secs:.0f} s){self._postfix}"

    def _say(self) -> None:
        print(self.line(), file=self.stream, flush=True)
        self._said, self._last = self.n, self._clock()

    def update(self, n: int = 1) -> None:
        self.n += int(n)
        tenth = self._tenths(self.n)
        if tenth > self._tenth or (self._clock() - self._last >= self.interval):
            self._tenth = max(tenth, self._tenth)
            self._say()

    def set_postfix(
        self, ordered_dict: Mapping[str, Any] | None = None, refresh: bool = True
    ) -> None:
        items = dict(ordered_dict or {})
        self._postfix = "".join(f", {k} {v}" for k, v in items.items())

    def close(self) -> None:
        if not self._closed and self.n != self._said:
            self._say()
        self._closed = True

    def __enter__(self) -> LineProgress:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _is_terminal(stream: TextIO) -> bool:
    try:
        return bool(stream.isatty())
    except (OSError, ValueError):  # a closed or detached stream
        return False


def progress_bar(
    total: int | None,
    desc: str,
    unit: str,
    initial: int = 0,
    leave: bool = True,
    stream: TextIO | None = None,
) -> Progress:
    """A progress report over ``total`` ``unit``\\ s (a word such as ``"episode"``): a tqdm bar
    when ``stream`` (default stderr) is a terminal, else a :class:`LineProgress`. ``leave``:
    whether the bar stays on screen when closed (a terminal only; lines always stay)."""
    out = stream if stream is not None else sys.stderr
    if not _is_terminal(out):
        return LineProgress(total, desc, unit, initial=initial, stream=out)
    from tqdm.auto import tqdm

    return tqdm(
        total=total,
        initial=initial,
        desc=desc,
        unit=unit,
        leave=leave,
        file=out,
        dynamic_ncols=True,
    )
