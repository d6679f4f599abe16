"""Policies behind one small interface (:class:`Policy`), made by name with :func:`make_policy`.

``random``, ``greedy`` and ``greedy-seq`` live here; ``dqn`` (:mod:`uavmulti.policies.dqn`) and
``oracle`` (:mod:`uavmulti.policies.oracle`) register themselves the same way.
"""

from __future__ import annotations

from .base import (
    POLICIES,
    Policy,
    make_policy,
    policy_names,
    register_policy,
    with_policy_overrides,
)
from .coordinated import CoordinatedPolicy
from .greedy import GreedyPolicy, GreedySeqPolicy
from .lookahead import LookaheadPolicy
from .random import RandomPolicy

__all__ = [
    "POLICIES",
    "CoordinatedPolicy",
    "GreedyPolicy",
    "GreedySeqPolicy",
    "LookaheadPolicy",
    "Policy",
    "RandomPolicy",
    "make_policy",
    "policy_names",
    "register_policy",
    "with_policy_overrides",
]
