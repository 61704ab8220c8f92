# A virtual spring on the pair (thesis section 3.2, "virtual spring"; an
# impedance function). The master and the slave are rigidly coupled by the
# position-difference function eps_x- = x_m - x_s (SMC). The second function
# is the sum eps+ = x_m + x_s, controlled as a virtual object:
#   M_v eps+'' + B_v eps+' + K_v (eps+ - rest) = F_m + F_s
# with F_m + F_s the RFOB estimates projected on the row. While the pair is
# coupled (x_m = x_s = x, eps+ = 2x) the operator feels a body of mass
# 2 M_v = 0.2 kg on a damper 2 B_v = 4 N s/m and a spring 2 K_v = 100 N/m,
# relaxed at x = rest / 2 = 0, plus the obstacle the slave meets.
# The operator's hand intends a 5 cm sine at 0.5 Hz. At 1 kHz with the
# DOB at 500 rad/s the node compensates about 0.77 of the arms' own inertia
# (docs/control.md, "Virtual objects"): the body felt is somewhat lighter
# than 2 M_v; at Ts = 0.1 ms it is within 2.5 %.
name: virtual_spring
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
  - name: position_difference
    kind: position
    coefficients: [1, -1]
    reference: {type: constant, value: 0.0}
    controller: {type: smc, C: 40.0, D: 100.0, limit: 1.0e4}
  - name: virtual_spring
    kind: impedance
    coefficients: [1, 1]
    controller: {type: impedance, virtual_mass_kg: 0.1, virtual_damping_Ns_per_m: 2.0,
                 virtual_stiffness_N_per_m: 50.0, rest: 0.0, limit: 1.0e4}
operator:
  manipulator: master
  stiffness_N_per_m: 200.0
  damping_Ns_per_m: 5.0
  intent: {type: sine, offset_m: 0.0, amplitude_m: 0.05, omega_rad_s: 3.1416}
environment:
  manipulator: slave
  stiffness_N_per_m: 2000.0
  damping_Ns_per_m: 10.0
  obstacle: {type: wall, offset_m: 0.03}
