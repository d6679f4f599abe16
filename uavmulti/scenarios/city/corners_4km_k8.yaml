name: city/corners_4km_k8
description: >-
  4 km × 4 km, 1,200 users in 16 clusters (σ 20–300 m, log-uniform; Dirichlet(1) weights), 8 UAVs two per corner, 45 slots: most users are out of every UAV's sight at the start
area:
  side: 4000
  cells_per_side: 40
uavs:
  count: 8
  start: [[0, 0], [0, 0], [4000, 0], [4000, 0], [4000, 4000], [4000, 4000], [0, 4000], [0, 4000]]
  slots: 45
users:
  count: 1200
  clusters:
    - {weight: 0.0967, mean: [3830, 2220], std: 289}
    - {weight: 0.2243, mean: [1770, 3100], std: 114}
    - {weight: 0.0756, mean: [2060, 140], std: 214}
    - {weight: 0.0121, mean: [260, 3680], std: 300}
    - {weight: 0.0020, mean: [1740, 2350], std: 21}
    - {weight: 0.0323, mean: [1350, 1660], std: 155}
    - {weight: 0.0024, mean: [530, 2760], std: 222}
    - {weight: 0.0207, mean: [2930, 3860], std: 82}
    - {weight: 0.0167, mean: [1680, 1440], std: 236}
    - {weight: 0.0806, mean: [2950, 1990], std: 27}
    - {weight: 0.0010, mean: [2040, 2800], std: 149}
    - {weight: 0.1585, mean: [120, 2130], std: 33}
    - {weight: 0.0714, mean: [2260, 1580], std: 69}
    - {weight: 0.0242, mean: [780, 3310], std: 80}
    - {weight: 0.0212, mean: [3370, 820], std: 59}
    - {weight: 0.1603, mean: [450, 410], std: 195}
observation:
  mode: team
