name: maze-2
description: >
  Paper Table 1, map 2 analogue: one UAV, one victim, a 33x33 perfect-ish maze grown from
  random cells: many short dead ends to back out of, victim deep in a side branch.
world:
  map: ../maps/maze-2.map
  cell_size_m: 2.0
  victims: [[17, 31]]
fleet:
  - {id: uav1, start: [1, 1]}
sensor: {range_cells: 1, sectors: 72}
planner: {algorithm: gwo-iql, seed: 0}
limits: {max_steps: 3000}
