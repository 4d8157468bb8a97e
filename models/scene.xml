<!--
  The jointed leg on flat ground at z = 0.

  Scene ingredients (light, sky, floor and terrain materials, the tracking camera) live
  here once; leg_sim.physics.build_scene loads this file and adds terrain courses to it.
-->
<mujoco model="leg scene">
  <include file="leg.xml"/>

  <statistic center="0 0 0.7" extent="2"/>

  <visual>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3" specular="0 0 0"/>
    <rgba haze="0.15 0.25 0.35 1"/>
    <global azimuth="90" elevation="-15" offwidth="1280" offheight="720"/>
  </visual>

  <asset>
    <texture name="skybox" type="skybox" builtin="gradient" rgb1="0.3 0.5 0.7" rgb2="0 0 0"
      width="512" height="3072"/>
    <texture name="groundplane" type="2d" builtin="checker" mark="edge" rgb1="0.2 0.3 0.4"
      rgb2="0.1 0.2 0.3" markrgb="0.8 0.8 0.8" width="300" height="300"/>
    <material name="groundplane" texture="groundplane" texuniform="true" texrepeat="5 5"
      reflectance="0.2"/>
    <texture name="terrain" type="2d" builtin="flat" rgb1="0.55 0.5 0.42" mark="random"
      markrgb="0.45 0.4 0.33" random="0.05" width="256" height="256"/>
    <material name="terrain" texture="terrain" texuniform="true" texrepeat="4 4"/>
  </asset>

  <worldbody>
    <light name="sun" pos="0 -2 5" dir="0 0.3 -1" directional="true"/>
    <!-- Ground: an infinite plane. Terrain courses move it to their lowest level. -->
    <geom name="floor" type="plane" size="0 0 0.05" material="groundplane"/>
    <!-- Side view that follows the robot's centre of mass (the world subtree = the robot). -->
    <camera name="track" mode="trackcom" pos="0 -4 0.9" xyaxes="1 0 0 0 0.2 1"/>
  </worldbody>
</mujoco>
