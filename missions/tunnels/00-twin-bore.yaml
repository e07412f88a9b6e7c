name: 00-twin-bore
description: >
  twin-bore layout, generator seed 1000 (rows=24, cols=77, bore_cells=1, pillar_cells=4, segments=7, bend_cells=5, cross_every=1, dead_ends=1, adit_cells=4)
world:
  map: maps/00-twin-bore.map
  cell_size_m: 2.0
  victims: [[11, 37], [14, 18], [14, 43]]
fleet:
  - {id: uav1, start: [10, 2]}
  - {id: uav2, start: [10, 3]}
sensor: {range_cells: 1, sectors: 72}
planner: {seed: 0}
limits: {max_steps: 3000}
