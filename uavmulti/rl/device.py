"""The torch device of training and DQN evaluation: ``auto``, ``cpu`` or ``cuda``; and
:func:`torch_threads`, torch's thread count for the length of a block.

``auto`` is CUDA when ``torch.cuda.is_available()``, else the CPU; ``cuda`` without a GPU is a
one-line error. A model records the device it was trained on, but loads on any device: its
tensors are read onto the CPU and moved.

Results on the CPU are reproducible bit for bit on one machine and library build (another CPU
may round a network's sums differently in the last bits, and training amplifies that into
another model). On a GPU, training (and, rarely, an argmax
between nearly equal Q-values) can differ from the CPU in the last bits, and a resumed run
continues but is not bit for bit the uninterrupted one (the CUDA generators are not
checkpointed).
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator

__all__ = ["DEVICES", "check_device_name", "resolve_device", "torch_threads"]

#: The accepted device names.
DEVICES = ("auto", "cpu", "cuda")


def check_device_name(name: object, what: str = "device") -> str:
    """``name`` if it is one of :data:`DEVICES`; a one-line ValueError naming ``what`` otherwise."""
    if not isinstance(name, str) or name not in DEVICES:
        raise ValueError(f"{what}: expected one of {', '.join(DEVICES)}, got {name!r}")
    return name


def resolve_device(name: str, what: str = "device") -> str:
    """The torch device (``"cpu"`` or ``"cuda"``) that ``name`` stands for on this machine.

    ``cpu`` imports nothing; ``auto`` and ``cuda`` ask torch whether a CUDA GPU is there.
    """
    check_device_name(name, what)
    if name == "cpu":
        return "cpu"
    import torch

    if torch.cuda.is_available():
        return "cuda"
    if name == "cuda":
        raise ValueError(f"{what}: 'cuda' asked for, but torch finds no CUDA GPU (use auto or cpu)")
    return "cpu"


@contextlib.contextmanager
def torch_threads(threads: int) -> Iterator[None]:
    """torch on ``threads`` threads while the block runs; the count before put back after (a
    conv network's Q-values for a batch of several UAVs can differ in the last bits between
    thread counts, so runs compared bit for bit fix it)."""
    import torch

    before = torch.get_num_threads()
    torch.set_num_threads(threads)
    try:
        yield
    finally:
        torch.set_num_threads(before)
