name: city/buildings_3km_k12
description: >-
  city/a2g_3km_k12 (800 users in 12 clusters, the urban channel at 2 GHz and 83 dB, 12 UAVs at
  100 m from the centre, 50 slots) among the buildings of maps/downtown_3km: a user is covered
  up to about 112 m when no building blocks its line of sight, never from inside a building
area:
  side: 3000
  cells_per_side: 30
  buildings: {file: maps/downtown_3km}
uavs:
  count: 12
  start: center
  slots: 50
  altitude: 100
users:
  count: 800
  clusters:
    - {weight: 0.0520, mean: [2570, 830], std: 225}
    - {weight: 0.0192, mean: [220, 900], std: 57}
    - {weight: 0.0473, mean: [1300, 2360], std: 61}
    - {weight: 0.0650, mean: [2940, 680], std: 87}
    - {weight: 0.1903, mean: [1490, 1760], std: 88}
    - {weight: 0.0232, mean: [2120, 2690], std: 246}
    - {weight: 0.0298, mean: [1080, 2010], std: 258}
    - {weight: 0.2987, mean: [870, 2750], std: 145}
    - {weight: 0.1157, mean: [540, 2870], std: 154}
    - {weight: 0.1024, mean: [1620, 380], std: 142}
    - {weight: 0.0177, mean: [1730, 2500], std: 161}
    - {weight: 0.0387, mean: [2250, 1620], std: 33}
coverage:
  model: a2g
  environment: urban
  frequency_hz: 2.0e9
  max_path_loss_db: 83
observation:
  mode: team
