name: 11-metro
description: >
  metro layout, generator seed 1011 (rows=44, cols=44, stations=4, station_cells=8, tunnel_cells=1, extra_links=0, sidings=3)
world:
  map: maps/11-metro.map
  cell_size_m: 2.0
  victims: [[13, 15], [13, 36], [15, 27], [15, 37], [16, 32], [16, 36], [16, 38], [19, 15]]
fleet:
  - {id: uav1, start: [25, 4]}
  - {id: uav2, start: [25, 5]}
  - {id: uav3, start: [26, 4]}
  - {id: uav4, start: [26, 5]}
  - {id: uav5, start: [25, 6]}
  - {id: uav6, start: [26, 6]}
sensor: {range_cells: 1, sectors: 72}
planner: {seed: 0}
limits: {max_steps: 3000}
