# A clutch for indexing (thesis section 4.2's scaled master/slave, and what
# every haptic master with a small workspace needs): the operator strokes
# the master up 3 cm, clutches, brings it back with the slave holding, and
# releases; the slave carries on from where it was. Two strokes.
#   engaged   position_difference x_m - x_s (SMC) and force_sum (force
#             control), as default.yaml;
#   clutch    hold_slave x_s held where the clutch found it (a position row
#             [0, 1] whose reference keeps that offset), and free_master: the
#             master as a light virtual body (impedance on [1, 0], M_v =
#             0.1 kg, B_v = 2 N s/m) that the hand moves freely;
#   released  the engaged set again, with keep_offset: position_difference
#             starts from the offset x_m - x_s has at release and keeps it
#             (indexing), so nothing jumps.
# The hand intends x_h = 1.5 cm - 1.5 cm cos(pi t / 2): up by 2 s, down by
# 4 s, and so on. Clutched while it goes down (2-4 s and 6-8 s), the slave
# climbs 3 cm per stroke and ends near 9 cm.
name: clutch
duration_s: 10.0
period_s: 0.001
plant_substeps: 10
settle_s: 0.5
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
  - name: force_sum
    kind: force
    coefficients: [1, 1]
    reference: {type: constant, value: 0.0}
    controller: {type: force, Kf: 5.0, limit: 1.0e4}
  - name: hold_slave
    kind: position
    coefficients: [0, 1]
    reference: {type: constant, value: 0.0}
    controller: {type: smc, C: 40.0, D: 100.0, limit: 1.0e4}
  - name: free_master
    kind: impedance
    coefficients: [1, 0]
    controller: {type: impedance, virtual_mass_kg: 0.1, virtual_damping_Ns_per_m: 2.0,
                 limit: 1.0e4}
phases:
  - name: engaged
    functions: [position_difference, force_sum]
  - name: clutch
    at_s: 2.0
    functions: [hold_slave, free_master]
    keep_offset: true
  - name: released
    at_s: 4.0
    functions: [position_difference, force_sum]
    keep_offset: true
  - name: clutch_2
    at_s: 6.0
    functions: [hold_slave, free_master]
    keep_offset: true
  - name: released_2
    at_s: 8.0
    functions: [position_difference, force_sum]
    keep_offset: true
operator:
  manipulator: master
  stiffness_N_per_m: 200.0
  damping_Ns_per_m: 5.0
  intent: {type: sine, offset_m: 0.015, amplitude_m: 0.015, omega_rad_s: 1.5707963267948966,
           phase_rad: -1.5707963267948966}
