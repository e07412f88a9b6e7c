name: 28-mine
description: >
  mine layout, generator seed 1028 (rows=36, cols=47, pillar_cells=4, entry_cells=1, collapsed_fraction=0.22, unmined_fraction=0.14, drift_cells=4)
world:
  map: maps/28-mine.map
  cell_size_m: 2.0
  victims: [[21, 15], [26, 16], [32, 38]]
fleet:
  - {id: uav1, start: [16, 1]}
  - {id: uav2, start: [16, 2]}
sensor: {range_cells: 1, sectors: 72}
planner: {seed: 0}
limits: {max_steps: 3000}
