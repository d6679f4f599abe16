# What the radio and motion models change, on the paper's users (large_var_k4's clusters):
#   uavmulti sweep sweeps/radio.yaml --out sweeps/radio_run
# The paper's 50 m disk beside the urban air-to-ground channel at one altitude, at three
# altitudes (climb/descend actions), with a capacity, with random line of sight, and with
# random-waypoint and Gauss–Markov users; greedy, the look-ahead planner, DQN (our default
# preset) and the oracle on the same evaluation episodes.
name: radio
scenarios:
  - paper/large_var_k4
  - radio/urban_h100
  - radio/urban_levels
  - radio/urban_capacity
  - radio/urban_los_random
  - radio/urban_waypoint
  - radio/urban_gauss_markov
seeds: [0]
policies:
  - greedy
  - {policy: lookahead, options: {horizon: 2}}
  - {policy: dqn, train: {preset: default}}
  - oracle
evaluate: {episodes: 100, seed: 0}
