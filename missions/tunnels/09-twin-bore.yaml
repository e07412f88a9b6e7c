name: 09-twin-bore
description: >
  twin-bore layout, generator seed 1009 (rows=23, cols=67, bore_cells=3, pillar_cells=3, segments=4, bend_cells=3, cross_every=1, dead_ends=3, adit_cells=4)
world:
  map: maps/09-twin-bore.map
  cell_size_m: 2.0
  victims: [[15, 9], [21, 6]]
fleet:
  - {id: uav1, start: [7, 1]}
  - {id: uav2, start: [7, 2]}
  - {id: uav3, start: [8, 1]}
  - {id: uav4, start: [8, 2]}
sensor: {range_cells: 1, sectors: 72}
planner: {seed: 0}
limits: {max_steps: 3000}
