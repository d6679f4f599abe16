name: city/drawn_5km_k16
description: >-
  5 km × 5 km, 2,000 users in 24 clusters, 16 UAVs from the centre, 100 slots; the clusters as families/city draws them (Dirichlet(1) weights, σ 20–300 m log-uniform, means uniform in the area), drawn once with family seed 0
area:
  side: 5000
  cells_per_side: 50
uavs:
  count: 16
  start: center
  slots: 100
users:
  count: 2000
  clusters:
    - {weight: 0.0061, mean: [3260, 2040], std: 60}
    - {weight: 0.0019, mean: [190, 4530], std: 295}
    - {weight: 0.0601, mean: [4510, 3790], std: 121}
    - {weight: 0.0037, mean: [4730, 3980], std: 45}
    - {weight: 0.0623, mean: [2910, 170], std: 118}
    - {weight: 0.0032, mean: [3650, 2660], std: 70}
    - {weight: 0.0249, mean: [4080, 1170], std: 26}
    - {weight: 0.0680, mean: [1330, 240], std: 169}
    - {weight: 0.0407, mean: [1930, 4450], std: 35}
    - {weight: 0.0109, mean: [4590, 1130], std: 109}
    - {weight: 0.0942, mean: [1360, 3970], std: 27}
    - {weight: 0.0064, mean: [1420, 3470], std: 31}
    - {weight: 0.0267, mean: [1620, 310], std: 21}
    - {weight: 0.0876, mean: [3640, 1090], std: 137}
    - {weight: 0.0266, mean: [3360, 3600], std: 47}
    - {weight: 0.0532, mean: [3820, 2860], std: 26}
    - {weight: 0.0282, mean: [1430, 2560], std: 40}
    - {weight: 0.0695, mean: [4660, 120], std: 35}
    - {weight: 0.0332, mean: [60, 3820], std: 49}
    - {weight: 0.1775, mean: [2170, 4300], std: 57}
    - {weight: 0.0283, mean: [990, 390], std: 49}
    - {weight: 0.0600, mean: [1010, 4520], std: 43}
    - {weight: 0.0233, mean: [4960, 80], std: 118}
    - {weight: 0.0035, mean: [1760, 3960], std: 47}
observation:
  mode: team
