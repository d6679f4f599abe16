name: multi/k8_four_uavs
description: 8 wide clusters (σ = 100 m), 4 UAVs from the four quadrant centres, short battery (T = 20) so that cooperation matters
uavs:
  count: 4
  start: [[250, 250], [750, 250], [250, 750], [750, 750]]
  slots: 20
users:
  clusters:
    - {weight: 0.125, mean: [500, 800], std: 100}
    - {weight: 0.125, mean: [800, 0], std: 100}
    - {weight: 0.125, mean: [800, 400], std: 100}
    - {weight: 0.125, mean: [850, 900], std: 100}
    - {weight: 0.125, mean: [300, 200], std: 100}
    - {weight: 0.125, mean: [200, 600], std: 100}
    - {weight: 0.125, mean: [600, 650], std: 100}
    - {weight: 0.125, mean: [150, 900], std: 100}
