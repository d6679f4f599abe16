name: radio/models_k3_reuse1
description: >-
  The radio-models table's base: multi/k8_four_uavs's users, three UAVs at 100 m for 15 slots
  under SINR coverage (urban channel at 2 GHz, 10 dBm on one shared 1 MHz channel, noise
  -90 dBm): every UAV interferes with the others' users, a user is covered when its best SINR
  reaches 10 dB; the interference-free disk is about 168 m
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
