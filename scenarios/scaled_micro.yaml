# Scaled teleoperation for micromanipulation (thesis section 4.2): position
# scale alpha = 0.1 and force scale beta = 10 as two function rows,
#   position  alpha x_m - x_s = 0    coefficients [0.1, -1]  (SMC)
#   force     F_m + beta F_s  = 0    coefficients [1, 10]    (force control)
# The slave moves a tenth of the master's motion, and the operator feels ten
# times the force the slave meets. The hand intends a 5 cm sine; the slave
# (5 mm) presses into a soft obstacle at 3 mm. summary.json judges the pair
# against the scaled relations: the position error is (0.1 x_m - x_s)/0.1 in
# master units, the force error (f_op + 10 f_env)/10 in environment units.
name: scaled_micro
duration_s: 20.0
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
    nominal: {mass_kg: 0.2, force_constant_N_per_A: 1.0,
              viscous_friction_Ns_per_m: 0.5, coulomb_friction_N: 0.0}
    observer: {velocity_cutoff_rad_s: 500, dob_cutoff_rad_s: 500, rfob_cutoff_rad_s: 500}
functions:
  - name: scaled_position
    kind: position
    coefficients: [0.1, -1]
    reference: {type: constant, value: 0.0}
    controller: {type: smc, C: 40.0, D: 100.0, limit: 1.0e4}
  - name: scaled_force
    kind: force
    coefficients: [1, 10]
    reference: {type: constant, value: 0.0}
    # Kf = 4: under the scaled position relation the force row moves as
    # eps_f'' = x_m'' + 10 x_s'' = 2 x_m'' and its error is eps_f'' / Kf, so
    # the operator feels an extra mass of 2 / Kf = 0.5 kg.
    controller: {type: force, Kf: 4.0, limit: 1.0e4}
operator:
  manipulator: master
  stiffness_N_per_m: 200.0
  damping_Ns_per_m: 5.0
  intent: {type: sine, offset_m: 0.0, amplitude_m: 0.05, omega_rad_s: 1.0472}
environment:
  manipulator: slave
  stiffness_N_per_m: 500.0
  damping_Ns_per_m: 2.0
  obstacle: {type: wall, offset_m: 0.003}
