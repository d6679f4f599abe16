"""The presets' values: :data:`PRESETS` (what each preset changes from
:class:`~uavmulti.rl.config.TrainConfig`'s defaults), :data:`VARYING_LATTICE` (what a preset
changes further on a scenario family whose lattice varies) and :data:`MULTI_UAV_DEFAULTS`.
:func:`uavmulti.rl.config.preset` applies them."""

from __future__ import annotations

from typing import Any

__all__ = ["MULTI_UAV_DEFAULTS", "PRESETS", "VARYING_LATTICE"]

#: Preset name -> the fields that differ from :class:`TrainConfig`'s defaults.
PRESETS: dict[str, dict[str, Any]] = {
    # ours, measured on paper/{large_var,small_var,mobile}_k4: MLP [64, 64],
    # lr 1e-3 -> 1e-4, γ 0.9, double-Q, 4 env copies with one gradient step of batch 128 per vector
    # step, ε 1 -> 0.05 over 30 %, 1000 episodes, the best of 50-episode probes every 2000 steps kept.
    "default": {},
    # the paper's setting: Table V CNN, γ 0.9, Adam lr 1e-4 (constant), Huber loss (SB3's DQN loss),
    # ε from 1 down, target network, replay; 500 episodes; no probes (not in the paper).
    "paper": {
        "net": "cnn",
        "lr": 1e-4,
        "lr_final": None,
        "episodes": 500,
        "n_envs": 1,
        "batch_size": 32,
        "gradient_steps": None,
        "double_q": False,
        "exploration_fraction": 0.5,
        "eval_every": 0,
        "keep_best": False,
    },
    # an informed DQN meant for many scenarios, learning from the look-ahead planner first
    # (DQfD and DAgger, :mod:`uavmulti.rl.pretraining`): 800 planner episodes per team size of the
    # family (every other one with 20 % random actions), 30k pre-training steps of batch 256, two
    # DAgger rounds (800 episodes per team size flown by the network and labelled by the planner,
    # 30k more steps each), then the DQN's own 500k transitions on 8 copies that cycle through the
    # family's team sizes, with 64 demonstrations beside every replay minibatch. The demand observation, MLP 256×256,
    # double-Q, 3-step returns, γ 0.95, lr 5e-4 -> 5e-5, ε 0.1 -> 0.02 (the pre-trained policy
    # needs little exploration), the best of 40-episode probes (the pre-trained weights too) kept.
    # Checkpoints every 2,000 episodes hold the replay buffer (≈ 1.8 GB when full).
    "generalist": {
        "obs": "demand",
        "net": "mlp",
        "net_arch": [256, 256],
        "reward": "coverage",
        "timesteps": 500_000,
        "n_envs": 8,
        "all_teams": True,
        "lr": 5e-4,
        "lr_final": 5e-5,
        "gamma": 0.95,
        "buffer_size": 300_000,
        "batch_size": 256,
        "train_freq": 1,
        "gradient_steps": 1,
        "learning_starts": 5_000,
        "target_update_interval": 4_000,
        "exploration_fraction": 0.2,
        "exploration_initial_eps": 0.1,
        "exploration_final_eps": 0.02,
        "double_q": True,
        "n_steps": 3,
        "eval_every": 25_000,
        "probe_episodes": 40,
        "keep_best": True,
        "checkpoint_every": 2_000,
        "demo_episodes": 800,
        "demo_horizon": 2,
        "demo_noise": 0.2,
        "pretrain_steps": 30_000,
        "dagger_rounds": 2,
        "demo_batch": 64,
        "demo_margin": 0.8,
        "demo_weight": 1.0,
        # evaluate on seeds far from the training copies' and probes' seeds
        "eval_seed": 7_000_000,
    },
}


#: Training settings for several UAVs that differ from the ``default`` preset (measured on
#: multi/k8_four_uavs, N = 4, obs team): SB3 does one gradient step per *vector* step, which holds
#: N transitions with N UAVs; a 4× larger batch keeps the samples per transition of one UAV at a
#: quarter of the cost of 4 gradient steps, and 3-step returns propagate coverage rewards faster.
MULTI_UAV_DEFAULTS: dict[str, Any] = {"batch_size": 128, "n_steps": 3}


#: Preset name -> the fields it changes further (on top of :data:`PRESETS`) when the run's
#: scenario is a family whose lattice varies (``family.cells_per_side``: the city family's
#: 20–60 cells a side). The ``demand`` observation and the look-ahead expert belong to one
#: lattice; there the generalist takes the lattice-independent ``demand_pyramid`` observation
#: and learns from the ``coordinated`` team planner (the look-ahead leaves users behind at city
#: scale). Its budgets are those of worlds of thousands of users and tens of UAVs on a 2-core
#: CPU in about an hour and 4 GB: demonstrations counted in transitions (8,000 per team size and
#: round; a 32-UAV episode of 150 slots holds 4,800, and a row of ``demand_pyramid`` is 4 kB),
#: 10,000 pre-training steps per round and three DAgger rounds (the network's own states, where
#: a team started on one node must learn to split), 1,000,000 DQN transitions with the
#: demonstrations' loss at a fifth of its weight (the DQN may leave the planner's choices), a replay buffer
#: of 100,000, fewer and shorter probes, and the evaluation after training (20 episodes) beside
#: the coordinated planner.
VARYING_LATTICE: dict[str, dict[str, Any]] = {
    "generalist": {
        "obs": "demand_pyramid",
        "demo_expert": "coordinated",
        "demo_episodes": 60,
        "demo_transitions": 8_000,
        "pretrain_steps": 10_000,
        "dagger_rounds": 3,
        # a lighter hold of the demonstrations in the DQN's own training, so that it can leave
        # the planner's choices where its own returns say better (docs/generalist.md)
        "demo_weight": 0.2,
        "timesteps": 1_000_000,
        "buffer_size": 100_000,
        "eval_every": 50_000,
        "probe_episodes": 16,
        "checkpoint_every": 100,
        "eval_episodes": 20,
        "baselines": ["coordinated", "lookahead", "greedy"],
    },
}
