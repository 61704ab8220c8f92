<!--
  The thesis's three-legged platform (Elitaş 2007, §5.6, fig. 5-18): a 3-RPS
  parallel platform. A fixed equilateral triangular base, a leg at each of
  its corners, a moving equilateral triangular platform on the legs' tops.
  Each leg is a passive revolute joint at the base (R), an actuated
  prismatic joint along the leg (P) and a spherical joint at the platform
  (S). The thesis gives no dimensions or masses for it: those below are the
  project's choice.

  Frame: world z up, gravity −z (9.81 m/s²), the origin at the base's
  centre, the base corners in the plane z = 0. Base and platform have the
  same circumradius R = 50 mm; leg i's corner is at angle φ_i from +x,
  φ1 = 90°, φ2 = 210°, φ3 = 330°:
    B1 = (0, 50, 0) mm,  B2 = (−43.30127, −25, 0) mm,  B3 = (43.30127, −25, 0) mm.
  At qpos0 every leg is vertical and L = 100 mm long, and the platform is
  horizontal with its corners above the base's, P_i = B_i + (0, 0, 100) mm,
  its centre at (0, 0, 100) mm.

  Joints (qpos of each is 0 at the assembly):
    tilt_i  (hinge at B_i): leg i's body frame is the world's turned by φ_i
            about z: local x radial (outward), y tangent to the base's
            circumcircle (counterclockwise), z up. The hinge axis is local
            +y, so the leg tilts in its radial plane; a positive angle (rad)
            moves its top outward.
    slide_i (slide along the leg, local +z): the leg's extension from
            100 mm (m), positive longer.
    platform_free: the platform is a free body, world-aligned at qpos0 with
            its frame at its centre (qpos0 = 0, 0, 0.1, 1, 0, 0, 0).
  Three equalities `top1..3` (connect) are the spherical joints: the point
  100 mm up leg i's sliding part (anchor in its frame) held on the platform's
  corner P_i. A free platform with three connects rather than the platform
  as a child of leg 1 (a ball joint and two connects): every leg meets the
  platform the same way, and each leg's attachment point is its connect's
  anchor. The nested form closed its loops as well (0.84 nm held, 1.29 nm
  in the sweep below) at 15 % less cost per step.

  Actuators leg1..3: a motor on slide_i with gear 1, so ctrl is the force
  along the leg in N, positive extending it.

  Masses:
    leg i's sliding part (slider_i) 0.644 kg: the thesis gives no leg mass,
        so the chapter-4 arm is used (0.644 kg, 2.92 N/A), as
        scenarios/thesis_three_legged.yaml does. A rod of r = 4 mm from 20
        to 100 mm up the leg (its centre of mass 60 mm above the hinge),
        inertia from the geom.
    leg i's lower tube (tube_i) 20 g: a light guide, r = 6 mm, 0 to 50 mm.
    platform 0.3 kg: an aluminium plate of this triangle (side 86.6 mm)
        10 mm thick weighs 88 g; 0.3 kg stands for the plate with its three
        spherical joints and a small payload, so that the platform's weight
        (0.98 N a leg) is a visible share beside each leg's own 6.3 N. Its
        inertia is the triangular plate's about its centroid (side a =
        R√3, thickness h = 10 mm): I_x = I_y = m (a²/24 + h²/12) =
        9.625e-5 kg·m², I_z = m a²/12 = 1.875e-4 kg·m².
  The base is fixed to the ground and carries no dynamics. Joint damping,
  friction and armature are 0 here: the plant sets them per leg
  (MujocoPlatformPlant, from MujocoLeg). Self-collision is off everywhere
  (contype = conaffinity = 0).

  Integration: RK4 at 0.1 ms. The connects are soft constraints (see
  models/pantograph.xml for how solref and solimp set the gap). Measured on
  this model, the largest gap of the three connects over 0.5 s held by each
  leg's static share of the weight, and over 2 s of the legs following 1 mm
  sinusoids at 1, 1.5 and 2 Hz (phases 0, 1, 2 rad) under a 2e4 N/m PD:
    solref 0.0005 1, solimp 0.9 0.95 0.001:   held 117 nm, sweep 120 nm
    solref 0.001 1,  solimp 0.999 0.999 0.001: held 4.2 nm, sweep 5.2 nm
    solref 0.0005 1, solimp 0.999 0.999 0.001: held 1.05 nm, sweep 1.31 nm
    solref 0.0002 1, solimp 0.999 0.999 0.001: held 0.17 nm, sweep 0.21 nm
  The third is used, the pantograph's: τ = 0.5 ms is 5 timesteps (MuJoCo's
  floor is 2) and leaves a factor of about 750 to the 1 µm closure bar
  (tests/unit/test_mujoco_platform.cpp: held 1.05 nm, its sweep with phases
  0 1.34 nm, a step of the PD's references to 1 mm 20 nm).
-->
<mujoco model="three_legged">
  <compiler angle="degree" inertiafromgeom="auto"/>
  <option timestep="1e-4" integrator="RK4" gravity="0 0 -9.81"/>

  <default>
    <joint limited="false" damping="0" frictionloss="0" armature="0"/>
    <geom contype="0" conaffinity="0" rgba="0.7 0.7 0.75 1"/>
  </default>

  <worldbody>
    <!-- the base triangle, 5 mm below the hinges -->
    <geom name="base_12" type="capsule" size="0.003" mass="0"
          fromto="0 0.05 -0.005 -0.04330127018922193 -0.025 -0.005"/>
    <geom name="base_23" type="capsule" size="0.003" mass="0"
          fromto="-0.04330127018922193 -0.025 -0.005 0.04330127018922193 -0.025 -0.005"/>
    <geom name="base_31" type="capsule" size="0.003" mass="0"
          fromto="0.04330127018922193 -0.025 -0.005 0 0.05 -0.005"/>

    <!-- leg 1 at φ1 = 90° -->
    <body name="tube1" pos="0 0.05 0" euler="0 0 90">
      <joint name="tilt1" type="hinge" axis="0 1 0"/>
      <geom name="tube1" type="cylinder" fromto="0 0 0 0 0 0.05" size="0.006" mass="0.02"/>
      <body name="slider1">
        <joint name="slide1" type="slide" axis="0 0 1"/>
        <geom name="rod1" type="cylinder" fromto="0 0 0.02 0 0 0.1" size="0.004" mass="0.644"/>
      </body>
    </body>

    <!-- leg 2 at φ2 = 210° -->
    <body name="tube2" pos="-0.04330127018922193 -0.025 0" euler="0 0 210">
      <joint name="tilt2" type="hinge" axis="0 1 0"/>
      <geom name="tube2" type="cylinder" fromto="0 0 0 0 0 0.05" size="0.006" mass="0.02"/>
      <body name="slider2">
        <joint name="slide2" type="slide" axis="0 0 1"/>
        <geom name="rod2" type="cylinder" fromto="0 0 0.02 0 0 0.1" size="0.004" mass="0.644"/>
      </body>
    </body>

    <!-- leg 3 at φ3 = 330° -->
    <body name="tube3" pos="0.04330127018922193 -0.025 0" euler="0 0 330">
      <joint name="tilt3" type="hinge" axis="0 1 0"/>
      <geom name="tube3" type="cylinder" fromto="0 0 0 0 0 0.05" size="0.006" mass="0.02"/>
      <body name="slider3">
        <joint name="slide3" type="slide" axis="0 0 1"/>
        <geom name="rod3" type="cylinder" fromto="0 0 0.02 0 0 0.1" size="0.004" mass="0.644"/>
      </body>
    </body>

    <!-- the platform: its frame and centre of mass at its centre; the
         explicit inertial makes the edge geoms massless -->
    <body name="platform" pos="0 0 0.1">
      <freejoint name="platform_free"/>
      <inertial pos="0 0 0" mass="0.3" diaginertia="9.625e-5 9.625e-5 1.875e-4"/>
      <site name="platform_centre" size="0.001"/>
      <geom name="edge_12" type="capsule" size="0.003"
            fromto="0 0.05 0 -0.04330127018922193 -0.025 0"/>
      <geom name="edge_23" type="capsule" size="0.003"
            fromto="-0.04330127018922193 -0.025 0 0.04330127018922193 -0.025 0"/>
      <geom name="edge_31" type="capsule" size="0.003"
            fromto="0.04330127018922193 -0.025 0 0 0.05 0"/>
    </body>
  </worldbody>

  <equality>
    <connect name="top1" body1="slider1" body2="platform" anchor="0 0 0.1"
             solref="0.0005 1" solimp="0.999 0.999 0.001"/>
    <connect name="top2" body1="slider2" body2="platform" anchor="0 0 0.1"
             solref="0.0005 1" solimp="0.999 0.999 0.001"/>
    <connect name="top3" body1="slider3" body2="platform" anchor="0 0 0.1"
             solref="0.0005 1" solimp="0.999 0.999 0.001"/>
  </equality>

  <actuator>
    <motor name="leg1" joint="slide1" gear="1"/>
    <motor name="leg2" joint="slide2" gear="1"/>
    <motor name="leg3" joint="slide3" gear="1"/>
  </actuator>
</mujoco>
