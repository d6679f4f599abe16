"""evaluate()'s progress report: lines in a pipe, a bar on a terminal, and either one is
finished before an error is printed (the error starts a line of its own)."""

from __future__ import annotations

import io
import sys

import pytest

from uavmulti.analysis.evaluation import evaluate
from uavmulti.policies import Policy, make_policy


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


class _FailsInEpisode(Policy):
    """Greedy, until episode ``k`` (0-based) starts."""

    name = "greedy"

    def __init__(self, k: int) -> None:
        self.inner, self.k, self.episodes = make_policy("greedy"), k, 0

    def reset(self, env, seed):
        if self.episodes == self.k:
            raise ValueError("boom")
        self.episodes += 1
        self.inner.reset(env, seed)

    def act(self, env, obs):
        return self.inner.act(env, obs)

    def episode_info(self):
        return {}

    def describe(self):
        return {"name": self.name}


@pytest.mark.parametrize("stream", [io.StringIO, _Terminal])
def test_an_error_after_some_progress_starts_on_a_line_of_its_own(monkeypatch, stream):
    err = stream()
    monkeypatch.setattr(sys, "stderr", err)
    with pytest.raises(ValueError, match="boom"):
        evaluate("paper/small_var_k4", _FailsInEpisode(3), episodes=20, progress=True)
    text = err.getvalue()
    assert text, "no progress was reported"
    assert text[-1] in "\r\n", repr(text[-40:])  # the report is closed: the cursor starts a line
    if stream is io.StringIO:
        assert "\r" not in text
        assert text.splitlines()[-1].startswith("greedy on paper/small_var_k4: 3/20 episodes")


def test_progress_off_says_nothing(capsys):
    evaluate("paper/small_var_k4", "greedy", episodes=3, progress=False)
    assert capsys.readouterr().err == ""
