"""The distributions a scenario family draws from: integers, reals and start kinds.

Each is a frozen pydantic model with a short YAML form, a seeded :meth:`sample`, a support test
(:meth:`why_not`: ``None`` when a value could be drawn, else why not) and a one-phrase
:meth:`describe` for ``uavmulti validate``. The YAML forms (``docs/scenarios.md``):

- :class:`IntDist`: ``5`` (always 5), ``[50, 150]`` (uniform over the integers 50..150, both
  ends included), ``{uniform: [50, 150]}`` (the same), ``{choice: [4, 8]}`` (one of them, equally
  likely).
- :class:`RealDist`: ``2.5`` (always), ``[0, 2]`` or ``{uniform: [0, 2]}`` (uniform),
  ``{log_uniform: [3, 120]}`` (log-uniform, both ends > 0), ``{choice: [10, 100]}``; any of the
  mapping forms may add ``exact: [0, 10]`` and ``p_exact: 0.1``: with probability ``p_exact`` the
  value is one of ``exact`` (equally likely) instead.
- :class:`StartDist`: ``center``, ``corners`` or ``random``, or probabilities
  ``{center: 0.5, corners: 0.2, random: 0.3}`` (summing to 1).

Every number is finite; a range's low end is at most its high end.
"""

from __future__ import annotations

import math
from typing import Annotated, Any

import numpy as np
from annotated_types import Ge, Le
from pydantic import Field, model_validator

from ..console import plural
from .schema import Count, Num, _Model

__all__ = ["IntDist", "Prob", "RealDist", "StartDist", "START_KINDS"]

#: A probability.
Prob = Annotated[Num, Ge(0), Le(1)]
#: Relative tolerance of the support tests (a σ given as a variance has rounding in it).
REL_TOL = 1e-9
#: Tolerance for "probabilities sum to 1".
_SUM_TOL = 1e-6
START_KINDS = ("center", "corners", "random")


def _g(x: float) -> str:
    return f"{x:g}"


def _shorthand(value: Any) -> Any:
    """``5`` -> ``{uniform: [5, 5]}``; ``[a, b]`` -> ``{uniform: [a, b]}``; a mapping as is."""
    if isinstance(value, (bool, str, bytes)) or value is None:
        shown = f"a boolean ({str(value).lower()})" if isinstance(value, bool) else repr(value)
        raise ValueError(
            f"expected a number, [low, high] or a mapping such as {{uniform: [low, high]}}, "
            f"got {shown}"
        )
    if isinstance(value, (int, float)):
        return {"uniform": [value, value]}
    if isinstance(value, (list, tuple)):
        return {"uniform": list(value)}
    return value


def _check_range(lo: float, hi: float, what: str = "uniform") -> None:
    if not lo <= hi:
        raise ValueError(f"{what}: expected [low, high] with low ≤ high, got [{_g(lo)}, {_g(hi)}]")


class IntDist(_Model):
    """A positive integer: uniform over ``uniform = [low, high]`` (inclusive) or one of ``choice``."""

    uniform: tuple[Count, Count] | None = None
    choice: list[Count] | None = Field(default=None, min_length=1)

    @model_validator(mode="before")
    @classmethod
    def _short(cls, value: Any) -> Any:
        return _shorthand(value)

    @model_validator(mode="after")
    def _one_form(self) -> IntDist:
        if (self.uniform is None) == (self.choice is None):
            raise ValueError("give exactly one of `uniform: [low, high]` or `choice: [...]`")
        if self.uniform is not None:
            _check_range(*self.uniform)
        return self

    @property
    def low(self) -> int:
        return self.uniform[0] if self.uniform is not None else min(self.choice or [0])

    @property
    def high(self) -> int:
        return self.uniform[1] if self.uniform is not None else max(self.choice or [0])

    @property
    def fixed(self) -> bool:
        return self.low == self.high

    def sample(self, rng: np.random.Generator) -> int:
        if self.uniform is not None:
            lo, hi = self.uniform
            return int(rng.integers(lo, hi, endpoint=True))
        assert self.choice is not None
        return int(self.choice[int(rng.integers(0, len(self.choice)))])

    def why_not(self, value: int) -> str | None:
        if self.uniform is not None:
            lo, hi = self.uniform
            return None if lo <= value <= hi else f"{value} is outside {self.describe()}"
        assert self.choice is not None
        return None if value in self.choice else f"{value} is not one of {self.describe()}"

    def describe(self) -> str:
        if self.uniform is not None:
            lo, hi = self.uniform
            return f"{lo}" if lo == hi else f"{lo}–{hi}"
        return "{" + ", ".join(map(str, self.choice or [])) + "}"

    def counted(self, word: str) -> str:
        """The count with its noun: ``1–4 UAVs``, ``{1, 3} UAVs``; ``1 UAV`` when fixed at 1."""
        return plural(self.low, word) if self.fixed else f"{self.describe()} {word}s"


