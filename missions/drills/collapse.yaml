name: drill-collapse
description: >
  A 180 m twin-bore tunnel with narrow (4 m) bores: at 60 s the second cross-passage caves in,
  at 150 s debris closes the south bore east of it; the fleet must route around both.
  Three UAVs from the west portal, three victims.
world:
  map: ../maps/tunnel-collapse.map
  cell_size_m: 2.0
  victims: [[7, 80], [4, 55], [1, 45]]
  hazards:
    - {kind: collapse, at_s: 60,
       cells: [[3, 34], [3, 35], [4, 34], [4, 35], [5, 34], [5, 35]]}
    - {kind: collapse, at_s: 150, cells: [[1, 62], [2, 62]]}
  gps_denied: true
fleet:
  - {id: uav1, start: [1, 1]}
  - {id: uav2, start: [2, 2]}
  - {id: uav3, start: [6, 1]}
sensor: {range_cells: 1, sectors: 72}
planner: {algorithm: gwo-iql, seed: 0}
limits: {max_steps: 3000}
