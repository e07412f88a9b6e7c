name: 30-twin-bore
description: >
  twin-bore layout, generator seed 1030 (rows=23, cols=56, bore_cells=2, pillar_cells=3, segments=7, bend_cells=4, cross_every=2, dead_ends=1, adit_cells=6)
world:
  map: maps/30-twin-bore.map
  cell_size_m: 2.0
  victims: [[11, 20], [19, 36]]
fleet:
  - {id: uav1, start: [8, 1]}
  - {id: uav2, start: [8, 2]}
  - {id: uav3, start: [9, 1]}
  - {id: uav4, start: [9, 2]}
sensor: {range_cells: 1, sectors: 72}
planner: {seed: 0}
limits: {max_steps: 3000}
