name: city/drawn_6km_k24_moving
description: >-
  6 km × 6 km, 2,500 users in 30 clusters, a third of the clusters moving 1–5 m/slot, 24 UAVs from the centre, 90 slots; the clusters as families/city draws them (Dirichlet(1) weights, σ 20–300 m log-uniform, means uniform in the area), drawn once with family seed 0
area:
  side: 6000
  cells_per_side: 60
uavs:
  count: 24
  start: center
  slots: 90
users:
  count: 2500
  clusters:
    - {weight: 0.0042, mean: [4900, 370], std: 49}
    - {weight: 0.0013, mean: [1590, 1310], std: 57}
    - {weight: 0.0416, mean: [2310, 4320], std: 49}
    - {weight: 0.0026, mean: [5500, 3430], std: 43, velocity: [-2.47, -0.75]}
    - {weight: 0.0431, mean: [1630, 3070], std: 118, velocity: [-1.17, -1.41]}
    - {weight: 0.0022, mean: [1700, 140], std: 47}
    - {weight: 0.0172, mean: [1950, 4590], std: 35}
    - {weight: 0.0471, mean: [4370, 5160], std: 289}
    - {weight: 0.0282, mean: [4030, 470], std: 177, velocity: [-1.87, -1.52]}
    - {weight: 0.0075, mean: [4580, 5430], std: 44}
    - {weight: 0.0652, mean: [1710, 90], std: 23}
    - {weight: 0.0044, mean: [5590, 4750], std: 42}
    - {weight: 0.0185, mean: [70, 2440], std: 114}
    - {weight: 0.0606, mean: [2600, 5960], std: 111, velocity: [-0.22, 3.92]}
    - {weight: 0.0184, mean: [1180, 3990], std: 74, velocity: [1.04, 3.59]}
    - {weight: 0.0368, mean: [1210, 1820], std: 129}
    - {weight: 0.0195, mean: [5960, 3930], std: 185}
    - {weight: 0.0481, mean: [2110, 2790], std: 183, velocity: [2.89, 3.84]}
    - {weight: 0.0230, mean: [2450, 540], std: 87, velocity: [3.88, -2.06]}
    - {weight: 0.1225, mean: [5440, 4720], std: 28}
    - {weight: 0.0196, mean: [4550, 1230], std: 113}
    - {weight: 0.0415, mean: [4780, 3760], std: 125}
    - {weight: 0.0162, mean: [200, 680], std: 61}
    - {weight: 0.0025, mean: [3190, 950], std: 144}
    - {weight: 0.1107, mean: [1400, 140], std: 74, velocity: [-2.16, 0.74]}
    - {weight: 0.0102, mean: [280, 4260], std: 26}
    - {weight: 0.0386, mean: [5340, 1880], std: 97, velocity: [-3.46, -0.16]}
    - {weight: 0.0585, mean: [1360, 590], std: 261}
    - {weight: 0.0143, mean: [4770, 1540], std: 34}
    - {weight: 0.0759, mean: [4170, 1260], std: 39, velocity: [2.55, -1.47]}
observation:
  mode: team
