<!--
  RA605-class 6-axis arm: one MJCF file read by MuJoCo (true plant) and by
  Pinocchio's MJCF parser (nominal model).

  Sources: /work/shared/ra605_facts.md, i.e. HIWIN hiwin_ros2 @ 0cbcb31
  (kinematics S1, gear ratios S2, mesh-derived inertia estimates S3).

  Conventions
  - Angles in radians (compiler angle="radian"); degree values in comments.
  - Zero pose: upper arm vertical, forearm along +y (as in the HIWIN URDF).
  - Joint directions are the URDF ones.  The vendor's motor-vs-joint signs
    (+ + - - - -) are not modelled: the motors below act along +joint.
  - Inertials are explicit (Pinocchio does not derive inertia from geoms):
    mass = mesh volume x an ASSUMED effective density of 1100 kg/m^3,
    COM and I/m from the mesh table, fullinertia = m * (I/m) about the COM in
    the link frame, order "Ixx Iyy Izz Ixy Ixz Iyz".  The products are taken
    as tensor entries (URDF ixy convention).  All seven tensors satisfy the
    triangle inequality with margin (smallest: link_6, 0.0003 + 0.0003 -
    0.00055 = 5e-5 m^2 per kg), so no adjustment was needed.
  - armature = J_m N^2 with ASSUMED rotor inertias J_m = (0.6, 0.6, 0.3,
    0.1, 0.1, 0.05) x 1e-4 kg m^2 and the paper's gear ratios (80, 100, 80,
    81, 80, 50).  ctilc_runtime.sim.robot.model rescales armature and actuator
    gear together when another set of ratios (e.g. vendor J4 = 108) is used.
    Armature here (kg m^2): 0.384 0.600 0.192 0.06561 0.064 0.0125.  (The
    facts file's list shows 0.117 for J4: that is J_m * 108^2, the vendor
    ratio; with the paper's 81 it is 0.1e-4 * 81^2 = 0.06561.)
  - Joint friction (ASSUMED): Coulomb (frictionloss, N m) 3 3 2 0.4 0.4 0.3,
    viscous (damping, N m s/rad) 3 3 2 0.3 0.3 0.2, both at the joint.
  - Actuators are geared motors: ctrl is the MOTOR torque (N m), joint torque
    = gear * ctrl.  ctrlrange = ASSUMED peak motor torques 3.8, 3.8, 1.9,
    0.95, 0.48, 0.48 N m (servo motors of the rotor-inertia class above:
    400 W, 400 W, 200 W, 100 W, 50 W, 50 W).  Times the vendor ratios this is
    3x the older HIWIN effort values (101.6 127 50.96 34.3 12.7 7.95, read as
    rated joint torque in N m; peak/rated = 3 is typical for servo drives).
    Peak joint torques with the paper's ratios: 304 380 152 77 38 24 N m.
    The default 3 Hz multi-sine (ctilc_runtime.sim.trajectory) with a 3 kg
    payload, the true friction and the default disturbance needs at most
    about 25 55 28 3 5 1 N m (rnea + friction + |tau_d|), a margin of 5x or
    more on every joint (tests/test_robot_model.py checks >= 3x).
  - Geoms are primitives for viewing only: contype=0 conaffinity=0, and
    inertiafromgeom="false" so they never contribute mass.
  - The leaf body "flange" (tool0 = link_6 origin) carries a tiny placeholder
    mass (zero is rejected by MuJoCo); a payload is set at run time through
    model.body_mass / body_inertia / body_ipos of this body (no recompile).
-->
<mujoco model="ra605">
  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>
  <!-- 0.25 ms: four physics steps per 1 ms control period.  Semi-implicit
       integration error of the closed loop grows linearly with the step:
       ~1.7e-4 rad peak at 0.5 ms, ~8e-5 rad at 0.25 ms (vs a 1/16 ms
       reference, default trajectory); cost ~5 us per step.
       noslip_iterations=10 removes the creep of the soft frictionloss
       constraint (1.2e-2 rad/s -> 3e-6 rad/s when stuck) for ~1 us per step. -->
  <option timestep="0.00025" integrator="implicitfast" gravity="0 0 -9.81"
          noslip_iterations="10"/>

  <default>
    <geom contype="0" conaffinity="0" group="1" rgba="0.85 0.85 0.88 1"/>
  </default>

  <worldbody>
    <body name="base_link" pos="0 0 0">
      <inertial pos="0 -0.0099 0.1127" mass="8.18"
                fullinertia="0.0623316 0.0562784 0.0432722 0 0 -0.0001636"/>
      <geom name="base_geom" type="capsule" size="0.08" fromto="0 0 0.06 0 0 0.26"/>

      <body name="link_1" pos="0 0 0.375">
        <inertial pos="0 0.0148 -0.0557" mass="3.90"
                  fullinertia="0.020943 0.02028 0.012519 0 0 -0.003003"/>
        <!-- range -165 .. 165 deg -->
        <joint name="joint_1" type="hinge" axis="0 0 1" range="-2.8797933 2.8797933"
               armature="0.384" damping="3" frictionloss="3"/>
        <geom name="link_1_geom" type="capsule" size="0.07" fromto="0 0 -0.10 0 0.03 0"/>

        <body name="link_2" pos="0 0.03 0">
          <inertial pos="-0.0178 -0.0105 0.1513" mass="7.79"
                    fullinertia="0.1114749 0.1471531 0.0531278 0.0004674 -0.0004674 0.0004674"/>
          <!-- range -125 .. 85 deg -->
          <joint name="joint_2" type="hinge" axis="1 0 0" range="-2.1816616 1.4835299"
                 armature="0.600" damping="3" frictionloss="3"/>
          <geom name="link_2_geom" type="capsule" size="0.06" fromto="0 0 0 0 0 0.34"/>

          <body name="link_3" pos="0 0 0.34">
            <inertial pos="0 0.0046 0.0186" mass="2.72"
                      fullinertia="0.0101728 0.0066096 0.0090848 0 0 -0.001088"/>
            <!-- range -55 .. 185 deg -->
            <joint name="joint_3" type="hinge" axis="1 0 0" range="-0.9599311 3.2288591"
                   armature="0.192" damping="2" frictionloss="2"/>
            <geom name="link_3_geom" type="box" size="0.05 0.05 0.04" pos="0 0 0.02"/>

            <body name="link_4" pos="0 0 0.04">
              <inertial pos="0 0.2105 0" mass="3.05"
                        fullinertia="0.0179645 0.0066795 0.0194895 0 0 0"/>
              <!-- range -190 .. 190 deg -->
              <joint name="joint_4" type="hinge" axis="0 1 0" range="-3.3161256 3.3161256"
                     armature="0.06561" damping="0.3" frictionloss="0.4"/>
              <geom name="link_4_geom" type="capsule" size="0.045" fromto="0 0.02 0 0 0.30 0"/>

              <body name="link_5" pos="0 0.338 0">
                <inertial pos="0 0.0152 0" mass="0.49"
                          fullinertia="0.0006174 0.0003381 0.0005782 0 0 0"/>
                <!-- range -115 .. 115 deg -->
                <joint name="joint_5" type="hinge" axis="1 0 0" range="-2.0071286 2.0071286"
                       armature="0.064" damping="0.3" frictionloss="0.4"/>
                <geom name="link_5_geom" type="capsule" size="0.035" fromto="-0.03 0 0 0.03 0 0"/>

                <body name="link_6" pos="0 0.0865 0">
                  <inertial pos="0 -0.0082 0" mass="0.06"
                            fullinertia="0.000018 0.000033 0.000018 0 0 0"/>
                  <!-- range -360 .. 360 deg -->
                  <joint name="joint_6" type="hinge" axis="0 1 0" range="-6.2831853 6.2831853"
                         armature="0.0125" damping="0.2" frictionloss="0.3"/>
                  <geom name="link_6_geom" type="capsule" size="0.03" fromto="0 -0.016 0 0 0 0"/>

                  <!-- tool0: payload carrier.  Placeholder inertial (1e-6 kg at the flange
                       origin) = what mismatch.clear_payload writes back. -->
                  <body name="flange" pos="0 0 0">
                    <inertial pos="0 0 0" mass="1e-6" diaginertia="1e-12 1e-12 1e-12"/>
                    <site name="tool0" pos="0 0 0" size="0.01"/>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <motor name="motor_1" joint="joint_1" gear="80" ctrlrange="-3.8 3.8"/>
    <motor name="motor_2" joint="joint_2" gear="100" ctrlrange="-3.8 3.8"/>
    <motor name="motor_3" joint="joint_3" gear="80" ctrlrange="-1.9 1.9"/>
    <motor name="motor_4" joint="joint_4" gear="81" ctrlrange="-0.95 0.95"/>
    <motor name="motor_5" joint="joint_5" gear="80" ctrlrange="-0.48 0.48"/>
    <motor name="motor_6" joint="joint_6" gear="50" ctrlrange="-0.48 0.48"/>
  </actuator>
</mujoco>
