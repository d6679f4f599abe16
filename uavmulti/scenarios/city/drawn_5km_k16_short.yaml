name: city/drawn_5km_k16_short
description: >-
  5 km × 5 km, 2,000 users in 24 clusters, 16 UAVs from the centre, a short battery of 60 slots; the clusters as families/city draws them (Dirichlet(1) weights, σ 20–300 m log-uniform, means uniform in the area), drawn once with family seed 1
area:
  side: 5000
  cells_per_side: 50
uavs:
  count: 16
  start: center
  slots: 60
users:
  count: 2000
  clusters:
    - {weight: 0.0491, mean: [1650, 3720], std: 123}
    - {weight: 0.0023, mean: [490, 2730], std: 26}
    - {weight: 0.0060, mean: [3140, 4060], std: 52}
    - {weight: 0.0865, mean: [4370, 4710], std: 21}
    - {weight: 0.0024, mean: [4550, 2860], std: 80}
    - {weight: 0.0172, mean: [3830, 4600], std: 78}
    - {weight: 0.0056, mean: [1420, 2810], std: 36}
    - {weight: 0.0016, mean: [4720, 3280], std: 272}
    - {weight: 0.0009, mean: [2080, 1670], std: 229}
    - {weight: 0.1822, mean: [830, 3470], std: 79}
    - {weight: 0.0365, mean: [1310, 4020], std: 216}
    - {weight: 0.0494, mean: [3970, 3590], std: 37}
    - {weight: 0.0302, mean: [320, 1950], std: 55}
    - {weight: 0.0470, mean: [920, 4850], std: 120}
    - {weight: 0.1031, mean: [4040, 3730], std: 36}
    - {weight: 0.0107, mean: [4810, 4740], std: 106}
    - {weight: 0.0338, mean: [4600, 3360], std: 201}
    - {weight: 0.0664, mean: [2740, 3310], std: 227}
    - {weight: 0.0121, mean: [700, 3980], std: 75}
    - {weight: 0.0108, mean: [700, 4590], std: 258}
    - {weight: 0.0588, mean: [1910, 3230], std: 55}
    - {weight: 0.0446, mean: [1230, 3980], std: 36}
    - {weight: 0.1428, mean: [560, 1730], std: 293}
    - {weight: 0.0000, mean: [2570, 1520], std: 116}
observation:
  mode: team
