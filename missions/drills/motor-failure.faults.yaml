# UAV 3 (system 3) loses a motor mid-search: it falls and disarms.
faults:
  - {kind: motor_failure, vehicle: 3, at_s: 40}
