name: paper_wide/small_var_k4
description: Paper Table II — stationary users, smaller variance (the paper's 10 read as σ = 10 m), K = 4
users:
  clusters:
    - {weight: 0.25, mean: [300, 200], std: 10}
    - {weight: 0.25, mean: [800, 400], std: 10}
    - {weight: 0.25, mean: [200, 600], std: 10}
    - {weight: 0.25, mean: [500, 800], std: 10}
