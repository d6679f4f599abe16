name: radio/urban_levels
description: >-
  radio/urban_h100 with three altitudes, 60, 100 and 140 m (actions 9 climb, 10 descend), the
  UAVs starting at the lowest: ground radii of about 88, 99 and 54 m at 83 dB (the best
  altitude for this threshold is about 91 m)
coverage:
  model: a2g
  environment: urban
  frequency_hz: 2.0e9
  max_path_loss_db: 83
uavs:
  altitudes: [60, 100, 140]
users:
  clusters:
    - {weight: 0.25, mean: [500, 800], variance: 100}
    - {weight: 0.25, mean: [800, 0], variance: 100}
    - {weight: 0.25, mean: [800, 400], variance: 100}
    - {weight: 0.25, mean: [850, 900], variance: 100}
