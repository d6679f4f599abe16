# What interference, a rate threshold, batteries, no-fly zones and buildings change, one at a
# time, on three UAVs over multi/k8_four_uavs's users (the paper's 1 km world, 15 slots):
#   uavmulti sweep sweeps/radio_models.yaml --out runs_radio
# radio_models/k3_reuse3 (a file beside this one: reuse 3 needs three UAVs, so it is not
# bundled) has one channel per UAV, no co-channel interference; radio/models_k3_reuse1 shares
# one channel; the other four add one thing each to reuse1: a rate threshold instead of the
# SINR one, 3 Wh batteries that run out mid-episode, two no-fly zones, the buildings of
# maps/downtown_1km deciding every link's line of sight (docs/buildings.md). Greedy,
# greedy-seq, the look-ahead planner, DQN (our default preset, trained per cell) and the oracle
# (its plan of the relaxed episode, replayed by the true rules; its bound in docs/radio.md) on
# the same 100 evaluation episodes.
name: radio_models
scenarios:
  - radio_models/k3_reuse3.yaml
  - radio/models_k3_reuse1
  - radio/models_k3_rate
  - radio/models_k3_energy
  - radio/models_k3_no_fly
  - radio/models_k3_buildings
seeds: [0]
policies:
  - greedy
  - greedy-seq
  - {policy: lookahead, options: {horizon: 2}}
  - {policy: dqn, train: {preset: default}}
  - oracle
evaluate: {episodes: 100, seed: 0}
