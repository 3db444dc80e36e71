<!--
  sepmj vehicle: booster (stage 1), payload (stage 2) and parachute, 15 DOF.

  Frames: every body frame has x along the vehicle axis, nose forwards. At qpos0
  the stack is laid along world +x, payload ahead, with the booster CG at the
  world origin. The engine moves the whole stack to the separation state.

  The paper (Samani & Pourtakdoust) gives masses, CG positions and inertias but
  no geometry. Geometry below is ours, chosen as plausible:
    booster: cylinder D = 0.35 m, length 2.00 m, four fins 0.30 x 0.20 m at the aft
             end; CG 0.70 m aft of its forward face (paper x_cg = 0.70 m, read as
             measured from the stage's forward end).
    payload: cylinder D = 0.35 m, length 3.90 m, with a blunt elliptic nose dome
             0.60 m long; total 4.50 m; CG 1.60 m aft of its nose (x_cg = 1.60 m).
  A 2 mm gap separates the booster forward face from the payload aft face, so the
  clamped stack carries no contact; the clamp weld holds it.

  Numbers here are the paper case; sepmj.model applies a scenario's numbers
  through MjSpec. Masses and inertias are set there, since the payload body carries
  the payload less the parachute (the engine adds the stowed parachute's mass to
  it until bag ejection).
-->
<mujoco model="sepmj-vehicle">
  <default>
    <default class="stage">
      <geom contype="0" conaffinity="0" density="0" group="2" rgba="0.8 0.8 0.82 1"/>
      <default class="booster_collision">
        <geom contype="1" conaffinity="2" group="3" condim="3" rgba="0.9 0.4 0.2 0.3"/>
      </default>
      <default class="payload_collision">
        <geom contype="2" conaffinity="1" group="3" condim="3" rgba="0.2 0.4 0.9 0.3"/>
      </default>
      <site group="4" size="0.02" rgba="1 0 1 1"/>
    </default>
  </default>

  <!-- Geometry constants the model builder (sepmj.model) needs to move body frames
       when a scenario changes a CG position: the x_cg each stage's geometry is drawn
       for, the payload length and the clamped gap. -->
  <custom>
    <numeric name="booster_x_cg" data="0.70"/>
    <numeric name="payload_x_cg" data="1.60"/>
    <numeric name="payload_length" data="4.50"/>
    <numeric name="stage_gap" data="0.002"/>
  </custom>

  <worldbody>
    <!-- Stage 1. Frame origin at its CG; forward face at x = +0.70. -->
    <body name="booster" pos="0 0 0">
      <freejoint name="booster"/>
      <inertial pos="0 0 0" mass="90" diaginertia="2.8 20 21"/>
      <geom name="booster_body" class="booster_collision" type="cylinder"
            fromto="0.70 0 0  -1.30 0 0" size="0.175"/>
      <geom name="booster_fin_1" class="booster_collision" type="box"
            pos="-1.15 0 0.275" size="0.15 0.005 0.10"/>
      <geom name="booster_fin_2" class="booster_collision" type="box"
            pos="-1.15 0 -0.275" size="0.15 0.005 0.10"/>
      <geom name="booster_fin_3" class="booster_collision" type="box"
            pos="-1.15 0.275 0" size="0.15 0.10 0.005"/>
      <geom name="booster_fin_4" class="booster_collision" type="box"
            pos="-1.15 -0.275 0" size="0.15 0.10 0.005"/>
      <geom name="booster_visual" class="stage" type="cylinder"
            fromto="0.70 0 0  -1.30 0 0" size="0.175" rgba="0.85 0.45 0.2 1"/>
      <site name="booster_spring_seat" class="stage" pos="0.55 0 0"/>
      <site name="booster_nozzle" class="stage" pos="-1.30 0 0"/>
      <site name="booster_aero_ref" class="stage" pos="0.70 0 0"/>
      <site name="booster_nose" class="stage" pos="0.70 0 0"/>
    </body>

    <!-- Stage 2. Frame origin at its CG (payload and stowed parachute together);
         aft face at x = -2.90, nose tip at x = +1.60. -->
    <body name="payload" pos="3.602 0 0">
      <freejoint name="payload"/>
      <inertial pos="0 0 0" mass="220" diaginertia="10 700 703"/>
      <geom name="payload_body" class="payload_collision" type="cylinder"
            fromto="-2.90 0 0  1.00 0 0" size="0.175"/>
      <geom name="payload_dome" class="payload_collision" type="ellipsoid"
            pos="1.00 0 0" size="0.60 0.175 0.175"/>
      <geom name="payload_visual" class="stage" type="cylinder"
            fromto="-2.90 0 0  1.00 0 0" size="0.175" rgba="0.25 0.45 0.85 1"/>
      <geom name="payload_dome_visual" class="stage" type="ellipsoid"
            pos="1.00 0 0" size="0.60 0.175 0.175" rgba="0.9 0.9 0.95 1"/>
      <site name="payload_spring_seat" class="stage" pos="-2.75 0 0"/>
      <site name="payload_riser_attach" class="stage" pos="-2.90 0 0"/>
      <site name="payload_chute_stowage" class="stage" pos="-2.60 0 0"/>
      <site name="payload_aero_ref" class="stage" pos="1.60 0 0"/>
      <site name="payload_nose" class="stage" pos="1.60 0 0"/>
      <camera name="chase" mode="trackcom" pos="-6 -22 6" xyaxes="0.96 -0.26 0 0.08 0.3 0.95"/>
      <!-- Fixed side view: 80 m to starboard, world-fixed orientation, following
           the payload's CG (x downrange to the right, z up). -->
      <camera name="side" mode="trackcom" pos="-10 -80 0" xyaxes="1 0 0 0 0 1"/>
    </body>

    <!-- Parachute and bag: a 3-DOF point mass. Stowed, it rides at
         payload_chute_stowage with its mass in the payload body (sepmj.sim.engine
         moves it there before each step: no constraint to solve); bag ejection
         gives the mass back to this point mass. -->
    <body name="chute" pos="0.702 0 0">
      <joint name="chute_x" type="slide" axis="1 0 0"/>
      <joint name="chute_y" type="slide" axis="0 1 0"/>
      <joint name="chute_z" type="slide" axis="0 0 1"/>
      <inertial pos="0 0 0" mass="5" diaginertia="1e-3 1e-3 1e-3"/>
      <geom name="chute_visual" type="sphere" size="0.12" contype="0" conaffinity="0"
            density="0" group="2" rgba="1 0.85 0.1 1"/>
      <site name="chute_apex" pos="0 0 0" size="0.02" group="4"/>
    </body>
  </worldbody>

  <tendon>
    <!-- Separation spring: a dead-band spring. Length at clamp 0.302 m; free length
         0.402 m (0.10 m compression). It pushes while shorter than its free length
         and never pulls (upper bound of the dead band far away). -->
    <spatial name="spring" stiffness="20000" springlength="0.402 1000" width="0.01"
             rgba="0.2 0.9 0.2 1" group="1">
      <site site="booster_spring_seat"/>
      <site site="payload_spring_seat"/>
    </spatial>
    <!-- Riser and suspension lines: tension-only elastic, slack below 7.5 m. -->
    <spatial name="riser" stiffness="60000" springlength="0 7.5" width="0.008"
             rgba="0.9 0.9 0.2 1">
      <site site="payload_riser_attach"/>
      <site site="chute_apex"/>
    </spatial>
  </tendon>

  <equality>
    <!-- Clamp band: holds the stack as built at qpos0 until released. -->
    <weld name="clamp" body1="booster" body2="payload"/>
  </equality>

  <sensor>
    <!-- Signed surface-to-surface distance between the stages. -->
    <distance name="clearance" body1="booster" body2="payload" cutoff="1000"/>
  </sensor>
</mujoco>
