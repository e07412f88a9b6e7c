name: 12-twin-bore
description: >
  twin-bore layout, generator seed 1012 (rows=17, cols=83, bore_cells=3, pillar_cells=3, segments=3, bend_cells=0, cross_every=1, dead_ends=2, adit_cells=8)
world:
  map: maps/12-twin-bore.map
  cell_size_m: 2.0
  victims: [[9, 54], [11, 4], [11, 75], [12, 57]]
fleet:
  - {id: uav1, start: [4, 1]}
  - {id: uav2, start: [4, 2]}
  - {id: uav3, start: [5, 1]}
  - {id: uav4, start: [5, 2]}
  - {id: uav5, start: [4, 3]}
  - {id: uav6, start: [5, 3]}
  - {id: uav7, start: [6, 1]}
sensor: {range_cells: 1, sectors: 72}
planner: {seed: 0}
limits: {max_steps: 3000}
