name: paper_wide/large_var_k4
description: Paper Table I — stationary users, larger variance (the paper's 100 read as σ = 100 m), K = 4
users:
  clusters:
    - {weight: 0.25, mean: [500, 800], std: 100}
    - {weight: 0.25, mean: [800, 0], std: 100}
    - {weight: 0.25, mean: [800, 400], std: 100}
    - {weight: 0.25, mean: [850, 900], std: 100}
