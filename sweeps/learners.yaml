# Every learner of `uavmulti train --algo` beside the planners, on the same env-step budget:
#   uavmulti sweep sweeps/learners.yaml --out runs_learners --workers 2
# (rerun the same command to continue: finished cells are kept). Each learner trains 50,000
# transitions over all UAVs (env steps × UAVs), its final weights (no probes, no keep-best, as
# BenchMARL's learners train), one model per seed; the DQN is our default preset at that budget.
# The baselines: greedy-seq, the look-ahead planner (h = 2), the bundled generalist (evaluated
# only; trained with its own, much larger budget: docs/pretrained.md) and the oracle. The
# scenario the multi-agent comparison is about (multi/k8_four_uavs) comes first, the oracle
# last in each scenario (its cells take the longest).
name: learners
scenarios:
  - multi/k8_four_uavs
  - multi/k4_two_uavs
  - paper/large_var_k4
seeds: [0, 1, 2]
policies:
  - greedy-seq
  - {policy: lookahead, options: {horizon: 2}}
  - generalist
  - {policy: dqn, train: {preset: default, timesteps: 50000, eval_every: 0}}
  - {policy: learned, algo: ppo, train: {timesteps: 50000, eval_every: 0}}
  - {policy: learned, algo: maskable_ppo, train: {timesteps: 50000, eval_every: 0}}
  - {policy: learned, algo: mappo, train: {timesteps: 50000}}
  - {policy: learned, algo: ippo, train: {timesteps: 50000}}
  - {policy: learned, algo: qmix, train: {timesteps: 50000}}
  - {policy: learned, algo: vdn, train: {timesteps: 50000}}
  - oracle
evaluate: {episodes: 100, seed: 0}
