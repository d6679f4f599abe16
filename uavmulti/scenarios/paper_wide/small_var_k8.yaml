name: paper_wide/small_var_k8
description: K = 8, stationary, the paper's 10 read as σ = 10 m
# The paper gives no K = 8 parameters. The means are the six distinct means of Tables I and II
# plus (600, 650) and (150, 900), placed in the two largest empty regions; equal weights.
users:
  clusters:
    - {weight: 0.125, mean: [500, 800], std: 10}
    - {weight: 0.125, mean: [800, 0], std: 10}
    - {weight: 0.125, mean: [800, 400], std: 10}
    - {weight: 0.125, mean: [850, 900], std: 10}
    - {weight: 0.125, mean: [300, 200], std: 10}
    - {weight: 0.125, mean: [200, 600], std: 10}
    - {weight: 0.125, mean: [600, 650], std: 10}
    - {weight: 0.125, mean: [150, 900], std: 10}
