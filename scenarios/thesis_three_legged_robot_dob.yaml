# Thesis section 5.6.2.1 (Fig 5-19 .. 5-21): the three-legged platform with
# the disturbance observers in robot space, one per leg in its node.
# The legs are the 3-RPS platform of models/three_legged.xml simulated by
# MuJoCo: the platform's 0.3 kg and its weight couple them (leg i feels the
# others' motion through it). Translation eps = x1 + x2 + x3 follows a 2 um
# sine; the rotations eps12 = x1 - x2 and eps13 = x1 - x3 are held at zero
# (eq. 82). Section 5.6.2's band-limited white noise (amplitude 2e-6) acts on
# every leg as a force, each leg its own seed. Table 5-3: C = 30, D = 50;
# DOB cutoff g = 500 rad/s; Ts = 0.1 ms. The function-space counterpart is
# thesis_three_legged_function_dob.yaml; thesis_three_legged.yaml keeps the
# uncoupled legs of the RK4 plant.
name: thesis_three_legged_robot_dob
duration_s: 10.0
period_s: 0.0001   # section 5.6.2: sampling time 0.1 ms
plant_substeps: 1  # one MuJoCo step of 0.1 ms per period
settle_s: 1.0      # the drives start at zero current: the platform sags 0.2 mm
                   # until the DOBs take up its weight (about 0.3 s);
                   # `teleop_plot DIR --from 1` shows the 2 um motion
observer_space: robot
plant:
  engine: mujoco
  kind: platform
  model: ../models/three_legged.xml
manipulators:
  - id: leg1
    role: slave
    actuator: leg1
    # The drive's moving part reflected on the slide (kg); the leg's own
    # 0.644 kg (the chapter-4 arm's mass, as the thesis gives none) and the
    # platform are in the model.
    mass_kg: 0.001
    force_constant_N_per_A: 2.92
    viscous_friction_Ns_per_m: 0.1
    current_limit_A: 10.0
    # What the node believes: the leg alone, the platform a disturbance.
    nominal: {mass_kg: 0.645, force_constant_N_per_A: 2.92, viscous_friction_Ns_per_m: 0.1}
    observer: {velocity_cutoff_rad_s: 2000, dob_cutoff_rad_s: 500, rfob_cutoff_rad_s: 500}
  - id: leg2
    role: slave
    actuator: leg2
    mass_kg: 0.001
    force_constant_N_per_A: 2.92
    viscous_friction_Ns_per_m: 0.1
    current_limit_A: 10.0
    nominal: {mass_kg: 0.645, force_constant_N_per_A: 2.92, viscous_friction_Ns_per_m: 0.1}
    observer: {velocity_cutoff_rad_s: 2000, dob_cutoff_rad_s: 500, rfob_cutoff_rad_s: 500}
  - id: leg3
    role: slave
    actuator: leg3
    mass_kg: 0.001
    force_constant_N_per_A: 2.92
    viscous_friction_Ns_per_m: 0.1
    current_limit_A: 10.0
    nominal: {mass_kg: 0.645, force_constant_N_per_A: 2.92, viscous_friction_Ns_per_m: 0.1}
    observer: {velocity_cutoff_rad_s: 2000, dob_cutoff_rad_s: 500, rfob_cutoff_rad_s: 500}
hand:
  - {on: leg1, force: {type: noise, amplitude: 2.0e-6, bandwidth_hz: 100, seed: 1}}
  - {on: leg2, force: {type: noise, amplitude: 2.0e-6, bandwidth_hz: 100, seed: 2}}
  - {on: leg3, force: {type: noise, amplitude: 2.0e-6, bandwidth_hz: 100, seed: 3}}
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
