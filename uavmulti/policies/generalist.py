"""``generalist`` and ``city-generalist``: the pretrained informed DQNs that ship with the package.

``make_policy("generalist")`` (CLI ``--policy generalist``) is the ``dqn`` policy on the bundled
model ``uavmulti/models/generalist.zip``: the network of ``uavmulti train families/mixed --preset
generalist --seed 0`` (the paper's 1 km area and 10 × 10 lattice, 1–8 clusters, 50–150 users,
1–4 UAVs, 20–67 slots). ``make_policy("city-generalist")`` is the ``dqn`` policy on
``uavmulti/models/city-generalist.zip``, trained once on ``families/city`` (2–6 km of 100 m
cells, 300–3,000 users, 4–32 UAVs, 40–150 slots). Both are in the same safe format as every
model (tensors and JSON, read by :func:`uavmulti.rl.loader.load_model`; nothing is unpickled),
take no ``--model``, are accepted on every scenario inside the family they were trained on and
refused in one line outside it, exactly like the same file passed to ``--policy dqn --model``;
their other options are the ``dqn`` policy's (``team_decode``: left out, ``distinct`` for
``city-generalist``, whose team reads its Q-values together by default, and the model's own,
``argmax``, for ``generalist``; ``no_back``: true for ``city-generalist``, false for
``generalist``). Their model cards (how each was trained, its measured
tables, where it is refused) are in ``docs/pretrained.md``.
"""

from __future__ import annotations

from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

from .base import register_policy
from .dqn import DQNPolicy

__all__ = [
    "BUNDLED_MODEL",
    "BUNDLED_MODELS",
    "BundledModel",
    "BundledPolicy",
    "CityGeneralistPolicy",
    "GeneralistPolicy",
    "bundled_model_path",
]


@dataclass(frozen=True)
class BundledModel:
    """A model file shipped in ``uavmulti/models/`` and the policy name that runs it."""

    policy: str
    """The policy's name (``--policy``)."""
    file: str
    """The file's name in ``uavmulti/models/``; its card is ``<stem>.card.json`` beside it."""
    team_decode: str | None = None
    """The policy's decoding when none is asked for (None: the model's own, as for ``dqn``)."""
    no_back: bool = False
    """Whether the policy's UAVs never undo their last move when not told (``no_back``)."""

    @property
    def relative(self) -> str:
        """The file relative to the package's parent (what results files record)."""
        return f"uavmulti/models/{self.file}"

    @property
    def card(self) -> str:
        """The card's file name in ``uavmulti/models/``."""
        return self.file.removesuffix(".zip") + ".card.json"

    def path(self) -> Path:
        """Where the file is on this installation (a one-line ValueError if it is missing)."""
        path = Path(str(resources.files("uavmulti") / "models" / self.file))
        if not path.is_file():
            raise ValueError(
                f"policy {self.policy!r}: the bundled model {self.relative} is missing from "
                "this installation (reinstall uavmulti)"
            )
        return path


#: The bundled models by policy name.
BUNDLED_MODELS: dict[str, BundledModel] = {
    "generalist": BundledModel("generalist", "generalist.zip"),
    # measured best decoded on every held-out city draw (docs/pretrained.md)
    # and without flying back: one UAV alone on a 1 km world otherwise can go back and forth
    "city-generalist": BundledModel(
        "city-generalist", "city-generalist.zip", "distinct", no_back=True
    ),
}

#: The 1 km generalist's file, relative to the package (what results files record).
BUNDLED_MODEL = BUNDLED_MODELS["generalist"].relative


def bundled_model_path(policy: str = "generalist") -> Path:
    """Where the bundled model of ``policy`` is on this installation."""
    return BUNDLED_MODELS[policy].path()


class BundledPolicy(DQNPolicy):
    """The ``dqn`` policy on a bundled model (module docstring); subclasses name it."""

    def __init__(self, deterministic: bool = True, **kwargs: Any) -> None:
        if kwargs.get("model") is not None:
            raise ValueError(
                f"policy {self.name!r} is the bundled model; for another file use --policy dqn "
                "--model"
            )
        kwargs.pop("model", None)
        bundled = BUNDLED_MODELS[self.name]
        if kwargs.get("team_decode") is None and bundled.team_decode is not None:
            kwargs["team_decode"] = bundled.team_decode
        if kwargs.get("no_back") is None:
            kwargs["no_back"] = bundled.no_back
        model = bundled.path()
        super().__init__(model=model, deterministic=deterministic, **kwargs)

    def describe(self) -> dict[str, Any]:
        # the package-relative name, so that a results file does not depend on where the package
        # is installed
        return {
            **super().describe(),
            "name": self.name,
            "model": BUNDLED_MODELS[self.name].relative,
        }


class GeneralistPolicy(BundledPolicy):
    """``generalist``: the 1 km generalist (``families/mixed``)."""

    name = "generalist"


class CityGeneralistPolicy(BundledPolicy):
    """``city-generalist``: the city generalist (``families/city``)."""

    name = "city-generalist"


@register_policy("generalist")
def make_generalist(deterministic: bool = True, **kwargs: Any) -> GeneralistPolicy:
    """Factory registered as ``generalist``."""
    return GeneralistPolicy(deterministic=deterministic, **kwargs)


@register_policy("city-generalist")
def make_city_generalist(deterministic: bool = True, **kwargs: Any) -> CityGeneralistPolicy:
    """Factory registered as ``city-generalist``."""
    return CityGeneralistPolicy(deterministic=deterministic, **kwargs)
