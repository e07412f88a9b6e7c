name: 24-twin-bore
description: >
  twin-bore layout, generator seed 1024 (rows=25, cols=65, bore_cells=2, pillar_cells=3, segments=3, bend_cells=5, cross_every=1, dead_ends=3, adit_cells=8)
world:
  map: maps/24-twin-bore.map
  cell_size_m: 2.0
  victims: [[5, 11], [11, 12], [13, 32], [14, 23], [17, 60]]
fleet:
  - {id: uav1, start: [9, 1]}
  - {id: uav2, start: [9, 2]}
  - {id: uav3, start: [10, 1]}
  - {id: uav4, start: [10, 2]}
  - {id: uav5, start: [9, 3]}
sensor: {range_cells: 1, sectors: 72}
planner: {seed: 0}
limits: {max_steps: 3000}
