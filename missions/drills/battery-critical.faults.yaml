# UAV 1 (system 1) reaches its critical battery level mid-search.
faults:
  - {kind: battery_critical, vehicle: 1, at_s: 40}
