name: 14-metro
description: >
  metro layout, generator seed 1014 (rows=50, cols=47, stations=5, station_cells=8, tunnel_cells=2, extra_links=2, sidings=1)
world:
  map: maps/14-metro.map
  cell_size_m: 2.0
  victims: [[15, 20], [26, 36], [44, 38]]
fleet:
  - {id: uav1, start: [37, 1]}
  - {id: uav2, start: [37, 2]}
sensor: {range_cells: 1, sectors: 72}
planner: {seed: 0}
limits: {max_steps: 3000}
