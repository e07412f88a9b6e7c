name: maze-1
description: >
  Paper Table 1, map 1 analogue: one UAV, one victim, a 31x31 maze with one-cell corridors,
  long winding passages and a few loops (the easiest maze).
world:
  map: ../maps/maze-1.map
  cell_size_m: 2.0
  victims: [[27, 27]]
fleet:
  - {id: uav1, start: [1, 1]}
sensor: {range_cells: 1, sectors: 72}
planner: {algorithm: gwo-iql, seed: 0}
limits: {max_steps: 3000}
