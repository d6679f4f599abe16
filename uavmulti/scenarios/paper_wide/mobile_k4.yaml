name: paper_wide/mobile_k4
description: Paper Table III — cluster means move 1 m per slot at π/4, the paper's 100 read as σ = 100 m, K = 4
users:
  clusters:
    - {weight: 0.25, mean: [300, 200], std: 100}
    - {weight: 0.25, mean: [800, 400], std: 100}
    - {weight: 0.25, mean: [200, 600], std: 100}
    - {weight: 0.25, mean: [500, 800], std: 100}
  mobility:
    speed: 1.0
    direction: 0.7853981634
