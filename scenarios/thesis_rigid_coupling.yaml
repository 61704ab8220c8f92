# Thesis section 3.2.3 (table 3-1): rigid coupling. A 10 cm reference on the
# common mode eps_x+ = x_m + x_s, with the difference eps_x- = x_m - x_s left
# free (an inertia-manipulation force function with no external force): each
# arm settles at half the command, 5 cm.
name: thesis_rigid_coupling
duration_s: 5.0
period_s: 0.001   # table 3-1 sampling time
plant_substeps: 10
settle_s: 2.0
manipulators:
  - id: motor_1
    role: master
    # Table 3-1 gives motor data (22.1 W, 132 mNm, 0.162 m arm) but no
    # inertia; the chapter-4 arm is used: 0.644 kg and 2.92 N/A at the tip.
    mass_kg: 0.644
    force_constant_N_per_A: 2.92
    viscous_friction_Ns_per_m: 0.1
    current_limit_A: 10.0
    nominal: {mass_kg: 0.644, force_constant_N_per_A: 2.92, viscous_friction_Ns_per_m: 0.1}
    # Table 3-1's DOB cutoff is 500 Hz = 3141.6 rad/s; at Ts = 1 ms that
    # leaves the discrete filter nothing to filter (g Ts = 3.1), so the DOB
    # uses 500 rad/s (g Ts = 0.5), the rule of docs/control.md ("Thesis
    # values in SI units"). Velocity and RFOB cutoffs chosen.
    observer: {velocity_cutoff_rad_s: 1000, dob_cutoff_rad_s: 500, rfob_cutoff_rad_s: 500}
  - id: motor_2
    role: slave
    mass_kg: 0.644
    force_constant_N_per_A: 2.92
    viscous_friction_Ns_per_m: 0.1
    current_limit_A: 10.0
    nominal: {mass_kg: 0.644, force_constant_N_per_A: 2.92, viscous_friction_Ns_per_m: 0.1}
    observer: {velocity_cutoff_rad_s: 1000, dob_cutoff_rad_s: 500, rfob_cutoff_rad_s: 500}
functions:
  - name: rigid_coupling
    kind: position
    coefficients: [1, 1]
    reference: {type: step, initial: 0.0, value: 0.1, at_s: 0.0}
    # Table 3-1's P = 15, D = 0.3 are in motor units; chosen: poles at
    # -30 and -50 1/s (C = 30, D = 50), settling well inside 2 s.
    controller: {type: smc, C: 30.0, D: 50.0, limit: 1.0e3}
  - name: inertia_manipulation
    kind: force
    coefficients: [1, -1]
    reference: {type: constant, value: 0.0}
    controller: {type: force, Kf: 1.5, limit: 1.0e3}   # table 3-1 force gain
