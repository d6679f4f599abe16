name: radio_models/k3_reuse3
description: >-
  radio/models_k3_reuse1 with three channels, one per UAV (reuse 3), so there is no
  co-channel interference: the SINR is the SNR, and a user is covered when it lies in some
  UAV's 168 m disk. Kept beside the sweep, not bundled: reuse 3 needs three UAVs
coverage:
  model: sinr
  environment: urban
  frequency_hz: 2.0e9
  tx_power_dbm: 10
  noise_dbm: -90
  bandwidth_hz: 1.0e6
  reuse: 3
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
