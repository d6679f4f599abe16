"""The sweep file: a strict YAML document checked in full before any cell starts.

::

    name: tiny
    scenarios: [paper/large_var_k4, paper/mobile_k4]   # bundled names, paths or families
    n_uavs: [1]                                       # optional; default: the scenario's
    seeds: [0, 1]                                     # training seeds (and evaluation offsets)
    policies:
      - greedy
      - random
      - {policy: dqn, train: {preset: default, episodes: 200}}   # any training option
      - {policy: lookahead, options: {horizon: 2}}              # policy options
      - {policy: dqn, label: dqn-rnn, train: {net: rnn}, scenarios: [paper/mobile_k4]}
      - {policy: learned, algo: mappo, train: {timesteps: 50000}}   # any learner
    evaluate: {episodes: 50, seed: 1000}                # gap: true adds the oracle's gap

A policy entry is a name or a mapping: ``policy`` (a registered policy), ``label`` (its name in
cell ids and tables; default: the policy's name, ``<algo>-<preset>`` for a trained policy,
``dqn-<preset>`` for a trained DQN, with ``-<net>`` when ``train.net`` is given), ``options``
(keyword options of the policy), ``train`` (a model trained in each cell: any
:class:`~uavmulti.rl.config.TrainConfig` field the learner reads but the ones the sweep sets
itself, :data:`SWEEP_SET`, and ``algo``; ``preset`` picks the preset), ``algo`` (with
``policy: learned`` and ``train``: the learner, one of :data:`uavmulti.rl.learners.ALGOS`;
``policy: dqn`` trains the DQN) and ``scenarios`` (only these of the sweep's scenarios). A
trained policy is evaluated as ``uavmulti evaluate --policy learned`` (``dqn`` for a DQN) runs
its model. A path to a scenario file is read relative to the sweep file's folder first.

:func:`load_sweep` reads the file with :mod:`uavmulti.scenario.yamlfile` and raises
:class:`SweepError` (a ValueError) with one line naming the file and the field: an unknown
field or policy, empty or repeated seeds, a scenario that does not exist, a bad episode count,
an unknown learner or one whose extra is not installed, a training option the learner does not
take or cannot take with that value. :func:`.check.check_sweep` then checks the cells the
file gives (ids, training configurations, models, the size of the evaluation) before any runs.
"""

from __future__ import annotations

import inspect
import re
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Annotated, Any

from pydantic import BaseModel, ConfigDict, Field, ValidationError

from ..envs.coverage import CoverageParallelEnv
from ..policies import POLICIES, make_policy, policy_names
from ..rl.config import TrainConfig, preset
from ..rl.learners import ALGOS, check_algo, unused_fields
from ..scenario import load_scenario
from ..scenario.errors import validation_message
from ..scenario.yamlfile import read_yaml_file

__all__ = [
    "MAX_NAME",
    "SWEEP_SET",
    "TRAINED_POLICIES",
    "PolicySpec",
    "ScenarioSpec",
    "Sweep",
    "SweepError",
    "id_part",
    "load_sweep",
    "slug",
]

#: TrainConfig fields a sweep sets itself in every cell (not allowed under ``train``).
SWEEP_SET = frozenset(
    {
        "scenario",
        "n_uavs",
        "seed",
        "out",
        "runs_dir",
        "resume",
        "eval_episodes",
        "eval_seed",
        "baselines",
        "progress",
    }
)
_LABEL = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]*$")
#: The policies that run a model: trained in the cell (``train``) or read from ``options.model``.
TRAINED_POLICIES = ("dqn", "learned")
#: Options of such a policy a sweep may give (``model`` only when it does not train).
_DQN_OPTIONS = ("model", "deterministic", "allow_other_scenario", "device")


class SweepError(ValueError):
    """A bad sweep file: one line naming the file and the field."""


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, strict=True, allow_inf_nan=False)


Count = Annotated[int, Field(ge=1)]
Seed = Annotated[int, Field(ge=0)]


class PolicyEntry(_Model):
    policy: str
    label: str | None = None
    algo: Any = None  # checked by the learners' own check (one line naming ``algo``)
    options: dict[str, Any] = {}
    train: dict[str, Any] | None = None
    scenarios: list[str] | None = None


class EvaluateEntry(_Model):
    episodes: Count = 100
    seed: Seed = 0
    gap: bool = False


class SweepFile(_Model):
    name: Annotated[str, Field(pattern=_LABEL.pattern)]
    scenarios: Annotated[list[str], Field(min_length=1)]
    n_uavs: Annotated[list[Count], Field(min_length=1)] | None = None
    seeds: Annotated[list[Seed], Field(min_length=1)]
    policies: Annotated[list[str | PolicyEntry], Field(min_length=1)]
    evaluate: EvaluateEntry = EvaluateEntry()


@dataclass(frozen=True)
class ScenarioSpec:
    """One scenario of a sweep: as written, where it is read from, its name and default K."""

    given: str
    source: str
    name: str
    default_uavs: int


