name: city/downtown_5km_k16
description: >-
  5 km × 5 km in 100 m cells, 2,000 users in 24 clusters (σ 20–300 m, log-uniform; Dirichlet(1) weights), 16 UAVs from the centre, 100 slots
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
    - {weight: 0.0069, mean: [2250, 1850], std: 34}
    - {weight: 0.0587, mean: [2190, 1540], std: 35}
    - {weight: 0.0199, mean: [3930, 3010], std: 51}
    - {weight: 0.0318, mean: [2800, 2180], std: 229}
    - {weight: 0.0453, mean: [3440, 1610], std: 41}
    - {weight: 0.0495, mean: [1190, 2470], std: 96}
    - {weight: 0.0596, mean: [3610, 2730], std: 108}
    - {weight: 0.0009, mean: [2120, 2480], std: 71}
    - {weight: 0.0423, mean: [2870, 2100], std: 20}
    - {weight: 0.0294, mean: [2590, 1670], std: 77}
    - {weight: 0.0783, mean: [4440, 4850], std: 23}
    - {weight: 0.1290, mean: [3600, 1610], std: 93}
    - {weight: 0.0637, mean: [3820, 4700], std: 222}
    - {weight: 0.0208, mean: [870, 4650], std: 21}
    - {weight: 0.0078, mean: [1450, 3320], std: 75}
    - {weight: 0.0255, mean: [160, 3000], std: 76}
    - {weight: 0.0129, mean: [2810, 4370], std: 241}
    - {weight: 0.0433, mean: [4620, 3880], std: 113}
    - {weight: 0.0168, mean: [2720, 4500], std: 38}
    - {weight: 0.0488, mean: [4010, 750], std: 106}
    - {weight: 0.1434, mean: [3780, 430], std: 103}
    - {weight: 0.0220, mean: [3120, 1640], std: 118}
    - {weight: 0.0409, mean: [3310, 720], std: 43}
    - {weight: 0.0025, mean: [500, 2760], std: 37}
observation:
  mode: team
