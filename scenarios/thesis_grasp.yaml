# Thesis section 3.2.3, second part (table 3-1, Fig 3-8): two arms grasp a
# load with 1.5 N, while rigid coupling holds where the load is.
#
# Geometry (mirrored mounts, the reading this project uses for two arms
# facing each other on one axis):
#   motor_1 at the world origin, pointing +:  w_1 = x_1
#   motor_2 at 0.1 m, pointing -:             w_2 = 0.1 - x_2
# so x_1 + x_2 = 0.1 - (w_2 - w_1) grows as the arms close (the squeeze
# coordinate), and x_1 - x_2 = w_1 + w_2 - 0.1 = 2 (midpoint - 0.05) is
# where the pair, and a load held between them, is.
# The load is 9 cm wide, centred at 0.05 m: each arm starts 5 mm from its
# face (touched at x_i = 0.005 m).
#
# Functions:
#   grasp           force, (F_1 + F_2) / 2 = -1.5 N: both RFOBs read the
#                   load pushing back, -1.5 N each ("the force -1.5 N
#                   because forces are considered as action and reaction").
#                   Table 3-1's force gain K_f = 1.5.
#   rigid_coupling  position, x_1 - x_2 = 0: the load stays centred.
name: thesis_grasp
duration_s: 3.0
period_s: 0.001   # table 3-1 sampling time
plant_substeps: 10
settle_s: 1.5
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
    # leaves the discrete filter nothing to filter (g Ts = 3.1), so the
    # observers use 500 rad/s (chosen), as thesis_position_control does.
    observer: {velocity_cutoff_rad_s: 500, dob_cutoff_rad_s: 500, rfob_cutoff_rad_s: 500}
    mount: {origin_m: 0.0, direction: 1}
  - id: motor_2
    role: slave
    mass_kg: 0.644
    force_constant_N_per_A: 2.92
    viscous_friction_Ns_per_m: 0.1
    current_limit_A: 10.0
    nominal: {mass_kg: 0.644, force_constant_N_per_A: 2.92, viscous_friction_Ns_per_m: 0.1}
    observer: {velocity_cutoff_rad_s: 500, dob_cutoff_rad_s: 500, rfob_cutoff_rad_s: 500}
    mount: {origin_m: 0.1, direction: -1}
functions:
  - name: grasp
    kind: force
    coefficients: [0.5, 0.5]
    reference: {type: constant, value: -1.5}
    # K_f = 1.5 (table 3-1). The limit bounds the closing acceleration
    # before contact (chosen), so the arms meet the load at about 7 cm/s.
    controller: {type: force, Kf: 1.5, limit: 0.5}
  - name: rigid_coupling
    kind: position
    coefficients: [1, -1]
    reference: {type: constant, value: 0.0}
    # Table 3-1's P = 15, D = 0.3 are in motor units; chosen: C = 30, D = 50
    # (poles at -30 and -50 1/s), as in thesis_rigid_coupling.
    controller: {type: smc, C: 30.0, D: 50.0, limit: 1.0e3}
# A 50 g object, soft enough to see the squeeze (1.5 N presses each face
# 0.75 mm), with contact damping (chosen).
load:
  mass_kg: 0.05
  width_m: 0.09
  stiffness_N_per_m: 2000.0
  damping_Ns_per_m: 30.0
  initial_position_m: 0.05
