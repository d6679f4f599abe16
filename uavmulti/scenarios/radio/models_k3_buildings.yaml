name: radio/models_k3_buildings
description: >-
  radio/models_k3_reuse1 among the buildings of maps/downtown_1km: every UAV-user link, the
  interfering ones included, gets the LoS loss when no building blocks its ray and the NLoS loss
  when one does; the interference-free disk is about 321 m with a line of sight and none
  without (the NLoS loss is above 90 dB even directly below), so users drawn indoors are never
  covered
area:
  buildings: {file: maps/downtown_1km}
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
