# Thesis §5.5.1, classical control of the pantograph: the tip's path turned
# into motor angles by the inverse kinematics, each angle controlled by its
# own PD (table 5-2: Kp = 6, Kd = 0.3), on the tracking task of
# pantograph_xy_tracking (a 5 mm circle at 1 Hz about the dexterous centre),
# so that docs/control.md compares the two on the same task.
#
# The functions are the motor angles themselves (rows [1 0] and [0 1] of T,
# in rad), their references θ_ref = IK(p_ref(t)) with θ̇_ref = J⁻¹ ṗ_ref and
# θ̈_ref = J⁻¹ (p̈_ref − J̇ θ̇_ref) (tip_reference, docs/control.md).
#
# Table 5-2 prints the gains without units. They are read as the PD's
# current output per error, 6 A/rad and 0.3 A·s/rad (the dSPACE board's
# output to the drives' current input), which through K_t = 0.02 N·m/A and
# the closed chain's nominal inertia at motor 1 (7.779e-5 kg·m²) are
#   Kp = 6 · 0.02 / 7.779e-5 = 1542.6 1/s²,  Kd = 0.3 · 0.02 / 7.779e-5 = 77.1 1/s
# as acceleration gains of the node's DOB-linearised joint: ω = 39.3 rad/s,
# ζ = 0.98, the "no oscillation, fast rise" of fig. 5-8/5-9. The same gains
# serve motor 2 (its inertia is 1.8 % lower).
#
# The manipulators are pantograph_xy_tracking's (see there for every value).
name: thesis_pantograph_classical
duration_s: 3.0
period_s: 0.001      # 10 MuJoCo steps of 0.1 ms per period
plant_substeps: 10
settle_s: 0.5
plant:
  engine: mujoco
  mechanisms:
    - name: pantograph
      model: ../models/pantograph.xml
      # The dexterous 20 × 20 mm square about the centre: the tip's
      # workspace limit (docs/control.md) and the plot's square.
      workspace: {x_min_m: -0.010, x_max_m: 0.010, y_min_m: -0.07917185750503863,
                  y_max_m: -0.05917185750503863}
manipulators:
  - id: motor1
    role: master
    joint: revolute
    actuator: motor1
    mass_kg: 6.5e-7                    # armature (kg·m²)
    force_constant_N_per_A: 0.02       # N·m/A
    viscous_friction_Ns_per_m: 1.0e-5  # joint damping, N·m·s/rad
    coulomb_friction_N: 0.0            # friction loss, N·m
    current_limit_A: 2.0
    initial_position_m: 1.0774964670   # 61.736° (rad)
    workspace_min_m: 0.5
    workspace_max_m: 1.6
    nominal: {mass_kg: 7.779e-5}       # closed-chain inertia at motor 1 (kg·m²)
    # Ts = 1 ms: the observers at 500 rad/s (docs/control.md's rule).
    observer: {velocity_cutoff_rad_s: 2000, dob_cutoff_rad_s: 500, rfob_cutoff_rad_s: 500}
  - id: motor2
    role: slave
    joint: revolute
    actuator: motor2
    mass_kg: 6.5e-7
    force_constant_N_per_A: 0.02
    viscous_friction_Ns_per_m: 1.0e-5
    coulomb_friction_N: 0.0
    current_limit_A: 2.0
    initial_position_m: 1.0774964670
    workspace_min_m: 0.5
    workspace_max_m: 1.6
    nominal: {mass_kg: 7.637e-5}       # closed-chain inertia at motor 2 (kg·m²)
    observer: {velocity_cutoff_rad_s: 2000, dob_cutoff_rad_s: 500, rfob_cutoff_rad_s: 500}
functions:
  - name: theta1
    kind: position
    coefficients: [1.0, 0.0]
    tip_reference:
      motor: theta1
      x: {type: sine, offset: 0.0, amplitude: 0.005, omega_rad_s: 6.283185307179586,
         phase_rad: 1.5707963267948966}
      y: {type: sine, offset: -0.06917185750503863, amplitude: 0.005,
         omega_rad_s: 6.283185307179586}
    controller: {type: pd, Kp: 1542.6, Kd: 77.1, limit: 2000.0}
  - name: theta5
    kind: position
    coefficients: [0.0, 1.0]
    tip_reference:
      motor: theta5
      x: {type: sine, offset: 0.0, amplitude: 0.005, omega_rad_s: 6.283185307179586,
         phase_rad: 1.5707963267948966}
      y: {type: sine, offset: -0.06917185750503863, amplitude: 0.005,
         omega_rad_s: 6.283185307179586}
    controller: {type: pd, Kp: 1542.6, Kd: 77.1, limit: 2000.0}
