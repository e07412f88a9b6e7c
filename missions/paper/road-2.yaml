name: road-2
description: >
  Paper Table 2, map 2 analogue: four UAVs, five victims, a 72x72 grid of one-cell alleys
  between blocks of many sizes, one street segment in five closed by debris.
world:
  map: ../maps/road-2.map
  cell_size_m: 2.0
  victims: [[60, 60], [45, 66], [62, 26], [40, 36], [13, 60]]
fleet:
  - {id: uav1, start: [1, 1]}
  - {id: uav2, start: [1, 2]}
  - {id: uav3, start: [1, 3]}
  - {id: uav4, start: [2, 1]}
sensor: {range_cells: 1, sectors: 72}
planner: {algorithm: gwo-iql, seed: 0}
limits: {max_steps: 5000}
