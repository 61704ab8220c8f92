# default.yaml with the disturbance observers in function space
# (observer_space: function, thesis §5.6.2 carried to bilateral control):
# one DOB per function on its virtual plant in the coordinator. With the
# nodes' cutoff (500 rad/s) on both rows the run equals default.yaml's to
# rounding (docs/control.md derives why: the observer is linear and T is
# constant). What function space adds is a cutoff per function: the force
# sum's common mode x_m + x_s is observed at 2000 rad/s while the position
# difference keeps 500 rad/s (at 2000 rad/s, g·Ts = 2, its loop breaks up:
# 17 mm of error over 60 s). Measured over 60 s: force error 1.21 % of the peak
# contact force against default.yaml's 1.50 %, position error 0.026 % as
# default's.
name: bilateral_function_dob
observer_space: function
duration_s: 60.0
period_s: 0.001
plant_substeps: 10
settle_s: 2.0
manipulators:
  - id: master
    role: master
    mass_kg: 0.2
    force_constant_N_per_A: 1.0
    viscous_friction_Ns_per_m: 0.5
    coulomb_friction_N: 0.0
    current_limit_A: 50.0
    initial_position_m: 0.0
    # In SAFE the drive shorts its windings: K_t^2 / R = 1^2 / 0.2 ohm
    # (chosen) = 5 N s/m of damping instead of coasting.
    brake_damping_Ns_per_m: 5.0
    nominal: {mass_kg: 0.2, force_constant_N_per_A: 1.0,
              viscous_friction_Ns_per_m: 0.5, coulomb_friction_N: 0.0}
    observer: {velocity_cutoff_rad_s: 500, dob_cutoff_rad_s: 500, rfob_cutoff_rad_s: 500}
  - id: slave
    role: slave
    mass_kg: 0.2
    force_constant_N_per_A: 1.0
    viscous_friction_Ns_per_m: 0.5
    coulomb_friction_N: 0.0
    current_limit_A: 50.0
    initial_position_m: 0.0
    brake_damping_Ns_per_m: 5.0  # as the master's
    nominal: {mass_kg: 0.2, force_constant_N_per_A: 1.0,
              viscous_friction_Ns_per_m: 0.5, coulomb_friction_N: 0.0}
    observer: {velocity_cutoff_rad_s: 500, dob_cutoff_rad_s: 500, rfob_cutoff_rad_s: 500}
functions:
  - name: position_difference
    kind: position
    coefficients: [1, -1]
    reference: {type: constant, value: 0.0}
    controller: {type: smc, C: 40.0, D: 100.0, limit: 1.0e4}
  - name: force_sum
    kind: force
    coefficients: [1, 1]
    reference: {type: constant, value: 0.0}
    dob_cutoff_rad_s: 2000   # the position difference keeps its legs' 500 rad/s
    controller: {type: force, Kf: 5.0, limit: 1.0e4}
operator:
  manipulator: master
  stiffness_N_per_m: 200.0
  damping_Ns_per_m: 5.0
  intent: {type: sine, offset_m: 0.0, amplitude_m: 0.05, omega_rad_s: 1.0472}
environment:
  manipulator: slave
  stiffness_N_per_m: 2000.0
  damping_Ns_per_m: 10.0
  obstacle: {type: sine, offset_m: 0.02, amplitude_m: 0.01, omega_rad_s: 1.0}
