name: paper/large_var_k4
description: Paper Table I — stationary users, larger variance (σ² = 100 m², read literally), K = 4
users:
  clusters:
    - {weight: 0.25, mean: [500, 800], variance: 100}
    - {weight: 0.25, mean: [800, 0], variance: 100}
    - {weight: 0.25, mean: [800, 400], variance: 100}
    - {weight: 0.25, mean: [850, 900], variance: 100}
