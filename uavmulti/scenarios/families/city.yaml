name: families/city
description: City-scale worlds — a square area of 2–6 km in 100 m cells, 300–3,000 users in 4–40 clusters (Dirichlet(1) weights, σ 20–300 m log-uniform), 30 % of the clusters moving 1–5 m/slot in any direction, 4–32 UAVs, 40–150 slots, starting at the centre, the corners or random hover points
area:
  side: 6000              # the largest area; the cell, side / cells_per_side = 100 m, is kept
  cells_per_side: 60
family:
  cells_per_side: [20, 60]
  clusters:
    count: [4, 40]
    weights: dirichlet
    std: {log_uniform: [20, 300]}
  mobility: {p_moving: 0.3, speed: [1, 5], direction: uniform}
  users: [300, 3000]
  uavs: [4, 32]
  slots: [40, 150]
  start: {center: 0.4, corners: 0.3, random: 0.3}
observation:
  mode: paper
