name: maze-3
description: >
  Paper Table 1, map 3 analogue: one UAV, one victim, a 37x37 maze of two-cell corridors whose
  passages are often narrowed to a single cell (no loops, many dead-end rooms).
world:
  map: ../maps/maze-3.map
  cell_size_m: 2.0
  victims: [[13, 26]]
fleet:
  - {id: uav1, start: [1, 1]}
sensor: {range_cells: 1, sectors: 72}
planner: {algorithm: gwo-iql, seed: 0}
limits: {max_steps: 3000}