class RealDist(_Model):
    """A real number: one of ``uniform``, ``log_uniform`` or ``choice``, and with probability
    ``p_exact`` one of the ``exact`` values instead (module docstring)."""

    uniform: tuple[Num, Num] | None = None
    log_uniform: tuple[Annotated[Num, Field(gt=0)], Annotated[Num, Field(gt=0)]] | None = None
    choice: list[Num] | None = Field(default=None, min_length=1)
    exact: list[Num] = []
    p_exact: Prob = 0.0

    @model_validator(mode="before")
    @classmethod
    def _short(cls, value: Any) -> Any:
        return _shorthand(value)

    @model_validator(mode="after")
    def _one_form(self) -> RealDist:
        forms = [f for f in ("uniform", "log_uniform", "choice") if getattr(self, f) is not None]
        if len(forms) != 1:
            raise ValueError(
                "give exactly one of `uniform: [low, high]`, `log_uniform: [low, high]` or "
                f"`choice: [...]` (got {', '.join(forms) or 'none'})"
            )
        if self.uniform is not None:
            _check_range(*self.uniform)
        if self.log_uniform is not None:
            _check_range(*self.log_uniform, what="log_uniform")
        if bool(self.exact) != (self.p_exact > 0):
            raise ValueError("`exact: [...]` and `p_exact` (> 0) go together")
        return self

    def _values(self) -> list[float]:
        """The ends of the main range (or the choices) and the exact values."""
        main = self.uniform or self.log_uniform or tuple(self.choice or ())
        return [*main, *(self.exact if self.p_exact > 0 else [])]

    @property
    def low(self) -> float:
        return min(self._values())

    @property
    def high(self) -> float:
        return max(self._values())

    def sample(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """``n`` draws (float64): the main form, then (with ``exact``) which draws are exact."""
        if self.uniform is not None:
            lo, hi = self.uniform
            out = np.clip(lo + (hi - lo) * rng.random(n), lo, hi) if lo < hi else np.full(n, lo)
        elif self.log_uniform is not None:
            lo, hi = self.log_uniform
            u = rng.random(n)
            out = (
                np.clip(np.exp(math.log(lo) + (math.log(hi) - math.log(lo)) * u), lo, hi)
                if lo < hi
                else np.full(n, lo)
            )
        else:
            choice = np.asarray(self.choice, dtype=np.float64)
            out = choice[rng.integers(0, len(choice), size=n)]
        if self.p_exact > 0:
            exact = np.asarray(self.exact, dtype=np.float64)
            use = rng.random(n) < self.p_exact
            picks = exact[rng.integers(0, len(exact), size=n)]
            out = np.where(use, picks, out)
        return out

    def why_not(self, value: float) -> str | None:
        def near(a: float, b: float) -> bool:
            return math.isclose(a, b, rel_tol=REL_TOL, abs_tol=1e-12)

        if self.p_exact > 0 and any(near(value, e) for e in self.exact):
            return None
        rng = self.uniform or self.log_uniform
        if rng is not None:
            lo, hi = rng
            if lo <= value <= hi or near(value, lo) or near(value, hi):
                return None
        elif any(near(value, c) for c in self.choice or []):
            return None
        return f"{_g(value)} is outside {self.describe()}"

    def describe(self, unit: str = "") -> str:
        u = f" {unit}" if unit else ""
        if self.uniform is not None:
            lo, hi = self.uniform
            text = f"{_g(lo)}{u}" if lo == hi else f"{_g(lo)}–{_g(hi)}{u}"
        elif self.log_uniform is not None:
            lo, hi = self.log_uniform
            text = f"log-uniform {_g(lo)}–{_g(hi)}{u}"
        else:
            text = "{" + ", ".join(_g(c) for c in self.choice or []) + "}" + u
        if self.p_exact > 0:
            ex = ", ".join(_g(e) for e in self.exact)
            text += f" (or exactly {ex}{u} with p = {_g(self.p_exact)})"
        return text


class StartDist(_Model):
    """Where the UAVs start: probabilities of ``center`` (all at the centre), ``corners`` (UAV i
    at area corner (c + i) mod 4, c a uniform corner) and ``random`` (a uniform hover point per
    UAV, drawn with the users)."""

    center: Prob = 0.0
    corners: Prob = 0.0
    random: Prob = 0.0

    @model_validator(mode="before")
    @classmethod
    def _short(cls, value: Any) -> Any:
        if isinstance(value, str) and value in START_KINDS:
            return {value: 1.0}
        return value

    @model_validator(mode="after")
    def _sum(self) -> StartDist:
        total = math.fsum(self.probabilities)
        if not abs(total - 1.0) <= _SUM_TOL:
            raise ValueError(f"start probabilities must sum to 1, got {total:g}")
        return self

    @property
    def probabilities(self) -> tuple[float, float, float]:
        return (self.center, self.corners, self.random)

    def sample(self, rng: np.random.Generator) -> tuple[str, int]:
        """The start kind, and the first UAV's corner (0..3; drawn for every kind)."""
        cum = np.cumsum(self.probabilities)
        kind = START_KINDS[min(int(np.searchsorted(cum / cum[-1], rng.random(), "right")), 2)]
        return kind, int(rng.integers(0, 4))

    def describe(self) -> str:
        parts = [(k, p) for k, p in zip(START_KINDS, self.probabilities, strict=True) if p > 0]
        if len(parts) == 1:
            return f"start {parts[0][0]}"
        return "start " + " / ".join(f"{k} {100 * p:.3g} %" for k, p in parts)