@dataclass(frozen=True)
class PolicySpec:
    """One policy of a sweep (:class:`PolicyEntry` checked, the label settled)."""

    label: str
    policy: str
    options: dict[str, Any] = field(default_factory=dict)
    train: dict[str, Any] | None = None
    scenarios: tuple[str, ...] | None = None


@dataclass(frozen=True)
class Sweep:
    """A checked sweep file."""

    name: str
    source: str
    scenarios: tuple[ScenarioSpec, ...]
    n_uavs: tuple[int, ...] | None
    seeds: tuple[int, ...]
    policies: tuple[PolicySpec, ...]
    episodes: int
    eval_seed: int
    gap: bool


def slug(text: str) -> str:
    """A file-name-safe form of ``text``: ``/`` becomes ``-``, anything else odd ``_``."""
    return re.sub(r"[^A-Za-z0-9_.-]", "_", text.replace("/", "-"))


#: The longest file name (bytes) a cell id or a figure may have (most file systems' limit).
MAX_NAME = 255


def id_part(text: str) -> str:
    """``text`` as one part of a cell id or a figure name, which joins its parts with ``__``:
    :func:`slug`, and where that holds ``__`` or begins or ends with ``_`` (it could run into
    the separator), every ``_`` written ``+`` (a character no slug has). A slug without such
    underscores is kept as it is, so the parts of a name can always be told apart and two
    different slugs never give one name."""
    s = slug(text)
    if "__" in s or s.startswith("_") or s.endswith("_"):
        return s.replace("_", "+")
    return s


def _repeated(values: list[Any]) -> Any:
    seen: set[Any] = set()
    for v in values:
        if v in seen:
            return v
        seen.add(v)
    return None


def _scenario(given: str, i: int, src: str, base: Path) -> ScenarioSpec:
    local = base / given
    source = str(local.resolve()) if local.is_file() else given
    try:
        scn = load_scenario(source)
        k = CoverageParallelEnv(scn).n_uavs
    except ValueError as exc:
        raise SweepError(f"{src}: scenarios[{i}]: {exc}") from None
    return ScenarioSpec(given=given, source=source, name=scn.name, default_uavs=k)


def _check_train(train: dict[str, Any], where: str, scenario: str, algo: str) -> None:
    """``train`` of an entry whose learner is ``algo``: known fields the learner reads, values
    the configuration accepts."""
    unused = set(unused_fields(algo))
    known = {f.name for f in fields(TrainConfig)} - SWEEP_SET - {"algo"} - unused
    for key in train:
        if key == "algo":
            raise SweepError(
                f"{where}.algo: name the learner beside the policy "
                "({policy: learned, algo: ..., train: {...}})"
            )
        if key in unused:
            raise SweepError(f"{where}.{key}: not a setting of the learner {algo}")
        if key not in known:
            why = "set by the sweep" if key in SWEEP_SET else "unknown training option"
            raise SweepError(f"{where}.{key}: {why} (allowed: {', '.join(sorted(known))})")
    rest = {k: v for k, v in train.items() if k != "preset"}
    try:
        preset(str(train.get("preset", "default")), scenario=scenario, algo=algo, **rest)
    except (ValueError, TypeError) as exc:
        raise SweepError(f"{where}: {exc}") from None


def _learner(entry: PolicyEntry, where: str) -> str | None:
    """The learner an entry trains (None: it trains nothing), checked: installed, and named
    where it belongs (``algo`` with ``policy: learned`` and ``train`` only)."""
    if entry.algo is not None and (entry.policy != "learned" or entry.train is None):
        raise SweepError(
            f"{where}.algo: only a trained learned policy names its learner "
            "({policy: learned, algo: ..., train: {...}}; a model file says its own)"
        )
    if entry.train is None:
        return None
    if entry.policy not in TRAINED_POLICIES:
        raise SweepError(f"{where}.train: only a dqn or learned policy is trained")
    if entry.policy == "dqn":
        return "dqn"
    if entry.algo is None:
        raise SweepError(f"{where}.algo: a trained learned policy needs one of {', '.join(ALGOS)}")
    try:
        return check_algo(entry.algo, f"{where}.algo")
    except ValueError as exc:
        raise SweepError(str(exc)) from None


def _check_options(entry: PolicyEntry, where: str) -> None:
    if entry.policy in TRAINED_POLICIES:
        for key in entry.options:
            if key not in _DQN_OPTIONS or (key == "model" and entry.train is not None):
                raise SweepError(
                    f"{where}.options.{key}: not an option a {entry.policy} cell takes "
                    f"({', '.join(o for o in _DQN_OPTIONS if o != 'model' or entry.train is None)})"
                )
        if entry.train is None and "model" not in entry.options:
            raise SweepError(
                f"{where}: a {entry.policy} policy needs train: {{...}} or options: {{model: FILE}}"
            )
        return
    try:
        make_policy(entry.policy, **entry.options)
    except TypeError:
        try:
            params = list(inspect.signature(POLICIES[entry.policy]).parameters)
        except (KeyError, TypeError, ValueError):
            params = []
        bad = sorted(set(entry.options) - set(params)) or sorted(entry.options)
        raise SweepError(
            f"{where}.options.{bad[0] if bad else '?'}: policy {entry.policy!r} has no such option"
        ) from None
    except ValueError as exc:
        raise SweepError(f"{where}.options: {exc}") from None


