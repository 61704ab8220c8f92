# Thesis section 4.4.3, simulation 2: bilateral sliding-mode control with
# the sinusoidal obstacle, different operator and environment impedances (table 4-5).
name: thesis_smc_sim2
duration_s: 60.0
# Table 4-6's C = 30, D = 1000 make Kd = C + D = 1030 1/s: with a one-period
# delay and the observers' lag this is unstable at 1 ms, so the loop runs at
# 0.1 ms (the period the thesis uses for its three-legged platform, 5.6.2).
period_s: 0.0001
plant_substeps: 2
settle_s: 2.0
manipulators:
  - id: master
    role: master
    # Table 4-2's arm (J = 16.9e-3 kg m^2, K_F = 11e-3 N m/A) at the tip of
    # table 3-1's 0.162 m arm through its 43:1 gearhead: J / r^2 = 0.644 kg,
    # 43 K_F / r = 2.92 N/A; the conversion and why J is not multiplied by
    # 43^2 are in docs/control.md, "Thesis values in SI units". Friction is
    # not given: a small viscous term is chosen, modelled by the node.
    mass_kg: 0.644
    force_constant_N_per_A: 2.92
    viscous_friction_Ns_per_m: 0.1
    coulomb_friction_N: 0.0
    current_limit_A: 10.0
    initial_position_m: 0.0
    nominal: {mass_kg: 0.644, force_constant_N_per_A: 2.92,
              viscous_friction_Ns_per_m: 0.1, coulomb_friction_N: 0.0}
    # Table 3-1: DOB cutoff 500 Hz = 3141.6 rad/s; the velocity filter and
    # the RFOB use the same cutoff (the thesis gives no separate values).
    observer: {velocity_cutoff_rad_s: 3141.6, dob_cutoff_rad_s: 3141.6, rfob_cutoff_rad_s: 3141.6}
  - id: slave
    role: slave
    # As the master (table 4-2's arm at the tip).
    mass_kg: 0.644
    force_constant_N_per_A: 2.92
    viscous_friction_Ns_per_m: 0.1
    coulomb_friction_N: 0.0
    current_limit_A: 10.0
    initial_position_m: 0.0
    nominal: {mass_kg: 0.644, force_constant_N_per_A: 2.92,
              viscous_friction_Ns_per_m: 0.1, coulomb_friction_N: 0.0}
    # Table 3-1: DOB cutoff 500 Hz = 3141.6 rad/s; the velocity filter and
    # the RFOB use the same cutoff (the thesis gives no separate values).
    observer: {velocity_cutoff_rad_s: 3141.6, dob_cutoff_rad_s: 3141.6, rfob_cutoff_rad_s: 3141.6}
functions:
  - name: position_difference
    kind: position
    coefficients: [1, -1]
    reference: {type: constant, value: 0.0}
    # Table 4-6: C = 30, D = 1000. Its Ku = 1e-6 belongs to the thesis's
    # discrete SMC in motor units; this scenario uses the continuous law
    # (DESIGN.md §2), see docs/control.md for the smc_discrete type.
    controller: {type: smc, C: 30.0, D: 1000.0, limit: 1.0e4}
  - name: force_sum
    kind: force
    coefficients: [1, 1]
    reference: {type: constant, value: 0.0}
    # Not given in table 4-6 (chosen): with the x1000 impedances the common
    # mode behaves as a 2/Kf = 0.4 kg virtual mass between hand and obstacle.
    controller: {type: force, Kf: 5.0, limit: 1.0e4}
operator:
  manipulator: master
  # Table 4-5 gives C and D in N/m and Ns/m, but the thesis's positions are
  # on a millimetre scale (its fig. 4-17 shows them at a 1000 limit), so the
  # values are read per millimetre: x1000 for SI.
  stiffness_N_per_m: 155.5
  damping_Ns_per_m: 11.1
  # The thesis drives the master with i_h = 1e-4 sin(pi/3 t); here the hand
  # follows an intended 5 cm sine at the same pi/3 rad/s.
  intent: {type: sine, offset_m: 0.0, amplitude_m: 0.05, omega_rad_s: 1.0471975511965976}
environment:
  manipulator: slave
  stiffness_N_per_m: 176.58
  damping_Ns_per_m: 34.76
  # The thesis does not give the sinusoidal obstacle's parameters: a surface
  # 2 cm ahead moving +-1 cm at 1 rad/s is chosen, so the slave goes in and
  # out of contact on every stroke.
  obstacle: {type: sine, offset_m: 0.02, amplitude_m: 0.01, omega_rad_s: 1.0}
