name: radio/models_k3_rate
description: >-
  radio/models_k3_reuse1 with a rate threshold instead of the SINR one: a user is covered when its share of its UAV's 1 MHz reaches 100 kbit/s (alone, an SINR
  of -11.4 dB; the disk is about 550 m); the more users share a UAV, the fewer reach the rate
coverage:
  model: sinr
  environment: urban
  frequency_hz: 2.0e9
  tx_power_dbm: 10
  noise_dbm: -90
  bandwidth_hz: 1.0e6
  reuse: 1
  min_rate_bps: 1.0e5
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
