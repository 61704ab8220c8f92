# default.yaml with the thesis's 500 Hz observers (2*pi*500 = 3141.6 rad/s
# for the DOB, the RFOB and the velocity filter, which the thesis gives no
# value of its own: docs/thesis.md) under a 0.1 ms inner loop: the nodes and
# the plant step ten times per 1 ms coordinator tick. At 1 ms alone such an
# observer is g*Ts = 3.1 (alpha = 1 - exp(-3.1) = 0.96, almost no
# filtering); at 0.1 ms it is g*Ts = 0.31. Measured over 60 s
# (tools/compare_inner_loop.py, docs/control.md "The inner loop"): position
# error 3.13 um RMS against 8.81 um at 1 ms single-rate with the same
# cutoffs and default.yaml's 21.4 um; the force error stays at 1.5 % of the
# peak contact force, as in both. Distributed, the inner loop runs in the
# nodes of local drives (each manipulator's drive below; each node
# simulates its own site, no plant_sim); over DDS plant_sim steps once per
# period and the processes refuse it.
name: bilateral_inner_loop
duration_s: 60.0
period_s: 0.001
# The nodes (velocity, DOB, RFOB, safety, current) and the plant step every
# 0.1 ms, ten times per coordinator tick, the coordinator's acceleration
# held between its ticks (docs/control.md, "The inner loop").
inner_period_s: 0.0001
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
    observer: {velocity_cutoff_rad_s: 3141.6, dob_cutoff_rad_s: 3141.6, rfob_cutoff_rad_s: 3141.6}
    drive: local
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
    observer: {velocity_cutoff_rad_s: 3141.6, dob_cutoff_rad_s: 3141.6, rfob_cutoff_rad_s: 3141.6}
    drive: local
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
