<mujoco model="Television">
  <!-- Television: flat panel, black frame and dark glossy screen facing +x, on a small foot.
       Size (x depth, y width, z height) 0.200 x 1.100 x 0.700 m, as in mjnav/catalog.py.
       Frame: origin at the bottom centre, z up, front facing +x. -->
  <default>
    <geom contype="0" conaffinity="0"/>
  </default>
  <asset>
    <material name="main" rgba="0.06 0.06 0.07 1" specular="0.5"/>
    <material name="screen" rgba="0.03 0.05 0.09 1" specular="1" shininess="0.9"/>
    <material name="led" rgba="0.2 0.5 1 1" emission="1"/>
  </asset>
  <worldbody>
    <geom type="box" material="main" pos="0 0 0.01" size="0.1 0.22 0.01"/>
    <geom type="box" material="main" pos="-0.03 0 0.06" size="0.015 0.05 0.04"/>
    <geom type="box" material="main" pos="-0.0225 0 0.39" size="0.0225 0.55 0.31"/>
    <geom type="box" material="screen" pos="0.0025 0 0.39" size="0.0025 0.53 0.29"/>
    <geom type="box" material="led" pos="0.0015 0.41 0.089" size="0.0015 0.01 0.003"/>
  </worldbody>
</mujoco>
