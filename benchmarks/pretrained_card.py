"""A bundled model's card data: what the shipped model is, and the scores it must keep.

``--policy`` names the bundled model: ``generalist`` (``uavmulti/models/generalist.zip``, the
default) or ``city-generalist`` (``uavmulti/models/city-generalist.zip``). ``--export
RUN/model.zip`` first writes the training run's model as evaluation reads it
(:func:`uavmulti.rl.artifacts.export_policy`: the metadata and the Q-network's tensors, about a
quarter of the run's file) to ``--model`` (default: the bundled file). Then it reads ``--model``
and writes ``--out`` (default: the bundled card, ``uavmulti/models/<name>.card.json``): the
file's sha256 and size, the command that trained it, what its metadata records (scenario family,
preset, seed, transitions, the best probe, training wall time, the team decoding and the no-back rule) and, per check
scenario, the distinct users of each of ``--episodes`` deterministic episodes from seed
``--seed`` on (the seeds of ``benchmarks/generalist.py`` and ``benchmarks/city.py``, which no
training run, probe or test uses). The suite's ``tests/policies/test_generalist.py`` checks each
bundled file against its record (its metadata exactly, the scores within the tolerance a CPU
with other float kernels allows).

    uavmulti train families/mixed --preset generalist --seed 0 --out runs/gen   # the training
    python benchmarks/pretrained_card.py --export runs/gen/model.zip     # ship it, with its card
    python benchmarks/pretrained_card.py                                 # the card again
    python benchmarks/pretrained_card.py --policy city-generalist --export runs/city/model.zip
"""

from __future__ import annotations

import argparse
import hashlib
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from uavmulti import load_scenario
from uavmulti.analysis.evaluation import evaluate
from uavmulti.io import write_json
from uavmulti.policies import make_policy
from uavmulti.policies.generalist import BUNDLED_MODELS, BundledModel
from uavmulti.rl.artifacts import export_policy
from uavmulti.rl.device import torch_threads
from uavmulti.rl.loader import read_metadata

ROOT = Path(__file__).resolve().parent.parent
#: What the bundled city model was trained by.
CITY_COMMAND = "uavmulti train families/city --preset generalist --seed 0"


@dataclass(frozen=True)
class CardSpec:
    """What a bundled model's card records: the command that trained it, the check scenarios
    and, by default, how many episodes each."""

    command: str
    checks: tuple[str, ...]
    episodes: int


#: Per bundled policy: its card's command, checks and episodes.
CARDS = {
    "generalist": CardSpec(
        "uavmulti train families/mixed --preset generalist --seed 0",
        ("paper/small_var_k4", "paper/large_var_k4", "multi/k8_four_uavs"),
        20,
    ),
    "city-generalist": CardSpec(
        CITY_COMMAND,
        ("city/corners_4km_k8", "city/downtown_5km_k16"),
        5,
    ),
}
DEFAULT_SEED = 7_000_000
RECORDED = ("scenario", "preset", "seed", "obs_mode", "obs_shape", "n_actions", "net", "timesteps")


def card(
    model: Path, episodes: int, seed: int, spec: CardSpec, bundled: BundledModel
) -> dict[str, Any]:
    """The card record of ``model`` (module docstring), read as ``bundled``'s policy reads its
    file (its decoding and no-back rule)."""
    raw = model.read_bytes()
    meta = read_metadata(model)
    policy = make_policy(
        "dqn", model=str(model), team_decode=bundled.team_decode, no_back=bundled.no_back
    )
    scores: dict[str, Any] = {}
    with torch_threads(1):
        for name in spec.checks:
            scn = load_scenario(name)
            res = evaluate(
                scn, policy, episodes=episodes, seed=seed, overrides=policy.env_overrides(scn)
            )
            scores[name] = {
                "episodes": episodes,
                "seed": seed,
                "distinct_users": list(res["per_episode"]["distinct_users"]),
                "distinct_users_mean": res["summary"]["distinct_users_mean"],
            }
            print(f"{name}: {res['summary']['distinct_users_mean']:.2f} users", file=sys.stderr)
    return {
        "command": spec.command,
        "team_decode": policy.team_decode,
        **({"no_back": True} if bundled.no_back else {}),
        "sha256": hashlib.sha256(raw).hexdigest(),
        "bytes": len(raw),
        "metadata": {k: meta.get(k) for k in RECORDED},
        "best_probe": meta.get("best_probe"),
        "train_wall_s": meta.get("train_wall_s"),
        "scores": scores,
    }


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--policy", choices=sorted(CARDS), default="generalist")
    p.add_argument("--export", help="a training run's model.zip to write to --model first")
    p.add_argument("--model", help="the model file (default: the bundled one)")
    p.add_argument("--out", help="the card (default: the bundled one)")
    p.add_argument("--episodes", type=int, help="episodes per check scenario (default: the card's)")
    p.add_argument("--seed", type=int, default=DEFAULT_SEED, help="first episode seed")
    args = p.parse_args(argv)
    bundled = BUNDLED_MODELS[args.policy]
    spec = CARDS[args.policy]
    model = args.model or str(ROOT / bundled.relative)
    out = args.out or str(ROOT / "uavmulti" / "models" / bundled.card)
    if args.export:
        export_policy(args.export, model)
        print(f"exported {args.export} to {model}")
    write_json(out, card(Path(model), args.episodes or spec.episodes, args.seed, spec, bundled))
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
