name: road-3
description: >
  Paper Table 2, map 3 analogue: two UAVs, three victims, a 56x56 grid of one-cell alleys with
  courtyards and debris.
world:
  map: ../maps/road-3.map
  cell_size_m: 2.0
  victims: [[51, 42], [39, 54], [26, 49]]
fleet:
  - {id: uav1, start: [1, 1]}
  - {id: uav2, start: [1, 2]}
sensor: {range_cells: 1, sectors: 72}
planner: {algorithm: gwo-iql, seed: 0}
limits: {max_steps: 5000}
