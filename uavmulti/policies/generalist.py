"""``generalist``: the pretrained informed DQN that ships with the package.

``make_policy("generalist")`` (CLI ``--policy generalist``) is the ``dqn`` policy on the bundled
model ``uavmulti/models/generalist.zip``: the network of ``uavmulti train families/mixed --preset
generalist --seed 0``, in the same safe format as every model (tensors and JSON, read by
:func:`uavmulti.rl.loader.load_model`; nothing is unpickled). It takes no ``--model``; it is
accepted on every scenario inside the family it was trained on (``families/mixed``: the paper's
1 km area and 10 × 10 lattice, 1–8 clusters, 50–150 users, 1–4 UAVs, 20–67 slots) and refused
in one line outside it, exactly like the same file passed to ``--policy dqn --model``. Its
model card (how it was trained, its measured table, where it is refused) is
``docs/pretrained.md``.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path
from typing import Any

from .base import register_policy
from .dqn import DQNPolicy

__all__ = ["BUNDLED_MODEL", "GeneralistPolicy", "bundled_model_path"]

#: The bundled model, relative to the package (what results files record).
BUNDLED_MODEL = "uavmulti/models/generalist.zip"


def bundled_model_path() -> Path:
    """Where the bundled generalist model is on this installation."""
    path = Path(str(resources.files("uavmulti") / "models" / "generalist.zip"))
    if not path.is_file():
        raise ValueError(
            f"policy 'generalist': the bundled model {BUNDLED_MODEL} is missing from this "
            "installation (reinstall uavmulti)"
        )
    return path


class GeneralistPolicy(DQNPolicy):
    """The ``dqn`` policy on the bundled generalist model (module docstring)."""

    name = "generalist"

    def __init__(self, deterministic: bool = True, **kwargs: Any) -> None:
        if kwargs.get("model") is not None:
            raise ValueError(
                "policy 'generalist' is the bundled model; for another file use --policy dqn --model"
            )
        kwargs.pop("model", None)
        super().__init__(model=bundled_model_path(), deterministic=deterministic, **kwargs)

    def describe(self) -> dict[str, Any]:
        # the package-relative name, so that a results file does not depend on where the package
        # is installed
        return {**super().describe(), "name": self.name, "model": BUNDLED_MODEL}


@register_policy("generalist")
def make_generalist(deterministic: bool = True, **kwargs: Any) -> GeneralistPolicy:
    """Factory registered as ``generalist``."""
    return GeneralistPolicy(deterministic=deterministic, **kwargs)
