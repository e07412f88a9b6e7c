name: drill-forged-traffic
description: >
  Drill: the quickstart tunnel while another local socket sends forged MAVLink claiming the vehicles' system ids (swarmctl/drill/forger.py).
world:
  map: ../maps/quickstart.map
  cell_size_m: 2.0
  victims: [[9, 33], [2, 20]]
fleet:
  - {id: uav1, start: [1, 1]}
  - {id: uav2, start: [10, 1]}
sensor: {range_cells: 1, sectors: 72}
flight: {altitude_m: 1.5, speed_mps: 2.0, arrival_tolerance_m: 0.3, setpoint_rate_hz: 20}
planner: {algorithm: gwo-iql, seed: 0}
limits: {max_steps: 1000}
