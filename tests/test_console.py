"""Progress reports and counted nouns: a bar on a terminal, whole lines anywhere else."""

from __future__ import annotations

import io

import pytest

from uavmulti.console import LineProgress, plural, progress_bar


class _Clock:
    def __init__(self) -> None:
        self.t = 0.0

    def __call__(self) -> float:
        return self.t


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_a_pipe_gets_one_whole_line_per_tenth_and_no_carriage_returns():
    out = io.StringIO()
    bar = progress_bar(200, "evaluate greedy", "episode", stream=out)
    assert isinstance(bar, LineProgress)
    for _ in range(200):
        bar.update(1)
    bar.close()
    text = out.getvalue()
    assert "\r" not in text and text.endswith("\n")
    lines = text.splitlines()
    assert len(lines) == 10  # 20, 40, ..., 200: the end is the tenth tenth, not said twice
    assert lines[5].startswith("evaluate greedy: 120/200 episodes (60 %, ")
    assert lines[-1].startswith("evaluate greedy: 200/200 episodes (100 %, ")


def test_a_slow_tenth_still_says_something_every_interval():
    out, clock = io.StringIO(), _Clock()
    bar = LineProgress(1000, "dqn-mlp", "transition", stream=out, interval=60, clock=clock)
    bar.update(5)
    assert out.getvalue() == ""  # neither a tenth nor a minute yet
    clock.t = 61.0
    bar.set_postfix({"users": "71.2", "eps": "0.05"}, refresh=False)
    bar.update(5)
    assert out.getvalue() == "dqn-mlp: 10/1000 transitions (1 %, 61 s), users 71.2, eps 0.05\n"
    bar.update(1)  # just said: no new line
    assert out.getvalue().count("\n") == 1


def test_close_says_where_it_stopped_once_and_a_resumed_count_starts_from_initial():
    out = io.StringIO()
    with LineProgress(1000, "dqn-mlp", "episode", initial=300, stream=out) as bar:
        bar.update(2)  # 302: still in the fourth tenth
        assert out.getvalue() == ""
    assert out.getvalue().startswith("dqn-mlp: 302/1000 episodes (30 %, ")
    bar.close()
    assert out.getvalue().count("\n") == 1
    quiet = io.StringIO()
    LineProgress(10, "x", "episode", stream=quiet).close()  # nothing happened: nothing said
    assert quiet.getvalue() == ""


def test_a_terminal_gets_the_bar():
    tqdm = pytest.importorskip("tqdm")
    term = _Terminal()
    bar = progress_bar(4, "greedy on paper/small_var_k4", "episode", stream=term)
    assert isinstance(bar, tqdm.tqdm)
    bar.update(4)
    bar.close()
    assert "\r" in term.getvalue()


def test_plural():
    assert plural(1, "cluster") == "1 cluster"
    assert plural(0, "cluster") == "0 clusters"
    assert plural(4, "UAV") == "4 UAVs"
    assert plural(2, "episode", "episodes") == "2 episodes"
