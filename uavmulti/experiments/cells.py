"""Cells: the product scenarios × n_uavs × policies × seeds, and running one cell.

A cell id reads ``<scenario>__k<K>__<label>__s<seed>`` (``paper-large_var_k4__k1__greedy__s0``;
the scenario's ``/`` becomes ``-``); a scenario name or label that holds ``__`` or begins or
ends with ``_`` has every ``_`` written ``+`` there (:func:`.spec.id_part`), so two cells never
share an id. The order of :func:`expand` is the order of the sweep
file: scenarios, then team sizes, then policies, then seeds.

Evaluation seeds: the cell with seed s evaluates episodes ``evaluate.seed + s × episodes + i``
(i = 0..episodes−1), so every policy of one seed meets the same user draws, and the seeds of a
sweep meet disjoint ones. A trained policy (a DQN, or ``policy: learned`` with its ``algo``,
which the cell's ``train`` carries) is trained with seed s.

:func:`run_cell` works in a temporary folder and returns the cell's files as bytes
(``results.json``, ``results.episodes.jsonl``, ``cell.json``, and for a trained policy
``model.zip``, ``learning_curve.csv``, ``train_info.json``), so that a remote worker needs no
shared disk: the driver writes them (:mod:`.store`). The evaluation streams its episodes into
the JSON Lines file as they end (:func:`uavmulti.analysis.evaluation.evaluate` with ``out``),
so a cell's memory does not grow with its trajectories: up to
:data:`~uavmulti.analysis.results.INLINE_EPISODES` episodes ``results.json`` is format 1 (the
per-episode lists inside, the same bytes as before streaming), beyond it format 2 (the
episodes only in the lines file; read with :func:`uavmulti.analysis.results.load_results`). It runs torch on one thread, and trains and evaluates a
model on the CPU unless ``train: {device: ...}`` or ``options: {device: ...}`` says otherwise.
"""

from __future__ import annotations

import json
import tempfile
import time
from contextlib import ExitStack
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .. import __version__
from ..io import to_jsonable
from .spec import TRAINED_POLICIES, Sweep, id_part

if TYPE_CHECKING:
    from ..rl.config import TrainConfig

__all__ = [
    "EPISODES_FILE",
    "RESULTS_FILE",
    "TRAINED_FILES",
    "Cell",
    "cell_json",
    "expand",
    "run_cell",
    "train_config",
    "wants_gpu",
]

#: Files of a training run copied into the cell folder.
TRAINED_FILES = ("model.zip", "learning_curve.csv", "train_info.json")
#: The cell's results file and the JSON Lines file of its episodes beside it.
RESULTS_FILE = "results.json"
EPISODES_FILE = "results.episodes.jsonl"


@dataclass(frozen=True)
class Cell:
    """One cell: everything needed to compute it (plain data: it travels to workers)."""

    id: str
    scenario: str
    """Bundled name or absolute path, as :func:`uavmulti.scenario.load_scenario` reads it."""
    scenario_name: str
    n_uavs: int
    n_uavs_given: int | None
    """The sweep's ``n_uavs`` value, None when the sweep leaves the scenario's."""
    label: str
    policy: str
    seed: int
    episodes: int
    eval_seed: int
    gap: bool = False
    options: dict[str, Any] = field(default_factory=dict)
    train: dict[str, Any] | None = None

    def definition(self) -> dict[str, Any]:
        """The cell as a JSON-ready dict (what ``cell.json`` records and a resume compares)."""
        return asdict(self)


def expand(sweep: Sweep) -> list[Cell]:
    """Every cell of ``sweep``, in file order (module docstring)."""
    cells: list[Cell] = []
    for scn in sweep.scenarios:
        for k in sweep.n_uavs or (None,):
            for pol in sweep.policies:
                if pol.scenarios is not None and scn.given not in pol.scenarios:
                    continue
                for seed in sweep.seeds:
                    n = scn.default_uavs if k is None else k
                    cells.append(
                        Cell(
                            id=f"{id_part(scn.name)}__k{n}__{id_part(pol.label)}__s{seed}",
                            scenario=scn.source,
                            scenario_name=scn.name,
                            n_uavs=n,
                            n_uavs_given=k,
                            label=pol.label,
                            policy=pol.policy,
                            seed=seed,
                            episodes=sweep.episodes,
                            eval_seed=sweep.eval_seed + seed * sweep.episodes,
                            gap=sweep.gap,
                            options=dict(pol.options),
                            train=None if pol.train is None else dict(pol.train),
                        )
                    )
    return cells


