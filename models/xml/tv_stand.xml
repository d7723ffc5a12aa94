<mujoco model="tv_stand">
  <!-- tv_stand: low media cabinet, two doors and an open middle shelf bay.
       Size (x depth, y width, z height) 0.450 x 1.400 x 0.500 m, as in mjnav/catalog.py.
       Frame: origin at the bottom centre, z up, front facing +x. -->
  <default>
    <geom contype="0" conaffinity="0"/>
  </default>
  <asset>
    <material name="main" rgba="0.3 0.22 0.16 1"/>
    <material name="gap" rgba="0.12 0.1 0.09 1"/>
    <material name="metal" rgba="0.78 0.8 0.83 1" specular="0.9" shininess="0.8"/>
    <material name="dark" rgba="0.07 0.07 0.08 1" specular="0.3"/>
  </asset>
  <worldbody>
    <geom type="box" material="dark" pos="-0.01 0 0.025" size="0.19 0.68 0.025"/>
    <geom type="box" material="main" pos="-0.0125 0 0.2625" size="0.2125 0.7 0.2125"/>
    <geom type="box" material="gap" pos="0.202 0 0.2625" size="0.002 0.69 0.2025"/>
    <geom type="box" material="main" pos="0 0 0.4875" size="0.225 0.7 0.0125"/>
    <geom type="box" material="main" pos="0.2095 -0.4675 0.2625" size="0.0055 0.2225 0.1975"/>
    <geom type="box" material="metal" pos="0.22 -0.27 0.28" size="0.005 0.008 0.08"/>
    <geom type="box" material="main" pos="0.2095 0.4675 0.2625" size="0.0055 0.2225 0.1975"/>
    <geom type="box" material="metal" pos="0.22 0.27 0.28" size="0.005 0.008 0.08"/>
    <geom type="box" material="main" pos="0.055 0 0.26" size="0.155 0.235 0.01"/>
  </worldbody>
</mujoco>