def _model_path(entry: PolicyEntry, where: str, base: Path) -> PolicyEntry:
    """``entry`` with ``options.model`` read relative to the sweep file's folder first."""
    model = entry.options.get("model")
    if model is None:
        return entry
    if not isinstance(model, str):
        raise SweepError(f"{where}.options.model: expected a file name, got {model!r}")
    local = base / model
    path = local.resolve() if local.is_file() else Path(model)
    if not path.is_file():
        raise SweepError(f"{where}.options.model: {model}: no such file")
    return entry.model_copy(update={"options": {**entry.options, "model": str(path.resolve())}})


def _policy(
    raw: str | PolicyEntry, i: int, src: str, scenarios: list[str], base: Path
) -> PolicySpec:
    where = f"{src}: policies[{i}]"
    entry = PolicyEntry(policy=raw) if isinstance(raw, str) else raw
    known = policy_names()
    if entry.policy not in known:
        raise SweepError(f"{where}: unknown policy {entry.policy!r} (known: {', '.join(known)})")
    algo = _learner(entry, where)
    if entry.train is not None and algo is not None:
        _check_train(entry.train, f"{where}.train", scenarios[0], algo)
    _check_options(entry, where)
    if entry.policy in TRAINED_POLICIES:
        entry = _model_path(entry, where, base)
    if entry.scenarios is not None:
        for j, s in enumerate(entry.scenarios):
            if s not in scenarios:
                raise SweepError(
                    f"{where}.scenarios[{j}]: {s!r} is not one of the sweep's scenarios"
                )
    label = entry.label
    if label is None:
        label = entry.policy
        if entry.train is not None:
            label = f"{algo}-{entry.train.get('preset', 'default')}"
            if "net" in entry.train:
                label += f"-{entry.train['net']}"
    if not _LABEL.match(label):
        raise SweepError(f"{where}.label: {label!r}: expected letters, digits, '_', '.', '-'")
    return PolicySpec(
        label=label,
        policy=entry.policy,
        options=dict(entry.options),
        train=_cell_train(entry, algo),
        scenarios=None if entry.scenarios is None else tuple(entry.scenarios),
    )


def _cell_train(entry: PolicyEntry, algo: str | None) -> dict[str, Any] | None:
    """The training options a cell gets: ``train``, with the learner for ``policy: learned``
    (a DQN's are as written, so the cells of older sweeps keep their definitions)."""
    if entry.train is None:
        return None
    return {**entry.train, "algo": algo} if entry.policy == "learned" else dict(entry.train)


def parse_sweep(data: Any, src: str, base: Path) -> Sweep:
    """Check the parsed document ``data`` of the sweep file ``src`` (paths relative to ``base``)."""
    if not isinstance(data, dict):
        raise SweepError(f"{src}: expected a mapping with name, scenarios, seeds, policies")
    try:
        doc = SweepFile.model_validate(data)
    except ValidationError as exc:
        raise SweepError(validation_message(exc, src, SweepFile)) from None
    for key in ("scenarios", "n_uavs", "seeds"):
        rep = _repeated(list(getattr(doc, key) or []))
        if rep is not None:
            raise SweepError(f"{src}: {key}: {rep!r} is given twice")
    scenarios = tuple(_scenario(s, i, src, base) for i, s in enumerate(doc.scenarios))
    names = [s.name for s in scenarios]
    rep = _repeated([slug(n) for n in names])
    if rep is not None:
        raise SweepError(f"{src}: scenarios: two scenarios have the name {rep!r}")
    if doc.n_uavs:
        for s in scenarios:
            for j, k in enumerate(doc.n_uavs):
                try:
                    CoverageParallelEnv(load_scenario(s.source), n_uavs=k)
                except ValueError as exc:
                    raise SweepError(f"{src}: n_uavs[{j}]: {s.given}: {exc}") from None
    policies = tuple(
        _policy(p, i, src, list(doc.scenarios), base) for i, p in enumerate(doc.policies)
    )
    rep = _repeated([p.label for p in policies])
    if rep is not None:
        raise SweepError(f"{src}: policies: label {rep!r} is given twice (set label: on one)")
    return Sweep(
        name=doc.name,
        source=src,
        scenarios=scenarios,
        n_uavs=None if doc.n_uavs is None else tuple(doc.n_uavs),
        seeds=tuple(doc.seeds),
        policies=policies,
        episodes=doc.evaluate.episodes,
        eval_seed=doc.evaluate.seed,
        gap=doc.evaluate.gap,
    )


def load_sweep(path: str | Path) -> Sweep:
    """Read and check the sweep file ``path`` (module docstring); :class:`SweepError` otherwise."""
    p = Path(path)
    try:
        data = read_yaml_file(p)
    except ValueError as exc:
        raise SweepError(str(exc).replace("scenario file", "sweep file")) from None
    return parse_sweep(data, str(p), p.parent)
