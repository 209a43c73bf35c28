<!-- The Boeing 737-800 half model: a longitudinal carrier (x2) that carries the
     fuselage (sprung mass: vertical z2, pitch θ2), the nose landing gear unsprung mass
     with the clamped nose wheel (vertical z3) and the main landing gear unsprung mass
     with the main wheel (vertical z4, spin θ5).

     Paper §2.1: "the influence of pitch motion on the longitudinal displacement of the
     towing system is neglected". The gears therefore ride on the carrier, not on the
     pitching fuselage, and each strut is a linear spring-damper on the paper's strut
     deflection, written as a fixed tendon of the joint coordinates:
       NLG: z3 − (z2 − l4·θ2)        MLG: z4 − (z2 + l5·θ2)
     (pitch positive turns the nose down). The longitudinal gear forces act on the
     fuselage at their points of application (plant.py), which gives the pitching
     moment and hence the load transfer of a rigid airframe.

     Paper preset numbers; aeotts_mj/engines/model.py rewrites them from the parameter set.
     At rest the fuselage frame sits at the aircraft CG. -->
<mujoco model="aeotts aircraft">
  <default>
    <default class="aircraft">
      <geom contype="0" conaffinity="0" group="1" rgba="0.85 0.87 0.9 1"/>
      <site group="3" size="0.02"/>
      <default class="gear">
        <joint type="slide" axis="0 0 1"/>
        <geom type="capsule" rgba="0.5 0.5 0.5 1"/>
      </default>
      <default class="aircraft_wheel">
        <geom type="cylinder" zaxis="0 1 0" rgba="0.12 0.12 0.12 1"/>
        <joint type="hinge" axis="0 1 0" damping="0" armature="0"/>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="aircraft_frame" pos="-17 0 0" childclass="aircraft">
      <joint name="aircraft_x" type="slide" axis="1 0 0"/>
      <!-- The carrier has no mass of its own: the smallest inertia MuJoCo accepts. -->
      <inertial pos="0 0 0" mass="1e-3" diaginertia="1e-3 1e-3 1e-3"/>

      <body name="aircraft" pos="0 0 10">
        <joint name="aircraft_z" type="slide" axis="0 0 1"/>
        <joint name="aircraft_pitch" type="hinge" axis="0 1 0"/>
        <inertial pos="0 0 0" mass="60000" diaginertia="4.7e6 4.7e6 4.7e6"/>
        <geom name="fuselage" type="capsule" fromto="17 0 0 -20 0 0" size="1.9"/>
        <geom name="nlg_strut_upper" class="gear" fromto="15 0 -1.9 15 0 -5" size="0.08"/>
        <geom name="mlg_strut_upper" class="gear" fromto="-1 0 -1.9 -1 0 -5" size="0.12"/>
        <site name="aircraft_cg" pos="0 0 0"/>
        <site name="aircraft_imu" pos="0 0 0"/>
        <site name="nlg_attach" pos="15 0 0"/>
        <site name="mlg_attach" pos="-1 0 0"/>
      </body>

      <body name="nlg" pos="15 0 0.443">
        <joint name="nlg_z" class="gear"/>
        <inertial pos="0 0 0" mass="400" diaginertia="1 1 1"/>
        <geom name="nlg_strut_lower" class="gear" fromto="0 0 0 0 0 4.5" size="0.06"/>
        <geom name="nose_tire" class="aircraft_wheel" size="0.343 0.1"/>
        <site name="nose_wheel_centre" pos="0 0 0"/>
      </body>
      <body name="mlg" pos="-1 0 0.56">
        <joint name="mlg_z" class="gear"/>
        <inertial pos="0 0 0" mass="1940" diaginertia="5 5 5"/>
        <geom name="mlg_strut_lower" class="gear" fromto="0 0 0 0 0 4.4" size="0.1"/>
        <body name="main_wheel" pos="0 0 0" childclass="aircraft_wheel">
          <joint name="main_wheel_spin"/>
          <inertial pos="0 0 0" mass="60" diaginertia="4.6 9.2 4.6"/>
          <geom name="main_tire" size="0.56 0.2"/>
          <site name="main_wheel_centre" pos="0 0 0"/>
        </body>
      </body>
    </body>
  </worldbody>

  <tendon>
    <!-- Strut deflections (compression positive); stiffness and damping are the
         paper's k1r, c1r and k2r, c2r in N/m and N·s/m; springlength is set by
         model.py so that the struts carry the static load at the nominal geometry. -->
    <fixed name="nlg_strut" stiffness="2e5" damping="1e4" springlength="-0.18">
      <joint joint="nlg_z" coef="1"/>
      <joint joint="aircraft_z" coef="-1"/>
      <joint joint="aircraft_pitch" coef="15"/>
    </fixed>
    <fixed name="mlg_strut" stiffness="1e6" damping="4e4" springlength="-0.55">
      <joint joint="mlg_z" coef="1"/>
      <joint joint="aircraft_z" coef="-1"/>
      <joint joint="aircraft_pitch" coef="-1"/>
    </fixed>
  </tendon>

  <actuator>
    <motor name="main_brake" joint="main_wheel_spin" gear="1" ctrllimited="false"/>
  </actuator>
</mujoco>
