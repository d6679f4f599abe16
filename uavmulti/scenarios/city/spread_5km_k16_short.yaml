name: city/spread_5km_k16_short
description: >-
  5 km × 5 km, 2,000 users in 24 clusters (σ 20–300 m, log-uniform; Dirichlet(1) weights), 16 UAVs spread on a 4 × 4 grid 1 km apart, a short battery of 60 slots
area:
  side: 5000
  cells_per_side: 50
uavs:
  count: 16
  start: [[1000, 1000], [2000, 1000], [3000, 1000], [4000, 1000], [1000, 2000], [2000, 2000], [3000, 2000], [4000, 2000], [1000, 3000], [2000, 3000], [3000, 3000], [4000, 3000], [1000, 4000], [2000, 4000], [3000, 4000], [4000, 4000]]
  slots: 60
users:
  count: 2000
  clusters:
    - {weight: 0.0193, mean: [4720, 1140], std: 27}
    - {weight: 0.0177, mean: [580, 1380], std: 238}
    - {weight: 0.0057, mean: [2910, 1250], std: 122}
    - {weight: 0.0545, mean: [3890, 2130], std: 33}
    - {weight: 0.0316, mean: [2760, 2200], std: 38}
    - {weight: 0.0110, mean: [1850, 310], std: 273}
    - {weight: 0.0409, mean: [680, 2340], std: 35}
    - {weight: 0.0889, mean: [2820, 4700], std: 252}
    - {weight: 0.0332, mean: [4200, 910], std: 180}
    - {weight: 0.0268, mean: [3550, 3550], std: 200}
    - {weight: 0.0974, mean: [1420, 3120], std: 148}
    - {weight: 0.0415, mean: [3280, 1640], std: 31}
    - {weight: 0.0088, mean: [2320, 2870], std: 114}
    - {weight: 0.0134, mean: [4440, 950], std: 44}
    - {weight: 0.0241, mean: [3820, 3230], std: 35}
    - {weight: 0.0499, mean: [3800, 3800], std: 25}
    - {weight: 0.0179, mean: [4400, 4320], std: 35}
    - {weight: 0.1930, mean: [1360, 2100], std: 21}
    - {weight: 0.0266, mean: [1400, 4510], std: 98}
    - {weight: 0.0706, mean: [2150, 2470], std: 112}
    - {weight: 0.0485, mean: [2120, 1590], std: 95}
    - {weight: 0.0628, mean: [2750, 4360], std: 21}
    - {weight: 0.0042, mean: [4250, 2830], std: 75}
    - {weight: 0.0117, mean: [1520, 3360], std: 54}
observation:
  mode: paper
