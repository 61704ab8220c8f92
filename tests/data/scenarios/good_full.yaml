# Every key of schema v1 given explicitly (test_scenario checks each value).
name: full_example
duration_s: 2.5
period_s: 0.001
plant_substeps: 4
settle_s: 0.5
manipulators:
  - id: master
    role: master
    mass_kg: 0.2
    force_constant_N_per_A: 1.0
    viscous_friction_Ns_per_m: 0.5
    coulomb_friction_N: 0.1
    current_limit_A: 50.0
    initial_position_m: 0.01
    encoder_resolution_m: 1.0e-6
    nominal: {mass_kg: 0.25, force_constant_N_per_A: 1.1,
              viscous_friction_Ns_per_m: 0.4, coulomb_friction_N: 0.05}
    observer: {velocity_cutoff_rad_s: 800, dob_cutoff_rad_s: 600,
               rfob_cutoff_rad_s: 400}
  - id: slave
    role: slave
    mass_kg: 0.3
    force_constant_N_per_A: 1.5
    viscous_friction_Ns_per_m: 0.6
    coulomb_friction_N: 0.0
    current_limit_A: 40
    initial_position_m: -0.02
    encoder_resolution_m: 0
    nominal:
      mass_kg: 0.35
      force_constant_N_per_A: 1.4
      viscous_friction_Ns_per_m: 0.7
      coulomb_friction_N: 0.01
    observer:
      velocity_cutoff_rad_s: 1000
      dob_cutoff_rad_s: 700
      rfob_cutoff_rad_s: 300
functions:
  - name: position_difference
    kind: position
    coefficients: [1, -1]
    reference: {type: ramp, offset: 0.001, rate_per_s: 0.002, at_s: 0.5, until_s: 1.5}
    controller: {type: smc_discrete, C: 40.0, D: 100.0, Ku: 0.5, limit: 5000}
  - name: force_sum
    kind: force
    coefficients: [1, 1]
    reference: {type: step, value: 1.5, at_s: 1.0, initial: -0.5}
    controller: {type: force, Kf: 5.0, limit: 1.0e4}
operator:
  manipulator: master
  stiffness_N_per_m: 200.0
  damping_Ns_per_m: 5.0
  intent: {type: sine, offset_m: 0.01, amplitude_m: 0.05, omega_rad_s: 1.0472, phase_rad: 0.25}
environment:
  manipulator: slave
  stiffness_N_per_m: 2000.0
  damping_Ns_per_m: 10.0
  obstacle: {type: sine, offset_m: 0.02, amplitude_m: 0.01, omega_rad_s: 1.0, phase_rad: -0.5}
