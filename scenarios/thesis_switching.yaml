# Thesis section 3.2.4 (Fig 3-18/3-19): the three tasks of the experiment
# one after the other, switched while running, 28 s:
#   t < 10   rigid coupling + inertia manipulation: the distance between
#            the arms is held, and the pair moves freely when the hand
#            pushes it (motor_1 pushed along its +x for 0.1 s at 2 s and
#            back at 3 s, then the other way at 5 s and 6 s);
#   t = 10   inertia manipulation -> grasp: the arms close on the load and
#            squeeze it with 1.5 N, while rigid coupling keeps the load
#            where the pair was;
#   t = 20   rigid coupling -> inertia manipulation: the grasped load is
#            moved freely by hand (1.7 N for 50 ms at 22 s, and back at 23 s).
# Geometry as in thesis_grasp.yaml (mirrored mounts): w_1 = x_1 and
# w_2 = 0.1 - x_2, so x_1 + x_2 grows as the arms close and x_1 - x_2 is
# where the pair is (2 (midpoint - 0.05)). The 7 cm load is centred at
# 0.05 m, each arm 1.5 cm from its face. In the experiment a hand held the
# load between the arms until the grasp closed (it let go after 0.48 s); in
# simulation nothing moves the load before the arms touch it, so no hand
# force stands for that.
# Table 3-1: Ts = 1 ms, K_f = 1.5. At 1 ms the inertia rows move about 8 %
# further than their law says (thesis_grasp_inertia.yaml says why).
name: thesis_switching
duration_s: 28.0
period_s: 0.001
plant_substeps: 10
settle_s: 0.5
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
  - name: distance
    kind: position
    coefficients: [1, 1]
    reference: {type: constant, value: 0.0}
    # Rigid coupling on the distance between the arms. Table 3-1's P = 15,
    # D = 0.3 are in motor units; chosen: C = 30, D = 50.
    controller: {type: smc, C: 30.0, D: 50.0, limit: 1.0e3}
  - name: inertia
    kind: impedance
    coefficients: [1, -1]
    # Inertia manipulation of where the pair is: M_v = 1 kg (chosen; the
    # thesis gives none), no damping, no spring.
    controller: {type: impedance, virtual_mass_kg: 1.0, virtual_damping_Ns_per_m: 0.0,
                 limit: 1.0e3}
  - name: grasp
    kind: force
    coefficients: [0.5, 0.5]
    reference: {type: constant, value: -1.5}
    # (F_1 + F_2) / 2 = -1.5 N: each RFOB reads -1.5 N. The limit bounds the
    # closing acceleration before contact (chosen).
    controller: {type: force, Kf: 1.5, limit: 0.5}
  - name: place
    kind: position
    coefficients: [1, -1]
    reference: {type: constant, value: 0.0}
    # Rigid coupling of where the pair is, while it grasps. It comes into
    # force from where the pair is and returns to 0 at
    # safety.reengage_rate_m_per_s.
    controller: {type: smc, C: 30.0, D: 50.0, limit: 1.0e3}
phases:
  - name: free
    functions: [distance, inertia]
  - name: grasp
    at_s: 10.0
    functions: [grasp, place]
    ramp_s: 0.02
  - name: carry
    at_s: 20.0
    functions: [grasp, inertia]
    ramp_s: 0.02
hand:
  - {on: motor_1, force: {type: constant, value: 0.2}, from_s: 2.0, to_s: 2.1}
  - {on: motor_1, force: {type: constant, value: -0.2}, from_s: 3.0, to_s: 3.1}
  - {on: motor_1, force: {type: constant, value: -0.2}, from_s: 5.0, to_s: 5.1}
  - {on: motor_1, force: {type: constant, value: 0.2}, from_s: 6.0, to_s: 6.1}
  - {on: load, force: {type: constant, value: 1.7}, from_s: 22.0, to_s: 22.05}
  - {on: load, force: {type: constant, value: -1.7}, from_s: 23.0, to_s: 23.05}
# A 50 g object, soft enough to see the squeeze (1.5 N presses each face
# 0.75 mm), with contact damping (chosen).
load:
  mass_kg: 0.05
  width_m: 0.07
  stiffness_N_per_m: 2000.0
  damping_Ns_per_m: 30.0
  initial_position_m: 0.05