def wants_gpu(cell: Cell) -> str | None:
    """The device a cell asks for beyond the CPU: ``cuda``, ``auto`` or None."""
    devices = {(cell.train or {}).get("device"), cell.options.get("device")}
    for d in ("cuda", "auto"):
        if d in devices:
            return d
    return None


def _json_bytes(data: Any) -> bytes:
    return (json.dumps(to_jsonable(data), indent=1, allow_nan=False) + "\n").encode("utf-8")


def cell_json(cell: Cell, train_wall_s: float | None, eval_wall_s: float) -> dict[str, Any]:
    """The contents of ``cell.json``: the definition, the version and the wall times."""
    return {
        "cell": cell.definition(),
        "uavmulti_version": __version__,
        "train_wall_s": None if train_wall_s is None else round(train_wall_s, 3),
        "eval_wall_s": round(eval_wall_s, 3),
    }


def train_config(cell: Cell, folder: Path) -> TrainConfig:
    """The training configuration of the cell's model (trained into ``folder``; the learner is
    ``train``'s ``algo``, the DQN without one)."""
    from ..rl.config import preset

    assert cell.train is not None
    opts = {k: v for k, v in cell.train.items() if k != "preset"}
    # the CPU unless the sweep says otherwise: results reproducible bit for bit on one
    # machine and library build (a cell that trains on another CPU trains another model)
    quiet = {"checkpoint_every": 0, "tensorboard": False, "threads": 1, "device": "cpu"}
    return preset(
        str(cell.train.get("preset", "default")),
        **{**quiet, **opts},
        scenario=cell.scenario,
        n_uavs=cell.n_uavs_given,
        seed=cell.seed,
        out=str(folder),
        eval_episodes=0,
        progress=False,
    )


def _train(cell: Cell, folder: Path) -> tuple[Path, float, dict[str, Any]]:
    """Train the cell's model into ``folder``: the model, the wall time and the scenario overrides
    the model was trained with (``obs``, ``overrides``: its evaluation needs the same)."""
    from ..rl.config import scenario_overrides
    from ..rl.train import train_run

    cfg = train_config(cell, folder)
    t0 = time.perf_counter()
    outcome = train_run(cfg)
    if outcome.status != "finished":
        raise KeyboardInterrupt(f"{cell.id}: training was interrupted")
    return folder / "model.zip", time.perf_counter() - t0, scenario_overrides(cfg)


def run_cell(cell: Cell, workdir: str | None = None) -> dict[str, bytes]:
    """Train (where the policy needs it) and evaluate ``cell``; its files as bytes. The work
    happens in a temporary folder inside ``workdir`` (None: the system's)."""
    from ..analysis.evaluation import evaluate
    from ..analysis.results import episodes_path
    from ..policies import make_policy

    files: dict[str, bytes] = {}
    train_wall: float | None = None
    options = dict(cell.options)
    with (
        tempfile.TemporaryDirectory(prefix="uavmulti-cell-", dir=workdir) as tmp,
        ExitStack() as stack,
    ):
        run = Path(tmp) / "run"
        if cell.policy in TRAINED_POLICIES:
            from ..rl.device import torch_threads

            stack.enter_context(torch_threads(1))  # results bit for bit need a fixed count
        overrides: dict[str, Any] = {}  # the training's; evaluate adds the policy's under them
        if cell.train is not None:
            model, train_wall, overrides = _train(cell, run)
            options["model"] = str(model)
            options.setdefault("device", "cpu")
        t0 = time.perf_counter()
        policy = make_policy(cell.policy, **options)
        evaluated = Path(tmp) / RESULTS_FILE
        results = evaluate(
            cell.scenario,
            policy,
            episodes=cell.episodes,
            seed=cell.eval_seed,
            n_uavs=cell.n_uavs_given,
            out=evaluated,
            gap=cell.gap,
            overrides=overrides or None,
        )
        eval_wall = time.perf_counter() - t0
        info = results.get("policy_info")
        if cell.train is not None and isinstance(info, dict) and "model" in info:
            info["model"] = "model.zip"  # the cell's own copy, not the temporary folder
        if cell.train is not None:
            for name in TRAINED_FILES:
                if (run / name).is_file():
                    files[name] = (run / name).read_bytes()
        # the JSON from the returned dict (the model path above fixed), as before streaming
        files[RESULTS_FILE] = _json_bytes(results)
        files[EPISODES_FILE] = episodes_path(evaluated).read_bytes()
    files["cell.json"] = _json_bytes(cell_json(cell, train_wall, eval_wall))
    return files
