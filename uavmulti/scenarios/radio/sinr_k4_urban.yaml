name: radio/sinr_k4_urban
description: >-
  multi/k8_four_uavs's users and UAVs under SINR coverage: the urban air-to-ground channel at
  2 GHz, UAVs at 100 m transmitting 10 dBm on one shared 1 MHz channel, noise -90 dBm (the
  thermal floor of 1 MHz plus 24 dB of noise figure and margin), a user covered when its best
  SINR reaches 10 dB; the interference-free disk is about 168 m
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
  count: 4
  altitude: 100
  start: [[250, 250], [750, 250], [250, 750], [750, 750]]
  slots: 20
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
