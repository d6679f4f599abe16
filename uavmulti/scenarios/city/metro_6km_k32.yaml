name: city/metro_6km_k32
description: >-
  6 km × 6 km, 3,000 users in 40 clusters (σ 20–300 m, log-uniform; Dirichlet(1) weights), 32 UAVs from the centre, 120 slots: the largest bundled world
area:
  side: 6000
  cells_per_side: 60
uavs:
  count: 32
  start: center
  slots: 120
users:
  count: 3000
  clusters:
    - {weight: 0.0279, mean: [2280, 2710], std: 100}
    - {weight: 0.0363, mean: [1330, 1060], std: 30}
    - {weight: 0.0019, mean: [2320, 5460], std: 24}
    - {weight: 0.0106, mean: [4480, 3040], std: 60}
    - {weight: 0.1091, mean: [3050, 5340], std: 38}
    - {weight: 0.0352, mean: [3770, 5350], std: 26}
    - {weight: 0.0412, mean: [4060, 5080], std: 104}
    - {weight: 0.0119, mean: [4710, 1760], std: 23}
    - {weight: 0.0171, mean: [4800, 4890], std: 67}
    - {weight: 0.0106, mean: [4230, 1780], std: 159}
    - {weight: 0.0396, mean: [2150, 1700], std: 97}
    - {weight: 0.0356, mean: [3620, 5710], std: 243}
    - {weight: 0.0273, mean: [4190, 1150], std: 50}
    - {weight: 0.0222, mean: [2430, 1430], std: 24}
    - {weight: 0.0105, mean: [3440, 5440], std: 58}
    - {weight: 0.0111, mean: [860, 4860], std: 247}
    - {weight: 0.0049, mean: [2740, 5350], std: 37}
    - {weight: 0.0195, mean: [5400, 5640], std: 223}
    - {weight: 0.0293, mean: [4050, 3190], std: 45}
    - {weight: 0.0479, mean: [260, 1570], std: 247}
    - {weight: 0.0392, mean: [1730, 5880], std: 181}
    - {weight: 0.0744, mean: [3410, 2390], std: 21}
    - {weight: 0.0532, mean: [2280, 590], std: 25}
    - {weight: 0.0177, mean: [2970, 4580], std: 99}
    - {weight: 0.0115, mean: [4710, 5000], std: 66}
    - {weight: 0.0232, mean: [5430, 580], std: 104}
    - {weight: 0.0118, mean: [2580, 4440], std: 195}
    - {weight: 0.0181, mean: [3210, 4290], std: 137}
    - {weight: 0.0057, mean: [240, 5590], std: 71}
    - {weight: 0.0066, mean: [1560, 2420], std: 96}
    - {weight: 0.0577, mean: [2320, 570], std: 285}
    - {weight: 0.0233, mean: [5420, 300], std: 79}
    - {weight: 0.0010, mean: [3940, 4190], std: 26}
    - {weight: 0.0057, mean: [3860, 5540], std: 296}
    - {weight: 0.0167, mean: [4760, 5660], std: 140}
    - {weight: 0.0040, mean: [3160, 3130], std: 113}
    - {weight: 0.0204, mean: [130, 980], std: 62}
    - {weight: 0.0035, mean: [4010, 5830], std: 41}
    - {weight: 0.0378, mean: [2260, 4290], std: 25}
    - {weight: 0.0188, mean: [3120, 4900], std: 28}
observation:
  mode: team
