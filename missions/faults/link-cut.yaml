# UAV 2 loses its link for 15 simulated seconds: the controller marks it lost, then rejoins it.
faults:
  - {kind: link_cut, vehicle: 2, from_s: 30, to_s: 45}
