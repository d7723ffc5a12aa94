<mujoco model="desk">
  <!-- desk: wooden top, three-drawer pedestal at -y, legs at +y, knee space open to +x.
       Size (x depth, y width, z height) 0.600 x 1.200 x 0.750 m, as in mjnav/catalog.py.
       Frame: origin at the bottom centre, z up, front facing +x. -->
  <default>
    <geom contype="0" conaffinity="0"/>
  </default>
  <asset>
    <material name="main" rgba="0.62 0.48 0.32 1"/>
    <material name="gap" rgba="0.12 0.1 0.09 1"/>
    <material name="metal" rgba="0.78 0.8 0.83 1" specular="0.9" shininess="0.8"/>
  </asset>
  <worldbody>
    <geom type="box" material="main" pos="0 0 0.735" size="0.3 0.6 0.015"/>
    <geom type="box" material="main" pos="-0.015 -0.375 0.36" size="0.285 0.215 0.36"/>
    <geom type="box" material="gap" pos="0.272 -0.375 0.36" size="0.002 0.205 0.35"/>
    <geom type="box" material="main" pos="0.281 -0.375 0.1275" size="0.007 0.21 0.1085"/>
    <geom type="box" material="metal" pos="0.294 -0.38 0.1275" size="0.006 0.06 0.007"/>
    <geom type="box" material="main" pos="0.281 -0.375 0.355" size="0.007 0.21 0.111"/>
    <geom type="box" material="metal" pos="0.294 -0.38 0.355" size="0.006 0.06 0.007"/>
    <geom type="box" material="main" pos="0.281 -0.375 0.59" size="0.007 0.21 0.116"/>
    <geom type="box" material="metal" pos="0.294 -0.38 0.656" size="0.006 0.06 0.007"/>
    <geom type="box" material="main" pos="-0.255 0.565 0.36" size="0.025 0.025 0.36"/>
    <geom type="box" material="main" pos="0.255 0.565 0.36" size="0.025 0.025 0.36"/>
    <geom type="box" material="main" pos="-0.27 0.19 0.51" size="0.01 0.35 0.21"/>
  </worldbody>
</mujoco>
