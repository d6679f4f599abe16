name: city/no_fly_5km_k8
description: >-
  5 km × 5 km in 100 m cells with two no-fly zones (an airfield in the north-west, a pentagon
  around a site in the south-east), 800 users in 10 clusters, two of them partly under the
  zones, 8 UAVs from the centre, 80 slots
area:
  side: 5000
  cells_per_side: 50
  no_fly:
    - [[600, 3400], [1900, 3400], [1900, 4300], [600, 4300]]
    - [[3000, 1300], [3700, 1100], [4100, 1600], [3700, 2100], [3100, 1900]]
uavs:
  count: 8
  start: center
  slots: 80
users:
  count: 800
  clusters:
    - {weight: 0.12, mean: [1300, 3800], std: 400}
    - {weight: 0.12, mean: [3550, 1600], std: 350}
    - {weight: 0.10, mean: [2400, 2700], std: 120}
    - {weight: 0.10, mean: [4200, 4300], std: 150}
    - {weight: 0.08, mean: [800, 900], std: 90}
    - {weight: 0.10, mean: [2900, 3900], std: 200}
    - {weight: 0.08, mean: [1600, 2100], std: 60}
    - {weight: 0.10, mean: [4300, 2700], std: 110}
    - {weight: 0.10, mean: [2200, 600], std: 140}
    - {weight: 0.10, mean: [600, 2600], std: 80}
observation:
  mode: team
