# Thesis section 5.6 (table 5-3): the three-legged platform in function
# space. Translation eps = x1 + x2 + x3 follows a 2 um sine (section 5.6.2);
# the rotations eps12 = x1 - x2 and eps13 = x1 - x3 are held at zero (eq. 82).
# The legs are 1-DOF prismatic actuators; the thesis gives no leg mass, so
# the chapter-4 arm (0.644 kg, 2.92 N/A) is used. Its band-limited noise
# disturbance is not modelled. No operator or environment: the functions
# are driven by their references alone. The uncoupled reference for
# thesis_three_legged_robot_dob.yaml and thesis_three_legged_function_dob.yaml,
# which run the legs as the 3-RPS platform on MuJoCo with noise.
name: thesis_three_legged
duration_s: 10.0
period_s: 0.0001   # section 5.6.2: sampling time 0.1 ms
plant_substeps: 1
settle_s: 1.0
manipulators:
  - id: leg1
    role: slave
    mass_kg: 0.644
    force_constant_N_per_A: 2.92
    viscous_friction_Ns_per_m: 0.1
    current_limit_A: 10.0
    nominal: {mass_kg: 0.644, force_constant_N_per_A: 2.92, viscous_friction_Ns_per_m: 0.1}
    # Section 5.6.2: DOB cutoff g = 500 rad/s.
    observer: {velocity_cutoff_rad_s: 2000, dob_cutoff_rad_s: 500, rfob_cutoff_rad_s: 500}
  - id: leg2
    role: slave
    mass_kg: 0.644
    force_constant_N_per_A: 2.92
    viscous_friction_Ns_per_m: 0.1
    current_limit_A: 10.0
    nominal: {mass_kg: 0.644, force_constant_N_per_A: 2.92, viscous_friction_Ns_per_m: 0.1}
    # Section 5.6.2: DOB cutoff g = 500 rad/s.
    observer: {velocity_cutoff_rad_s: 2000, dob_cutoff_rad_s: 500, rfob_cutoff_rad_s: 500}
  - id: leg3
    role: slave
    mass_kg: 0.644
    force_constant_N_per_A: 2.92
    viscous_friction_Ns_per_m: 0.1
    current_limit_A: 10.0
    nominal: {mass_kg: 0.644, force_constant_N_per_A: 2.92, viscous_friction_Ns_per_m: 0.1}
    # Section 5.6.2: DOB cutoff g = 500 rad/s.
    observer: {velocity_cutoff_rad_s: 2000, dob_cutoff_rad_s: 500, rfob_cutoff_rad_s: 500}
functions:
  - name: translation
    kind: position
    coefficients: [1, 1, 1]
    reference: {type: sine, offset: 0.0, amplitude: 2.0e-6, omega_rad_s: 1.0}
    controller: {type: smc, C: 30.0, D: 50.0, limit: 1.0e3}   # table 5-3
  - name: rotation_12
    kind: position
    coefficients: [1, -1, 0]
    reference: {type: constant, value: 0.0}
    controller: {type: smc, C: 30.0, D: 50.0, limit: 1.0e3}
  - name: rotation_13
    kind: position
    coefficients: [1, 0, -1]
    reference: {type: constant, value: 0.0}
    controller: {type: smc, C: 30.0, D: 50.0, limit: 1.0e3}
