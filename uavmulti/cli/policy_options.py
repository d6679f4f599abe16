"""Options of the policy that ``evaluate`` and ``render`` run, from flags and from ``--set``.

``--set KEY=VALUE`` serves the scenario and the policy: a key with a dot, ``POLICY.OPTION``
(``lookahead.horizon=3``), is a keyword option of the policy, handed to
:func:`uavmulti.policies.make_policy`; any other key (``slots``, ``users__count``) overrides a
scenario field. An option of another policy than ``--policy``, one the policy does not take,
or one that a flag gives too (``--model``) is a one-line :class:`~uavmulti.cli.errors.CLIError`.
"""

from __future__ import annotations

import argparse
import contextlib
import inspect
import re
from collections.abc import Iterator
from typing import Any

from .errors import CLIError

__all__ = [
    "DQN_THREADS",
    "NETWORK_POLICIES",
    "build_policy",
    "flag_options",
    "split_overrides",
    "torch_threads_for",
]

#: torch threads for running a ``dqn`` policy (training's default, ``TrainConfig.threads``).
DQN_THREADS = 1
#: The policies that run a network: ``dqn`` and ``learned`` on a file, ``generalist`` and
#: ``city-generalist`` on the bundled models.
NETWORK_POLICIES = ("city-generalist", "dqn", "generalist", "learned")
#: The policies that take ``--model``.
MODEL_POLICIES = ("dqn", "learned")


@contextlib.contextmanager
def torch_threads_for(policy: str, threads: int = DQN_THREADS) -> Iterator[None]:
    """For a ``dqn`` policy: torch on ``threads`` threads while the block runs (set before the
    policy is built), the caller's count put back after. Other policies: nothing, and torch is
    not imported. The library leaves the thread count alone; command lines fix it, since a conv
    network's Q-values for several UAVs can differ in the last bits between thread counts."""
    if policy not in NETWORK_POLICIES:
        yield
        return
    from ..rl.device import torch_threads

    with torch_threads(threads):
        yield


def split_overrides(
    overrides: dict[str, Any], policy: str
) -> tuple[dict[str, Any], dict[str, Any]]:
    """``(scenario overrides, policy options)`` of parsed ``--set`` items: a key
    ``POLICY.OPTION`` is an option of ``POLICY``, which must be the policy being run; any
    other key is a scenario override."""
    from ..policies import policy_names

    scenario: dict[str, Any] = {}
    options: dict[str, Any] = {}
    for key, value in overrides.items():
        if "." not in key:
            scenario[key] = value
            continue
        owner, _, option = key.partition(".")
        if not owner or not option.isidentifier():
            raise CLIError(
                f"--set {key}: expected POLICY.OPTION=VALUE (e.g. lookahead.horizon=3) or a "
                "scenario field (e.g. slots=20)"
            )
        if owner != policy:
            what = "an option of policy" if owner in policy_names() else "unknown policy"
            raise CLIError(f"--set {key}: {what} {owner!r}, but --policy is {policy!r}")
        options[option] = value
    return scenario, options


def _options_of(factory: Any) -> list[str] | None:
    """The keyword options a policy factory takes; None when it takes any (``**kwargs``)."""
    try:
        params = inspect.signature(factory).parameters.values()
    except (TypeError, ValueError):
        return None
    if any(p.kind is p.VAR_KEYWORD for p in params):
        return None
    return [p.name for p in params if p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)]


def build_policy(args: argparse.Namespace, options: dict[str, Any]) -> Any:
    """The policy of ``--policy`` with the options of its flags (``--model``, ...) and of
    ``--set POLICY.OPTION=VALUE`` (``options``); a one-line error for an option the policy
    does not take, or one given both ways."""
    from ..policies import POLICIES, make_policy

    kwargs = flag_options(args)
    for name in options:
        if name in kwargs:
            raise CLIError(f"--set {args.policy}.{name}: already given by a flag")
    try:
        return make_policy(args.policy, **kwargs, **options)
    except TypeError as exc:
        known = _options_of(POLICIES.get(args.policy))
        if known is not None:
            unknown = sorted(set(options) - set(known))
        else:  # a factory that passes **kwargs on: the keyword named in the error
            m = re.search(r"unexpected keyword argument '(\w+)'", str(exc))
            unknown = [m.group(1)] if m and m.group(1) in options else []
        if not unknown:
            raise
        has = ""
        if known is not None:
            has = f" (its options: {', '.join(known)})" if known else " (it takes no options)"
        raise CLIError(
            f"--set {args.policy}.{unknown[0]}: policy {args.policy!r} has no option "
            f"{unknown[0]!r}{has}"
        ) from None


def flag_options(args: argparse.Namespace) -> dict[str, Any]:
    """The policy options that ``--model``, ``--allow-other-scenario``, ``--oracle-time-limit``
    and ``--device`` give (each an error with a policy it is not for)."""
    kwargs: dict[str, Any] = {}
    if args.model is not None:
        if args.policy not in MODEL_POLICIES:
            raise CLIError(f"--model is for --policy dqn or learned, not {args.policy!r}")
        kwargs["model"] = args.model
    if args.policy in NETWORK_POLICIES and getattr(args, "allow_other_scenario", False):
        kwargs["allow_other_scenario"] = True
    if args.policy == "oracle" and args.oracle_time_limit is not None:
        kwargs["time_limit"] = args.oracle_time_limit
    if args.device is not None:
        if args.policy not in NETWORK_POLICIES:
            raise CLIError(
                f"--device is for --policy dqn, learned or generalist, not {args.policy!r}"
            )
        from ..rl.device import resolve_device

        resolve_device(args.device, "--device")  # `cuda` without a GPU: one line, before any work
        kwargs["device"] = args.device
    return kwargs
