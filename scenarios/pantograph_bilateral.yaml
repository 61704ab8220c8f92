# Planar bilateral teleoperation with two pantographs (thesis ch. 4's
# functions carried to task space, ch. 5's mechanism): a master pantograph
# the operator's hand holds by its tip, and a slave pantograph whose tip
# meets a wall in the plane. Four joint nodes: the motors of each.
#
# Functions (docs/control.md, "Two pantographs"): the tip differences
#   ε_x− = x_m(θ_m) − x_s(θ_s),  ε_y− = y_m(θ_m) − y_s(θ_s)   (position, SMC)
# and the task-space force sums
#   ε_Fx+ = F_mx + F_sx,  ε_Fy+ = F_my + F_sy,  F = J⁻ᵀ τ̂     (force)
# from the joints' RFOB torques. Their rows of T are the tips' Jacobian
# rows, [J_m,x  −J_s,x], [J_m,y  −J_s,y], [J_m,x  J_s,x], [J_m,y  J_s,y],
# rebuilt every tick; a = J⁻¹ (v − J̇ q̇).
#
# Both pantographs start at the dexterous centre, tip (0, −69.172) mm
# (θ1 = θ5 = 61.736°). The hand draws a 5 mm circle at 0.5 Hz from there
# through the bottom of the 20 × 20 mm square, centre (0, −74.172) mm; the
# slave's wall is the line y = −75 mm (the face of the model's wall geom),
# so the lower part of every turn presses the wall, up to 4.17 mm past it
# in the hand's intent.
#
# The joints' parameters are pantograph_xy_tracking's (see there): the
# motors' rotor inertia as armature, the nominal inertia the closed chain's
# at each motor at the centre, K_t = 0.02 N·m/A.
name: pantograph_bilateral
duration_s: 6.0
period_s: 0.001      # 10 MuJoCo steps of 0.1 ms per period
plant_substeps: 10
settle_s: 0.5
plant:
  engine: mujoco
  mechanisms:
    - name: master
      model: ../models/pantograph.xml
      workspace: {x_min_m: -0.010, x_max_m: 0.010, y_min_m: -0.07917185750503863,
                  y_max_m: -0.05917185750503863}
      operator:
        stiffness_N_per_m: 200.0
        damping_Ns_per_m: 5.0
        # x_h = r sin ωt,  y_h = c_y − r + r cos ωt
        intent_x: {type: sine, offset_m: 0.0, amplitude_m: 0.005, omega_rad_s: 3.141592653589793}
        intent_y: {type: sine, offset_m: -0.07417185750503863, amplitude_m: 0.005,
                   omega_rad_s: 3.141592653589793, phase_rad: 1.5707963267948966}
    - name: slave
      model: ../models/pantograph.xml
      workspace: {x_min_m: -0.010, x_max_m: 0.010, y_min_m: -0.07917185750503863,
                  y_max_m: -0.05917185750503863}
      wall: {stiffness_N_per_m: 2000.0, damping_Ns_per_m: 10.0, x_m: 0.0, y_m: -0.075,
             normal_x: 0.0, normal_y: 1.0}
manipulators:
  - id: master1
    role: master
    mechanism: master
    joint: revolute
    actuator: motor1
    mass_kg: 6.5e-7                    # armature (kg·m²)
    force_constant_N_per_A: 0.02       # N·m/A
    viscous_friction_Ns_per_m: 1.0e-5  # joint damping, N·m·s/rad
    current_limit_A: 2.0
    initial_position_m: 1.0774964670   # 61.736° (rad)
    workspace_min_m: 0.5
    workspace_max_m: 1.6
    nominal: {mass_kg: 7.779e-5}       # closed-chain inertia at motor 1 (kg·m²)
    observer: {velocity_cutoff_rad_s: 2000, dob_cutoff_rad_s: 500, rfob_cutoff_rad_s: 500}
  - id: master2
    role: master
    mechanism: master
    joint: revolute
    actuator: motor2
    mass_kg: 6.5e-7
    force_constant_N_per_A: 0.02
    viscous_friction_Ns_per_m: 1.0e-5
    current_limit_A: 2.0
    initial_position_m: 1.0774964670
    workspace_min_m: 0.5
    workspace_max_m: 1.6
    nominal: {mass_kg: 7.637e-5}       # closed-chain inertia at motor 2 (kg·m²)
    observer: {velocity_cutoff_rad_s: 2000, dob_cutoff_rad_s: 500, rfob_cutoff_rad_s: 500}
  - id: slave1
    role: slave
    mechanism: slave
    joint: revolute
    actuator: motor1
    mass_kg: 6.5e-7
    force_constant_N_per_A: 0.02
    viscous_friction_Ns_per_m: 1.0e-5
    current_limit_A: 2.0
    initial_position_m: 1.0774964670
    workspace_min_m: 0.5
    workspace_max_m: 1.6
    nominal: {mass_kg: 7.779e-5}
    observer: {velocity_cutoff_rad_s: 2000, dob_cutoff_rad_s: 500, rfob_cutoff_rad_s: 500}
  - id: slave2
    role: slave
    mechanism: slave
    joint: revolute
    actuator: motor2
    mass_kg: 6.5e-7
    force_constant_N_per_A: 0.02
    viscous_friction_Ns_per_m: 1.0e-5
    current_limit_A: 2.0
    initial_position_m: 1.0774964670
    workspace_min_m: 0.5
    workspace_max_m: 1.6
    nominal: {mass_kg: 7.637e-5}
    observer: {velocity_cutoff_rad_s: 2000, dob_cutoff_rad_s: 500, rfob_cutoff_rad_s: 500}
functions:
  - name: tip_x_difference
    kind: position
    maps: [{type: pantograph_tip, axis: x, joints: [master1, master2]},
           {type: pantograph_tip, axis: x, joints: [slave1, slave2], coefficient: -1.0}]
    controller: {type: smc, C: 100.0, D: 200.0, limit: 100.0}
  - name: tip_y_difference
    kind: position
    maps: [{type: pantograph_tip, axis: y, joints: [master1, master2]},
           {type: pantograph_tip, axis: y, joints: [slave1, slave2], coefficient: -1.0}]
    controller: {type: smc, C: 100.0, D: 200.0, limit: 100.0}
  - name: tip_x_force_sum
    kind: force
    maps: [{type: pantograph_tip, axis: x, joints: [master1, master2]},
           {type: pantograph_tip, axis: x, joints: [slave1, slave2]}]
    controller: {type: force, Kf: 20.0, limit: 100.0}
  - name: tip_y_force_sum
    kind: force
    maps: [{type: pantograph_tip, axis: y, joints: [master1, master2]},
           {type: pantograph_tip, axis: y, joints: [slave1, slave2]}]
    controller: {type: force, Kf: 20.0, limit: 100.0}
