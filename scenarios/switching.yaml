# Function sets switched while running (thesis section 3.2.4): the same pair
# under three tasks, one after the other.
#   bilateral  (t < 9 s)   position_difference x_m - x_s = 0 (SMC) and
#                          force_sum F_m + F_s = 0 (force control): the
#                          operator feels the slave's environment.
#   heavy      (9 s on)    position_difference and carry = x_m + x_s as a
#                          virtual body (impedance, M_v = 0.5 kg, B_v = 2 N s/m,
#                          K_v = 0): the pair, still coupled, moves as a
#                          body of 2 M_v = 1 kg under the operator's hand.
#   fixture    (when the slave's RFOB reads below -1 N: pressing into the
#                          obstacle) position_difference and a virtual spring
#                          on the sum row (K_v = 200 N/m, rest 0.04 m): a
#                          haptic fixture that holds the pair off the wall.
# Each switch is bumpless and the accelerations are blended over 20 ms.
# The hand intends a 5 cm sine at pi/3 rad/s (a 6 s cycle); the obstacle is
# a wall at 2 cm, touched from 0.4 s to 2.6 s of each cycle: heavy begins
# after the second touch, and the third one (near 12.4 s) brings the fixture.
name: switching
duration_s: 18.0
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
  - name: force_sum
    kind: force
    coefficients: [1, 1]
    reference: {type: constant, value: 0.0}
    controller: {type: force, Kf: 5.0, limit: 1.0e4}
  - name: carry
    kind: impedance
    coefficients: [1, 1]
    controller: {type: impedance, virtual_mass_kg: 0.5, virtual_damping_Ns_per_m: 2.0,
                 limit: 1.0e4}
  - name: fixture
    kind: impedance
    coefficients: [1, 1]
    controller: {type: impedance, virtual_mass_kg: 0.1, virtual_damping_Ns_per_m: 4.0,
                 virtual_stiffness_N_per_m: 200.0, rest: 0.04, limit: 1.0e4}
phases:
  - name: bilateral
    functions: [position_difference, force_sum]
  - name: heavy
    at_s: 9.0
    functions: [position_difference, carry]
    ramp_s: 0.02
  - name: fixture
    when: {signal: fhat_slave, below: -1.0}
    functions: [position_difference, fixture]
    ramp_s: 0.02
operator:
  manipulator: master
  stiffness_N_per_m: 200.0
  damping_Ns_per_m: 5.0
  intent: {type: sine, offset_m: 0.0, amplitude_m: 0.05, omega_rad_s: 1.0472}
environment:
  manipulator: slave
  stiffness_N_per_m: 2000.0
  damping_Ns_per_m: 10.0
  obstacle: {type: wall, offset_m: 0.02}
