"""The greedy action of a Q-network: :func:`greedy_actions`, the one place it is computed.

Training's probes, ε-greedy training steps, the DAgger rounds' learner and the ``dqn`` policy
all act through it: one forward pass over a batch of observations (one row per UAV), no
gradients, the argmax over the actions (ties: the lowest action index, torch's argmax); with
action masks (1 = legal), the argmax over the legal actions.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch

__all__ = ["greedy_actions"]


def greedy_actions(
    q_net: Any, observations: np.ndarray, device: Any, masks: np.ndarray | None = None
) -> np.ndarray:
    """The argmax-Q action of each row of ``observations`` (float32 on ``device``) as int64;
    with ``masks`` (rows of 0/1, one per observation), the argmax over each row's 1s."""
    with torch.no_grad():
        q = q_net(torch.as_tensor(observations, dtype=torch.float32, device=device))
        if masks is not None:
            legal = torch.as_tensor(np.asarray(masks) != 0, device=q.device)
            q = q.masked_fill(~legal, float("-inf"))
    return q.argmax(dim=1).cpu().numpy()
