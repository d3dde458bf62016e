<!-- A 3-link arm written by hand (ctilc examples): yaw, shoulder and elbow joints with geared motors
     (gear 50, +-2 N m at the motor: 100 N m at the joint), joint-side armature (rotor inertia x gear^2),
     viscous damping and Coulomb friction.  Explicit inertials, no geometry (the arm runs without contacts). -->
<mujoco model="three_link">
  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>
  <option timestep="0.00025" integrator="implicitfast" noslip_iterations="10"/>
  <worldbody>
    <body name="link1" pos="0 0 0.1">
      <joint name="yaw" type="hinge" axis="0 0 1" range="-3 3" armature="0.2" damping="0.5" frictionloss="0.2"/>
      <inertial pos="0 0 0.05" mass="2.0" diaginertia="0.01 0.01 0.005"/>
      <body name="link2" pos="0 0 0.1">
        <joint name="shoulder" type="hinge" axis="0 1 0" range="-2 2" armature="0.2" damping="0.5" frictionloss="0.2"/>
        <inertial pos="0.15 0 0" mass="1.5" diaginertia="0.002 0.012 0.012"/>
        <body name="link3" pos="0.3 0 0">
          <joint name="elbow" type="hinge" axis="0 1 0" range="-2.5 2.5" armature="0.1" damping="0.3"
                 frictionloss="0.1"/>
          <inertial pos="0.12 0 0" mass="1.0" diaginertia="0.001 0.006 0.006"/>
          <body name="tool0" pos="0.25 0 0"><inertial pos="0 0 0" mass="1e-6" diaginertia="1e-12 1e-12 1e-12"/></body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="m_yaw" joint="yaw" gear="50" ctrlrange="-2 2"/>
    <motor name="m_shoulder" joint="shoulder" gear="50" ctrlrange="-2 2"/>
    <motor name="m_elbow" joint="elbow" gear="50" ctrlrange="-2 2"/>
  </actuator>
</mujoco>
