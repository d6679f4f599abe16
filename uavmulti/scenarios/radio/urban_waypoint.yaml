name: radio/urban_waypoint
description: >-
  radio/urban_h100 with random-waypoint users: each walks to uniform waypoints at 0.5-1.5 m per
  slot and pauses 0-5 slots at each
coverage:
  model: a2g
  environment: urban
  frequency_hz: 2.0e9
  max_path_loss_db: 83
uavs:
  altitude: 100
users:
  clusters:
    - {weight: 0.25, mean: [500, 800], variance: 100}
    - {weight: 0.25, mean: [800, 0], variance: 100}
    - {weight: 0.25, mean: [800, 400], variance: 100}
    - {weight: 0.25, mean: [850, 900], variance: 100}
  mobility:
    model: random_waypoint
    speed: [0.5, 1.5]
    pause: [0, 5]
