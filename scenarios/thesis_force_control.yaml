# Thesis section 4.4.2 (tables 4-3 and 4-4): force control of
# eps_F+ = F_m + F_s with the position difference held by a PD, the
# operator and environment impedances of table 4-3, and the slave pressing
# on an obstacle so that the operator feels its reaction.
name: thesis_force_control
duration_s: 30.0
# The force loop closes through the impedances' dampers (Kf (D_h + D_e) / 2
# per second on velocity); 0.1 ms keeps it well inside the sampled range.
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
    # Table 4-4's PD, Kp = 10 A/rad and Kd = 0.888999 A s/rad, converted
    # by N K_F / J = 27.988 (rad/s^2)/A (docs/control.md, "Thesis values in
    # SI units"): Kp = 279.88 1/s^2, Kd = 24.881 1/s, a 16.7 rad/s loop
    # damped at 0.74.
    controller: {type: pd, Kp: 279.88, Kd: 24.881, limit: 1.0e4}
  - name: force_sum
    kind: force
    coefficients: [1, 1]
    reference: {type: constant, value: 0.0}
    # Table 4-3's force controller, a PD on the force error (force_pd).
    # Converted as the PD above, its Kp = 100 A/N and Kd = 0.04 A s/N would
    # be Kf = 100 N K_F / (r m) = 453.4 m/(s^2 N) and Kd = 0.1814 m/(s N);
    # both limit-cycle the loop at the +-200 bound (measured: 36 mm rms
    # position error each, test_inprocess), as does Kf = 100. Replaced:
    # - Kf = 10 (a 0.2 kg virtual common mode; the force loop's
    #   Kf (D_h + D_e) / 2 = 229 rad/s stays well below the RFOB's 3141.6);
    # - Kd = 0.04 m/(s N), the printed number taken as the SI rate gain,
    #   through a 20 rad/s filter (chosen: the thesis gives none; at 50 rad/s
    #   and above the rate term limit-cycles the loop through the dampers
    #   D_h + D_e and the RFOB).
    # Table 4-4 limits the force channel to +-1 in its units; here the limit
    # is the function-space acceleration it may ask for. Table 4-4's P
    # (Kp = 2.5) is the force gain of its Fig. 4-11 variant (force control
    # on the slave's input), which this file does not model.
    controller: {type: force_pd, Kf: 10.0, Kd: 0.04, derivative_cutoff_rad_s: 20.0, limit: 200.0}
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
  # Table 4-3's environment against a fixed wall 1 cm ahead (chosen); the
  # hand's 5 cm stroke presses into it on every positive half-period.
  obstacle: {type: wall, offset_m: 0.01}
