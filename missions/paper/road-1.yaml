name: road-1
description: >
  Paper Table 2, map 1 analogue: four UAVs, four victims, a 64x64 street grid (two-cell
  streets) with courtyards and debris-closed street segments.
world:
  map: ../maps/road-1.map
  cell_size_m: 2.0
  victims: [[53, 56], [61, 33], [36, 58], [21, 40]]
fleet:
  - {id: uav1, start: [1, 1]}
  - {id: uav2, start: [1, 2]}
  - {id: uav3, start: [2, 1]}
  - {id: uav4, start: [2, 2]}
sensor: {range_cells: 1, sectors: 72}
planner: {algorithm: gwo-iql, seed: 0}
limits: {max_steps: 5000}
