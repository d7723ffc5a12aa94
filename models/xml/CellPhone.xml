<mujoco model="CellPhone">
  <!-- CellPhone: a thin dark slab lying screen-up, with a lit screen.
       Size (x depth, y width, z height) 0.150 x 0.075 x 0.012 m, as in mjnav/catalog.py.
       Frame: origin at the bottom centre, z up, front facing +x. -->
  <default>
    <geom contype="0" conaffinity="0"/>
  </default>
  <asset>
    <material name="main" rgba="0.08 0.08 0.1 1" specular="0.6"/>
    <material name="screen" rgba="0.15 0.3 0.55 1" emission="0.5" specular="1"/>
    <material name="dark" rgba="0.07 0.07 0.08 1" specular="0.3"/>
  </asset>
  <worldbody>
    <geom type="box" material="main" pos="0 0 0.005" size="0.075 0.0375 0.005"/>
    <geom type="box" material="screen" pos="0 0 0.011" size="0.066 0.033 0.001"/>
    <geom type="box" material="dark" pos="0.07 0 0.0107" size="0.002 0.008 0.0007"/>
  </worldbody>
</mujoco>
