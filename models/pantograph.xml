<!--
  The thesis's pantograph (§5.3–5.5, fig. 5-1/5-2, table 5-1): a planar
  five-bar with its motors at P1 = (−a5/2, 0) and P2 = (+a5/2, 0),
  a1 = a4 = 40 mm, a2 = a3 = 48 mm, a5 = 30 mm.

  Frame and angles: those of control/include/teleop/control/kinematics.hpp.
  World x, y span the mechanism's plane, z points out of it (right-handed),
  the origin midway between the motors. Every joint is a hinge about ±z
  whose `ref` is its angle in the body poses written below, so qpos of each
  joint is the kinematics angle itself (rad), with no offset:
    theta1 (P1, axis +z): θ1, link a1's angle from −x, positive toward −y
                          (counterclockwise);
    theta5 (P2, axis −z): θ5, link a4's angle from +x, positive toward −y
                          (clockwise);
    psi2   (P5, axis +z): ψ2, link a2 relative to link a1, counterclockwise;
    psi3   (P3, axis −z): ψ3, link a3 relative to link a4, clockwise.
  A positive motor torque (N·m, gear 1) turns its motor angle positive, so
  the torques are the generalised forces of (θ1, θ5): τ = Jᵀ F at the tip.

  Assembly (qpos0): the dexterous centre θ1 = θ5 = 61.736°, where the tip
  Jacobian is isotropic and P4 = (0, −69.172) mm (kinematics.hpp). pose()
  there gives ψ2 = ψ3 = 73.264456316426887°, P5 = (−33.941, −35.231) mm,
  P3 = (33.941, −35.231) mm, P4 = (0, −69.17185750503863) mm. Link a2 then
  points at 315.000456°, link a3 at −135.000456° from +x. The equality
  `loop` joins link a2's end to link a3's end at P4; MuJoCo fixes the
  anchor's place in link a3 from this pose, so the numbers below must stay
  consistent with pose() (the unit tests check it).

  Masses (table 5-1, "inertias of link lengths", read as M_i for link a_i):
    M1 = 26 g   link a1 (P1 → P5)     M2 = 31.9 g  link a2 (P5 → P4)
    M3 = 30.5 g link a3 (P3 → P4)     M4 = 26 g    link a4 (P2 → P3)
    M5 = 10 g   link a5, the base P1P2: fixed to the ground, it carries no
                dynamics and is kept for the record.
  The thesis gives masses only (no centres or inertias): each moving link is
  a uniform bar from joint centre to joint centre, 6 mm wide in the plane
  and 4 mm thick, its inertia computed by MuJoCo from the box geom.
  The end effector carries no mass of its own.

  Motors (table 3-1, Faulhaber 2642 012 CR): the rotor inertia appears as
  each motor joint's armature, J = 6.5e-7 kg·m² (6.5 g·cm²), taken as a
  direct drive, with no gearhead reflection. The thesis does not print this
  value: it is an estimate for a coreless motor of this frame size (26 mm ×
  42 mm), to be replaced by the datasheet's. Through table 3-1's 43:1
  gearhead the joint would see 43² J = 1.2e-3 kg·m² instead. The plant
  sets it per joint (MujocoPlant::set_armature).

  Gravity is along −z, normal to the plane: it loads the hinges, never the
  motion. Self-collision is off (every link geom has contype = conaffinity
  = 0). The tip carries a sphere (r = 1 mm, contype 2) that collides with
  nothing until the wall's conaffinity is set to 2.

  Wall (off by default): a box whose face toward the mechanism is the line
  y = −75 mm, |x| ≤ 30 mm, i.e. 5.828 mm below the assembled tip and inside
  the dexterous square (y from −79.172 to −59.172 mm). The tip sphere
  touches it when P4's y = −74 mm.

  Integration: RK4 at 0.1 ms. The loop is a soft constraint whose gap obeys
  r̈ + b ṙ + k r = (what the solver leaves out): MuJoCo drops the J̇ q̇ term of
  the anchors' relative acceleration, which opens the loop by about
  |J̇ q̇| τ² in motion (τ = solref's time constant), and the impedance d of
  solimp lets a load open it by about (1 − d)/d² τ² times the acceleration
  the load would give the open chains. Measured on this model (2 s sweep of
  the dexterous square at up to 0.12 m/s; 0.94 N on the tip held by −Jᵀ F):
    solref 0.001 1,  solimp default 0.9 0.95: sweep 329 nm, static 756 nm
    solref 0.001 1,  solimp 0.999 0.999:      sweep 301 nm, static 6.8 nm
    solref 0.0005 1, solimp 0.999 0.999:      sweep 75 nm,  static 1.7 nm
  The last is used: τ = 0.5 ms is 5 timesteps (MuJoCo's floor is 2) and
  leaves a factor of 13 to the 1 µm closure bar at this speed; the gap grows
  with the speed squared.
-->
<mujoco model="pantograph">
  <compiler angle="degree" inertiafromgeom="true"/>
  <option timestep="1e-4" integrator="RK4" gravity="0 0 -9.81"/>

  <default>
    <joint type="hinge" limited="false" damping="0" frictionloss="0"/>
    <geom contype="0" conaffinity="0" rgba="0.7 0.7 0.75 1"/>
  </default>

  <worldbody>
    <body name="base">
      <geom name="base_a5" type="box" size="0.015 0.003 0.002" mass="0.010"/>
    </body>

    <!-- chain 1: motor 1 at P1, link a1 at 180° + θ1 from +x -->
    <body name="link_a1" pos="-0.015 0 0" euler="0 0 241.736">
      <joint name="theta1" axis="0 0 1" ref="61.736" armature="6.5e-7"/>
      <geom name="bar_a1" type="box" pos="0.020 0 0" size="0.020 0.003 0.002" mass="0.026"/>
      <body name="link_a2" pos="0.040 0 0" euler="0 0 73.264456316426887">
        <joint name="psi2" axis="0 0 1" ref="73.264456316426887"/>
        <geom name="bar_a2" type="box" pos="0.024 0 0" size="0.024 0.003 0.002" mass="0.0319"/>
        <!-- the end effector at P4: massless and welded to link a2, its
             centre of mass on the tip, so xfrc_applied on it acts at P4 -->
        <body name="end_effector" pos="0.048 0 0">
          <site name="tip" size="0.0005"/>
          <geom name="tip_sphere" type="sphere" size="0.001" mass="0" contype="2"/>
        </body>
      </body>
    </body>

    <!-- chain 2: motor 2 at P2, link a4 at −θ5 from +x -->
    <body name="link_a4" pos="0.015 0 0" euler="0 0 -61.736">
      <joint name="theta5" axis="0 0 -1" ref="61.736" armature="6.5e-7"/>
      <geom name="bar_a4" type="box" pos="0.020 0 0" size="0.020 0.003 0.002" mass="0.026"/>
      <body name="link_a3" pos="0.040 0 0" euler="0 0 -73.264456316426887">
        <joint name="psi3" axis="0 0 -1" ref="73.264456316426887"/>
        <geom name="bar_a3" type="box" pos="0.024 0 0" size="0.024 0.003 0.002" mass="0.0305"/>
      </body>
    </body>

    <!-- face at y = −75 mm; contact off until conaffinity = 2 -->
    <geom name="wall" type="box" pos="0 -0.080 0" size="0.030 0.005 0.010" rgba="0.8 0.4 0.3 1"/>
  </worldbody>

  <equality>
    <connect name="loop" body1="link_a2" body2="link_a3" anchor="0.048 0 0"
             solref="0.0005 1" solimp="0.999 0.999 0.001"/>
  </equality>

  <actuator>
    <motor name="motor1" joint="theta1" gear="1"/>
    <motor name="motor2" joint="theta5" gear="1"/>
  </actuator>
</mujoco>
