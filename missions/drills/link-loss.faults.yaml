# UAV 2 (system 2) loses its link for 10 simulated seconds mid-search.
faults:
  - {kind: link_cut, vehicle: 2, from_s: 40, to_s: 50}
