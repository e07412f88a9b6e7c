name: 21-twin-bore
description: >
  twin-bore layout, generator seed 1021 (rows=18, cols=58, bore_cells=1, pillar_cells=4, segments=5, bend_cells=2, cross_every=2, dead_ends=1, adit_cells=3)
world:
  map: maps/21-twin-bore.map
  cell_size_m: 2.0
  victims: [[4, 18], [8, 18], [8, 20]]
fleet:
  - {id: uav1, start: [7, 2]}
  - {id: uav2, start: [7, 3]}
sensor: {range_cells: 1, sectors: 72}
planner: {seed: 0}
limits: {max_steps: 3000}
