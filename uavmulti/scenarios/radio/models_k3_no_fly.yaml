name: radio/models_k3_no_fly
description: >-
  radio/models_k3_reuse1 with two no-fly zones: a square over the cluster at (600, 650) and a
  strip along the east side over the cluster at (800, 400); users under a zone are covered only
  from its edge
area:
  no_fly:
    - [[550, 550], [750, 550], [750, 750], [550, 750]]
    - [[850, 250], [1000, 250], [1000, 550], [850, 550]]
coverage:
  model: sinr
  environment: urban
  frequency_hz: 2.0e9
  tx_power_dbm: 10
  noise_dbm: -90
  bandwidth_hz: 1.0e6
  reuse: 1
  min_sinr_db: 10
uavs:
  count: 3
  altitude: 100
  start: [[250, 250], [750, 250], [500, 700]]
  slots: 15
users:
  clusters:
    - {weight: 0.125, mean: [500, 800], std: 100}
    - {weight: 0.125, mean: [800, 0], std: 100}
    - {weight: 0.125, mean: [800, 400], std: 100}
    - {weight: 0.125, mean: [850, 900], std: 100}
    - {weight: 0.125, mean: [300, 200], std: 100}
    - {weight: 0.125, mean: [200, 600], std: 100}
    - {weight: 0.125, mean: [600, 650], std: 100}
    - {weight: 0.125, mean: [150, 900], std: 100}
