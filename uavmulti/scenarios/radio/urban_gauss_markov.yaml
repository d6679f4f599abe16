name: radio/urban_gauss_markov
description: >-
  radio/urban_h100 with Gauss-Markov users: mean speed 1 m per slot toward pi/4 (the paper's
  drift), memory 0.75, speed noise 0.3 m, direction noise 0.5 rad, reflected at the border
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
    model: gauss_markov
    alpha: 0.75
    speed: 1.0
    direction: 0.7853981634
    speed_std: 0.3
    direction_std: 0.5
