<mujoco model="FloorLamp">
  <!-- FloorLamp: heavy disc base, a tall pole and a conical fabric shade over a lit bulb.
       Size (x depth, y width, z height) 0.400 x 0.400 x 1.700 m, as in mjnav/catalog.py.
       Frame: origin at the bottom centre, z up, front facing +x. -->
  <default>
    <geom contype="0" conaffinity="0"/>
  </default>
  <asset>
    <material name="main" rgba="0.93 0.88 0.75 1"/>
    <material name="metal" rgba="0.78 0.8 0.83 1" specular="0.9" shininess="0.8"/>
    <material name="bulb" rgba="1 0.95 0.75 1" emission="1"/>
  </asset>
  <worldbody>
    <geom type="cylinder" material="metal" pos="0 0 0.015" size="0.16 0.015"/>
    <geom type="cylinder" material="metal" pos="0 0 0.765" size="0.015 0.735"/>
    <geom type="sphere" material="bulb" pos="0 0 1.5" size="0.04"/>
    <geom type="box" material="main" pos="0.1691 0 1.56" size="0.006 0.0408 0.1422" quat="0.9961 0 -0.0882 0"/>
    <geom type="box" material="main" pos="0.1523 0.0734 1.56" size="0.006 0.0408 0.1422" quat="0.9711 0.0196 -0.086 0.2217"/>
    <geom type="box" material="main" pos="0.1054 0.1322 1.56" size="0.006 0.0408 0.1422" quat="0.8975 0.0383 -0.0795 0.4322"/>
    <geom type="box" material="main" pos="0.0376 0.1649 1.56" size="0.006 0.0408 0.1422" quat="0.7788 0.055 -0.069 0.6211"/>
    <geom type="box" material="main" pos="-0.0376 0.1649 1.56" size="0.006 0.0408 0.1422" quat="0.6211 0.069 -0.055 0.7788"/>
    <geom type="box" material="main" pos="-0.1054 0.1322 1.56" size="0.006 0.0408 0.1422" quat="0.4322 0.0795 -0.0383 0.8975"/>
    <geom type="box" material="main" pos="-0.1523 0.0734 1.56" size="0.006 0.0408 0.1422" quat="0.2217 0.086 -0.0196 0.9711"/>
    <geom type="box" material="main" pos="-0.1691 0 1.56" size="0.006 0.0408 0.1422" quat="0 0.0882 0 0.9961"/>
    <geom type="box" material="main" pos="-0.1523 -0.0734 1.56" size="0.006 0.0408 0.1422" quat="-0.2217 0.086 0.0196 0.9711"/>
    <geom type="box" material="main" pos="-0.1054 -0.1322 1.56" size="0.006 0.0408 0.1422" quat="-0.4322 0.0795 0.0383 0.8975"/>
    <geom type="box" material="main" pos="-0.0376 -0.1649 1.56" size="0.006 0.0408 0.1422" quat="-0.6211 0.069 0.055 0.7788"/>
    <geom type="box" material="main" pos="0.0376 -0.1649 1.56" size="0.006 0.0408 0.1422" quat="-0.7788 0.055 0.069 0.6211"/>
    <geom type="box" material="main" pos="0.1054 -0.1322 1.56" size="0.006 0.0408 0.1422" quat="-0.8975 0.0383 0.0795 0.4322"/>
    <geom type="box" material="main" pos="0.1523 -0.0734 1.56" size="0.006 0.0408 0.1422" quat="-0.9711 0.0196 0.086 0.2217"/>
  </worldbody>
</mujoco>
