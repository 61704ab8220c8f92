# Thesis section 3.2.3, third part (table 3-1, Fig 3-9): the arms grasp a
# load with 1.5 N, and the grasped load is moved freely by a 1.7 N push.
#
# Geometry as in thesis_grasp.yaml (mirrored mounts):
#   motor_1 at the world origin, pointing +:  w_1 = x_1
#   motor_2 at 0.1 m, pointing -:             w_2 = 0.1 - x_2
# x_1 + x_2 grows as the arms close; x_1 - x_2 = 2 (midpoint - 0.05) is
# where the pair and the load are. The 9 cm load is centred at 0.05 m, each
# arm 5 mm from its face.
#
# Functions:
#   grasp        force, (F_1 + F_2) / 2 = -1.5 N (each RFOB reads -1.5 N).
#   inertia      impedance on x_1 - x_2 with M_v = 1 kg, B_v = 0, K_v = 0
#                (inertia manipulation): the pair moves freely under the
#                force on that row, F_1 - F_2.
# The hand pushes the grasped load along the world axis with 1.7 N from
# 1.0 s to 1.1 s, and back with 1.7 N from 2.0 s to 2.1 s, which stops it.
# The load's push reaches the arms through its faces: F_1 - F_2 is the
# force on the row, and with the load's own mass m_L the pair's world
# midpoint X = (0.1 + x_1 - x_2) / 2 obeys m_L X'' = F_hand - (F_1 - F_2)
# and X'' = (F_1 - F_2) / (2 M_v), so the row's rate changes by
# 2 * impulse / (2 M_v + m_L) = 0.1659 m/s per push.
name: thesis_grasp_inertia
duration_s: 3.0
# Table 3-1's sampling time is 1 ms. At 1 ms the node's discrete DOB (at
# 500 rad/s) compensates only about 0.77 of the arm's own inertia
# (docs/control.md, "Virtual objects"), and the inertia row moves about
# 8 % further than its law says; at 0.1 ms (chosen) it is within 1 %.
period_s: 0.0001
plant_substeps: 10
settle_s: 0.8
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
    # The observers of the 1 ms grasp files (500 rad/s, not table 3-1's
    # 3141.6: see docs/control.md, "Thesis values in SI units"), kept at
    # 0.1 ms so that the sampling time is the one difference from them.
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
  - name: inertia
    kind: impedance
    coefficients: [1, -1]
    # The thesis gives no virtual mass; 1 kg chosen.
    controller: {type: impedance, virtual_mass_kg: 1.0, virtual_damping_Ns_per_m: 0.0,
                 limit: 1.0e3}
# A 50 g object, soft enough to see the squeeze (1.5 N presses each face
# 0.75 mm), with contact damping (chosen).
load:
  mass_kg: 0.05
  width_m: 0.09
  stiffness_N_per_m: 2000.0
  damping_Ns_per_m: 30.0
  initial_position_m: 0.05
hand:
  - {on: load, force: {type: constant, value: 1.7}, from_s: 1.0, to_s: 1.1}
  - {on: load, force: {type: constant, value: -1.7}, from_s: 2.0, to_s: 2.1}
