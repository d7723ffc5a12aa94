<mujoco model="counter">
  <!-- counter: kitchen base cabinet (drawer over two doors, handles) with a stone top slab.
       Size (x depth, y width, z height) 0.600 x 0.600 x 0.900 m, as in mjnav/catalog.py.
       Frame: origin at the bottom centre, z up, front facing +x. -->
  <default>
    <geom contype="0" conaffinity="0"/>
  </default>
  <asset>
    <material name="main" rgba="0.62 0.45 0.3 1"/>
    <material name="stone" rgba="0.42 0.42 0.44 1" specular="0.6"/>
    <material name="metal" rgba="0.78 0.8 0.83 1" specular="0.9" shininess="0.8"/>
    <material name="gap" rgba="0.12 0.1 0.09 1"/>
  </asset>
  <worldbody>
    <geom type="box" material="gap" pos="-0.0475 0 0.05" size="0.2525 0.29 0.05"/>
    <geom type="box" material="main" pos="-0.0175 0 0.48" size="0.2825 0.3 0.38"/>
    <geom type="box" material="gap" pos="0.267 0 0.48" size="0.002 0.29 0.37"/>
    <geom type="box" material="main" pos="0.277 0 0.783" size="0.008 0.294 0.062"/>
    <geom type="box" material="metal" pos="0.291 0 0.78" size="0.006 0.08 0.008"/>
    <geom type="box" material="main" pos="0.277 -0.1485 0.412" size="0.008 0.1455 0.297"/>
    <geom type="box" material="metal" pos="0.291 -0.043 0.56" size="0.006 0.008 0.035"/>
    <geom type="box" material="main" pos="0.277 0.1485 0.412" size="0.008 0.1455 0.297"/>
    <geom type="box" material="metal" pos="0.291 0.043 0.56" size="0.006 0.008 0.035"/>
    <geom type="box" material="stone" pos="0 0 0.88" size="0.3 0.3 0.02"/>
  </worldbody>
</mujoco>
