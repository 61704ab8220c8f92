# The pantograph of thesis §5.3–5.5 (models/pantograph.xml, on the MuJoCo
# plant) with its tip tracking x and y at once: a 5 mm-radius circle at 1 Hz
# about the centre of the dexterous 20 × 20 mm square, (0, −69.172) mm,
# where the tip Jacobian is isotropic (θ1 = θ5 = 61.736°).
#
# The functions are the tip's coordinates, ε = ζ(θ1, θ5) (kinematics.hpp's
# PantographTipMap), so their rows of T are the rows of the tip Jacobian
# J(q), rebuilt every tick, and a = J⁻¹ (v − J̇ q̇) (docs/control.md).
#
# The manipulators are the two motor joints, read in joint units
# (docs/control.md, "The pantograph on the MuJoCo plant"): mass_kg is the
# motor joint's armature, the rotor inertia J = 6.5e-7 kg·m² of the model
# (direct drive); the links' inertia is the model's. The nominal inertia is
# what the node's DOB and command use: the closed chain's inertia seen at
# each motor at the centre (the diagonal of Sᵀ M S, M = mj_fullM at qpos0,
# S = ∂(θ1, ψ2, θ5, ψ3)/∂(θ1, θ5)). K_t = 0.02 N·m/A is an estimate for the
# Faulhaber 2642 012 CR (table 3-1 prints no torque constant).
# The pantograph is one robot: `role` is required by the process layout, so
# motor 1 runs as the master node and motor 2 as the slave node; no operator
# or environment acts on either.
name: pantograph_xy_tracking
duration_s: 3.0
period_s: 0.001      # 10 MuJoCo steps of 0.1 ms per period
plant_substeps: 10
settle_s: 0.5
plant:
  engine: mujoco
  model: ../models/pantograph.xml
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
  - name: tip_x
    kind: position
    maps: [{type: pantograph_tip, axis: x, joints: [motor1, motor2]}]
    # x = r cos ωt
    reference: {type: sine, offset: 0.0, amplitude: 0.005, omega_rad_s: 6.283185307179586,
                phase_rad: 1.5707963267948966}
    controller: {type: smc, C: 100.0, D: 200.0, limit: 100.0}
  - name: tip_y
    kind: position
    maps: [{type: pantograph_tip, axis: y, joints: [motor1, motor2]}]
    # y = c_y + r sin ωt
    reference: {type: sine, offset: -0.06917185750503863, amplitude: 0.005,
                omega_rad_s: 6.283185307179586}
    controller: {type: smc, C: 100.0, D: 200.0, limit: 100.0}
