# Thesis section 4.4.1 (table 4-2): position control of eps_x- = x_m - x_s.
# The master is moved by the operator alone; the slave follows it. In
# function space: row 1 controls the position difference, row 2 lets the
# master move as a free virtual mass along the operator's force (the thesis
# gives the master's input directly), T = [[1, -1], [1, 0]].
name: thesis_position_control
duration_s: 30.0
period_s: 0.001
plant_substeps: 10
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
    # At 1 ms the observers use 500 rad/s (chosen; 500 Hz would leave no
    # filtering of the velocity at this period).
    observer: {velocity_cutoff_rad_s: 500.0, dob_cutoff_rad_s: 500.0, rfob_cutoff_rad_s: 500.0}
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
    # At 1 ms the observers use 500 rad/s (chosen; 500 Hz would leave no
    # filtering of the velocity at this period).
    observer: {velocity_cutoff_rad_s: 500.0, dob_cutoff_rad_s: 500.0, rfob_cutoff_rad_s: 500.0}
functions:
  - name: position_difference
    kind: position
    coefficients: [1, -1]
    reference: {type: constant, value: 0.0}
    # Table 4-2's Kp = 13.7728 A/rad and Kd = 0.0599 A s/rad, converted to
    # acceleration gains by N K_F / J = 27.988 (rad/s^2)/A (docs/control.md,
    # "Thesis values in SI units"): Kp = 385.48 1/s^2, Kd = 1.6765 1/s, a
    # 19.6 rad/s loop damped at 0.043.
    controller: {type: pd, Kp: 385.48, Kd: 1.6765, limit: 1.0e4}
  - name: master_free
    kind: force
    coefficients: [1, 0]
    reference: {type: constant, value: 0.0}
    # The master accelerates along the operator's force as a 1/Kf = 0.5 kg mass.
    controller: {type: force, Kf: 2.0, limit: 1.0e4}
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
