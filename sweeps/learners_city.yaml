# The learners of sweeps/learners.yaml on a city world, beside the planners:
#   uavmulti sweep sweeps/learners_city.yaml --out runs_learners_city --workers 1
# (rerun the same command to continue: finished cells are kept). city/corners_4km_k8: 4 km of
# 100 m cells (a 40 × 40 lattice), 1,200 users in 16 clusters, 8 UAVs two per corner, 45 slots.
# Every learner trains 125,000 transitions over all UAVs (env steps × UAVs; the rollout
# learners round up to whole rollouts), 2.5 × the budget of sweeps/learners.yaml (the whole
# sweep took some 35 minutes on one core), its final weights (no probes, no keep-best), one
# model per seed; the DQN is our default preset at that budget. Every learner sees the scenario's own observation
# (`team`: 10 rows of 20 floats, 800 bytes a UAV); nothing is informed of where users are. The
# baselines: greedy-seq, the look-ahead planner (h = 2) and the coordinated team planner, the
# reference (no per-episode oracle: too slow at this scale; the bundled city-generalist is
# informed and learned from the planner, another kind of comparison, left out). 20 evaluation episodes per cell. QMIX, the costliest learner, comes last.
name: learners_city
scenarios:
  - city/corners_4km_k8
seeds: [0, 1, 2]
policies:
  - greedy-seq
  - {policy: lookahead, options: {horizon: 2}}
  - coordinated
  - {policy: dqn, train: {preset: default, timesteps: 125000, eval_every: 0}}
  - {policy: learned, algo: ppo, train: {timesteps: 125000, eval_every: 0}}
  - {policy: learned, algo: maskable_ppo, train: {timesteps: 125000, eval_every: 0}}
  - {policy: learned, algo: mappo, train: {timesteps: 125000}}
  - {policy: learned, algo: ippo, train: {timesteps: 125000}}
  - {policy: learned, algo: vdn, train: {timesteps: 125000}}
  - {policy: learned, algo: qmix, train: {timesteps: 125000}}
evaluate: {episodes: 20, seed: 0}
