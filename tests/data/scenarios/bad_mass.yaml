# manipulators[1].mass_kg is negative (line 14); test_scenario expects that line.
name: bad_mass
duration_s: 1.0
period_s: 0.001
manipulators:
  - id: master
    role: master
    mass_kg: 0.2
    force_constant_N_per_A: 1.0
    current_limit_A: 50.0
  - id: slave
    role: slave
    force_constant_N_per_A: 1.0
    mass_kg: -0.2
    current_limit_A: 50.0
functions:
  - name: position_difference
    kind: position
    coefficients: [1, -1]
    controller: {type: smc, C: 40.0, D: 100.0}
  - name: force_sum
    kind: force
    coefficients: [1, 1]
    controller: {type: force, Kf: 5.0}
