name: radio/urban_h100
description: >-
  The paper's users (large_var_k4) under the urban air-to-ground channel at 2 GHz, UAVs at
  100 m, covered when the mean path loss is at most 83 dB: a ground radius of about 99 m
  (the paper's disk is 50 m)
coverage:
  model: a2g
  environment: urban
  frequency_hz: 2.0e9
  max_path_loss_db: 83
uavs:
  altitude: 100
users:
  clusters:
    - {weight: 0.25, mean: [500, 800], variance: 100}
    - {weight: 0.25, mean: [800, 0], variance: 100}
    - {weight: 0.25, mean: [800, 400], variance: 100}
    - {weight: 0.25, mean: [850, 900], variance: 100}
