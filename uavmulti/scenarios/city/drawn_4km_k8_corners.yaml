name: city/drawn_4km_k8_corners
description: >-
  4 km × 4 km, 1,200 users in 16 clusters, 8 UAVs two per corner, 45 slots; the clusters as families/city draws them (Dirichlet(1) weights, σ 20–300 m log-uniform, means uniform in the area), drawn once with family seed 0
area:
  side: 4000
  cells_per_side: 40
uavs:
  count: 8
  start: [[4000, 0], [4000, 4000], [0, 4000], [0, 0], [4000, 0], [4000, 4000], [0, 4000], [0, 0]]
  slots: 45
users:
  count: 1200
  clusters:
    - {weight: 0.0106, mean: [1160, 1540], std: 60}
    - {weight: 0.0033, mean: [1980, 3670], std: 233}
    - {weight: 0.1042, mean: [1420, 1090], std: 156}
    - {weight: 0.0064, mean: [2520, 1130], std: 173}
    - {weight: 0.1081, mean: [3490, 1300], std: 22}
    - {weight: 0.0056, mean: [3240, 2910], std: 84}
    - {weight: 0.0431, mean: [1120, 2690], std: 38}
    - {weight: 0.1180, mean: [340, 3050], std: 23}
    - {weight: 0.0706, mean: [2610, 1140], std: 223}
    - {weight: 0.0189, mean: [150, 3730], std: 37}
    - {weight: 0.1634, mean: [3610, 50], std: 172}
    - {weight: 0.0111, mean: [3780, 1740], std: 131}
    - {weight: 0.0463, mean: [2330, 790], std: 24}
    - {weight: 0.1519, mean: [2920, 810], std: 36}
    - {weight: 0.0462, mean: [3260, 3970], std: 140}
    - {weight: 0.0923, mean: [1060, 1410], std: 94}
observation:
  mode: team
