<!-- The world: the runway heightfield, light and options, composing the tug and the
     aircraft. Tyre-road and PUHS-nose-tyre forces are NOT MuJoCo contacts: they are
     spring-dampers with the paper's stiffness in N/m, applied by the passive callback
     (aeotts_mj/engines/callbacks.py); every geom has contype = conaffinity = 0. The heightfield
     is the road that the callback reads (through model.hfield_data) and what a viewer
     shows. -->
<mujoco model="aeotts scene">
  <compiler angle="degree" autolimits="true"/>
  <option timestep="0.001" integrator="Euler" gravity="0 0 -9.81">
    <flag contact="disable"/>
  </option>
  <statistic center="-8 0 2" extent="25"/>
  <visual>
    <global azimuth="90" elevation="-15"/>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3"/>
  </visual>

  <asset>
    <!-- Class A runway, seed 1 (terrain/README.md); model.py replaces the data with the
         runway of the chosen condition and seed. -->
    <hfield name="runway" file="../terrain/runway_A_seed1.bin" size="200 2 0.019898 0.5"/>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.3 0.3 0.32" rgb2="0.35 0.35 0.37"
             width="512" height="512"/>
    <material name="runway" texture="grid" texrepeat="200 2"/>
  </asset>

  <include file="tug.xml"/>
  <include file="aircraft.xml"/>

  <worldbody>
    <light name="sun" pos="0 0 30" dir="0 0 -1" directional="true"/>
    <geom name="runway" type="hfield" hfield="runway" pos="140 0 -0.010680" material="runway"
          contype="0" conaffinity="0"/>
  </worldbody>
</mujoco>
