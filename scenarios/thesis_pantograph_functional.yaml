# Thesis §5.5.2, function-based control of the pantograph one axis at a
# time, as the thesis did (its step 1: "only x reference or y reference can
# be given at the same time"): the tip's x steps by 5 mm at 0.2 s while its
# y holds at the dexterous centre. The functions are the tip's coordinates
# (kinematics.hpp's PantographTipMap, the thesis's W and Q of eq. 63–68 for
# the closed chain: the two arms' tips are one point here, MuJoCo closing
# the loop), their rows of T the rows of the tip Jacobian J(q), and
# a = J⁻¹ (v − J̇ q̇).
#
# The step asks for more than the drives give: the SMC's output is limited
# to 10 m/s² of tip acceleration, within the 2 A current limit at the
# centre. docs/control.md compares this step with the classical control
# (thesis_pantograph_classical's IK + joint PD) on the same step.
#
# The manipulators are pantograph_xy_tracking's (see there for every value).
name: thesis_pantograph_functional
duration_s: 1.0
period_s: 0.001      # 10 MuJoCo steps of 0.1 ms per period
plant_substeps: 10
settle_s: 0.0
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
  - name: tip_x
    kind: position
    maps: [{type: pantograph_tip, axis: x, joints: [motor1, motor2]}]
    reference: {type: step, initial: 0.0, value: 0.005, at_s: 0.2}
    controller: {type: smc, C: 100.0, D: 200.0, limit: 10.0}
  - name: tip_y
    kind: position
    maps: [{type: pantograph_tip, axis: y, joints: [motor1, motor2]}]
    reference: {type: constant, value: -0.06917185750503863}
    controller: {type: smc, C: 100.0, D: 200.0, limit: 10.0}
