name: radio/models_k3_energy
description: >-
  radio/models_k3_reuse1 with 3 Wh batteries (the rotary-wing propulsion model at 10 m/s, 10 s
  slots): a UAV lands after 7 to 9 of the 15 slots (hovering draws the most, an axial move
  the least) and covers nobody from then on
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
  energy:
    model: rotary_wing
    battery_wh: 3
    speed_mps: 10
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
