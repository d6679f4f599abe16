name: radio/urban_capacity
description: >-
  radio/urban_h100 with a capacity of 10 users per UAV and slot (a cluster of about 25 users
  takes three slots to serve)
coverage:
  model: a2g
  environment: urban
  frequency_hz: 2.0e9
  max_path_loss_db: 83
uavs:
  altitude: 100
  capacity: 10
users:
  clusters:
    - {weight: 0.25, mean: [500, 800], variance: 100}
    - {weight: 0.25, mean: [800, 0], variance: 100}
    - {weight: 0.25, mean: [800, 400], variance: 100}
    - {weight: 0.25, mean: [850, 900], variance: 100}
