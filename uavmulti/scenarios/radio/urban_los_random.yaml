name: radio/urban_los_random
description: >-
  radio/urban_h100 with a line-of-sight draw per user and slot: a LoS user is covered up to
  about 112 m at 83 dB, an NLoS user not at all
coverage:
  model: a2g
  environment: urban
  frequency_hz: 2.0e9
  max_path_loss_db: 83
  los: random
uavs:
  altitude: 100
users:
  clusters:
    - {weight: 0.25, mean: [500, 800], variance: 100}
    - {weight: 0.25, mean: [800, 0], variance: 100}
    - {weight: 0.25, mean: [800, 400], variance: 100}
    - {weight: 0.25, mean: [850, 900], variance: 100}
