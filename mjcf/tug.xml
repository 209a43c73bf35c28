<!-- The towbarless tug (TLTV) with its two wheels and the PUHS clamp.
     Numbers here are the paper preset (Table 1); aeotts_mj/engines/model.py rewrites every
     physical number from the parameter set through mujoco.MjSpec, so this file and
     the preset can never drift apart (tests/test_model.py checks the compiled model).
     Frame: x forward, y left, z up; the tug body frame sits at the tug CG at rest. -->
<mujoco model="aeotts tug">
  <default>
    <default class="tug">
      <geom contype="0" conaffinity="0" group="1" rgba="0.95 0.65 0.1 1"/>
      <site group="3" size="0.02"/>
      <default class="tug_wheel">
        <geom type="cylinder" size="0.39 0.15" zaxis="0 1 0" rgba="0.15 0.15 0.15 1"/>
        <joint type="hinge" axis="0 1 0" damping="0" armature="0"/>
      </default>
      <default class="puhs">
        <geom type="box" rgba="0.55 0.55 0.6 1"/>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="tug" pos="0 0 0.5" childclass="tug">
      <joint name="tug_x" type="slide" axis="1 0 0"/>
      <joint name="tug_z" type="slide" axis="0 0 1"/>
      <joint name="tug_pitch" type="hinge" axis="0 1 0"/>
      <inertial pos="0 0 0" mass="12800" diaginertia="52732 52732 52732"/>
      <geom name="tug_chassis" type="box" pos="-0.9 0 0.15" size="1.6 1.2 0.25"/>
      <geom name="tug_cab" type="box" pos="0.6 0.7 0.65" size="0.5 0.45 0.3" rgba="0.2 0.3 0.4 0.8"/>
      <site name="tug_cg" pos="0 0 0"/>
      <site name="tug_imu" pos="0 0 0"/>

      <!-- PUHS: the nose wheel seat (wheel centre at rest) and the three contact points
           on the nose tyre, at the contact angles alpha1 (front), alpha2 (rear) from the
           horizontal. The contact normals run from each contact point to the seat. -->
      <site name="puhs_seat" pos="-2 0 -0.057"/>
      <site name="puhs_front_contact" pos="-1.7575 0 -0.3025"/>
      <site name="puhs_rear_contact" pos="-2.2425 0 -0.3025"/>
      <site name="puhs_base_contact" pos="-2 0 -0.4"/>
      <geom name="puhs_front_baffle" class="puhs" pos="-1.7 0 -0.25" size="0.03 0.3 0.12" euler="0 -45 0"/>
      <geom name="puhs_rear_baffle" class="puhs" pos="-2.3 0 -0.25" size="0.03 0.3 0.12" euler="0 45 0"/>
      <geom name="puhs_baseplate" class="puhs" pos="-2 0 -0.42" size="0.3 0.3 0.02"/>

      <body name="tug_front_wheel" pos="0.5 0 -0.11" childclass="tug_wheel">
        <joint name="tug_front_wheel_spin"/>
        <inertial pos="0 0 0" mass="100" diaginertia="3.9 7.8 3.9"/>
        <geom name="tug_front_tire"/>
        <site name="tug_front_wheel_centre" pos="0 0 0"/>
      </body>
      <body name="tug_rear_wheel" pos="-3.5 0 -0.11" childclass="tug_wheel">
        <joint name="tug_rear_wheel_spin"/>
        <inertial pos="0 0 0" mass="100" diaginertia="3.9 7.8 3.9"/>
        <geom name="tug_rear_tire"/>
        <site name="tug_rear_wheel_centre" pos="0 0 0"/>
      </body>
    </body>
  </worldbody>

  <actuator>
    <!-- Brake torques [N·m] enter through the control path (data.ctrl), set by the
         control callback to the stick-consistent torque of the hydraulic brake. -->
    <motor name="tug_front_brake" joint="tug_front_wheel_spin" gear="1" ctrllimited="false"/>
    <motor name="tug_rear_brake" joint="tug_rear_wheel_spin" gear="1" ctrllimited="false"/>
  </actuator>
</mujoco>
