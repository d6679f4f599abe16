name: radio/buildings_k4_urban
description: >-
  radio/urban_h100 (the paper's users, the urban channel at 2 GHz and 83 dB, UAVs at 100 m)
  among the buildings of maps/downtown_1km: a user is covered up to about 112 m when no
  building blocks its line of sight to the UAV (the LoS loss), and not at all when one does
  (the NLoS loss is above the threshold even directly below)
area:
  buildings: {file: maps/downtown_1km}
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
