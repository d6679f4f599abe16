name: paper_wide/mobile_k8
description: K = 8, means move 1 m/slot at π/4, the paper's 100 read as σ = 100 m
# The paper gives no K = 8 parameters. The means are the six distinct means of Tables I and II
# plus (600, 650) and (150, 900), placed in the two largest empty regions; equal weights.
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
  mobility:
    speed: 1.0
    direction: 0.7853981634
