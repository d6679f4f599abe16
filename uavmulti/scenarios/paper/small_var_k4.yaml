name: paper/small_var_k4
description: Paper Table II — stationary users, smaller variance (σ² = 10 m², read literally), K = 4
users:
  clusters:
    - {weight: 0.25, mean: [300, 200], variance: 10}
    - {weight: 0.25, mean: [800, 400], variance: 10}
    - {weight: 0.25, mean: [200, 600], variance: 10}
    - {weight: 0.25, mean: [500, 800], variance: 10}
