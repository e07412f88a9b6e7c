name: 15-twin-bore
description: >
  twin-bore layout, generator seed 1015 (rows=18, cols=77, bore_cells=2, pillar_cells=4, segments=4, bend_cells=1, cross_every=2, dead_ends=2, adit_cells=3)
world:
  map: maps/15-twin-bore.map
  cell_size_m: 2.0
  victims: [[4, 56], [5, 23], [5, 28], [6, 17], [11, 18], [12, 7]]
fleet:
  - {id: uav1, start: [5, 1]}
  - {id: uav2, start: [5, 2]}
  - {id: uav3, start: [6, 1]}
sensor: {range_cells: 1, sectors: 72}
planner: {seed: 0}
limits: {max_steps: 3000}
