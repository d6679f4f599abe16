name: city/mobile_6km_k24
description: >-
  6 km × 6 km, 2,500 users in 30 clusters (σ 20–300 m, log-uniform; Dirichlet(1) weights), about a third of the clusters moving 1–5 m/slot, 24 UAVs from random hover points, 90 slots
area:
  side: 6000
  cells_per_side: 60
uavs:
  count: 24
  start: random
  slots: 90
users:
  count: 2500
  clusters:
    - {weight: 0.0102, mean: [560, 2490], std: 21}
    - {weight: 0.0235, mean: [1810, 2810], std: 43}
    - {weight: 0.0510, mean: [3910, 1080], std: 164}
    - {weight: 0.0482, mean: [5550, 2310], std: 213, velocity: [1.17, 4.84]}
    - {weight: 0.0059, mean: [2270, 660], std: 192}
    - {weight: 0.0525, mean: [5660, 950], std: 224}
    - {weight: 0.0364, mean: [1480, 3910], std: 22}
    - {weight: 0.0059, mean: [2850, 400], std: 65, velocity: [1.81, -0.85]}
    - {weight: 0.0069, mean: [3570, 1010], std: 155}
    - {weight: 0.0178, mean: [3570, 2310], std: 113}
    - {weight: 0.0025, mean: [1750, 4910], std: 107}
    - {weight: 0.0820, mean: [1380, 1580], std: 58, velocity: [-0.64, -1.04]}
    - {weight: 0.0266, mean: [1940, 4270], std: 24}
    - {weight: 0.0101, mean: [1350, 5130], std: 233}
    - {weight: 0.0653, mean: [2390, 270], std: 157}
    - {weight: 0.0267, mean: [590, 3410], std: 20}
    - {weight: 0.1006, mean: [3650, 4740], std: 44, velocity: [2.17, 0.84]}
    - {weight: 0.0890, mean: [5490, 5190], std: 102, velocity: [1.21, -0.55]}
    - {weight: 0.0717, mean: [840, 960], std: 168, velocity: [-2.23, 1.42]}
    - {weight: 0.0207, mean: [4150, 2840], std: 180}
    - {weight: 0.0196, mean: [1790, 1240], std: 155, velocity: [-2.76, -2.04]}
    - {weight: 0.0698, mean: [5670, 640], std: 35}
    - {weight: 0.0273, mean: [2030, 860], std: 226}
    - {weight: 0.0301, mean: [1400, 670], std: 196}
    - {weight: 0.0126, mean: [5470, 3100], std: 37, velocity: [-1.08, -2.45]}
    - {weight: 0.0185, mean: [140, 2400], std: 60}
    - {weight: 0.0104, mean: [1240, 5170], std: 48}
    - {weight: 0.0396, mean: [4890, 5220], std: 40}
    - {weight: 0.0047, mean: [1450, 2420], std: 32}
    - {weight: 0.0139, mean: [550, 5630], std: 21}
observation:
  mode: paper
