name: 06-twin-bore
description: >
  twin-bore layout, generator seed 1006 (rows=18, cols=77, bore_cells=2, pillar_cells=4, segments=6, bend_cells=1, cross_every=1, dead_ends=2, adit_cells=4)
world:
  map: maps/06-twin-bore.map
  cell_size_m: 2.0
  victims: [[4, 49], [5, 59], [6, 21], [6, 63], [8, 38], [10, 41], [11, 58]]
fleet:
  - {id: uav1, start: [5, 1]}
  - {id: uav2, start: [5, 2]}
  - {id: uav3, start: [6, 1]}
  - {id: uav4, start: [6, 2]}
  - {id: uav5, start: [5, 3]}
  - {id: uav6, start: [6, 3]}
  - {id: uav7, start: [5, 4]}
  - {id: uav8, start: [6, 4]}
sensor: {range_cells: 1, sectors: 72}
planner: {seed: 0}
limits: {max_steps: 3000}
