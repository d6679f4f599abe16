name: paper/mobile_k4
description: Paper Table III — cluster means move 1 m per slot at π/4, σ² = 100 m² (read literally), K = 4
users:
  clusters:
    - {weight: 0.25, mean: [300, 200], variance: 100}
    - {weight: 0.25, mean: [800, 400], variance: 100}
    - {weight: 0.25, mean: [200, 600], variance: 100}
    - {weight: 0.25, mean: [500, 800], variance: 100}
  mobility:
    speed: 1.0
    direction: 0.7853981634
