name: 08-metro
description: >
  metro layout, generator seed 1008 (rows=46, cols=42, stations=5, station_cells=10, tunnel_cells=2, extra_links=0, sidings=1)
world:
  map: maps/08-metro.map
  cell_size_m: 2.0
  victims: [[17, 34], [19, 15], [20, 31], [36, 33], [39, 9], [39, 11]]
fleet:
  - {id: uav1, start: [16, 6]}
  - {id: uav2, start: [16, 7]}
  - {id: uav3, start: [17, 6]}
sensor: {range_cells: 1, sectors: 72}
planner: {seed: 0}
limits: {max_steps: 3000}
