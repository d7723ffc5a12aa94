<mujoco model="StoveBurner">
  <!-- StoveBurner: dark burner disc with glowing red-orange coil rings and a grate.
       Size (x depth, y width, z height) 0.200 x 0.200 x 0.020 m, as in mjnav/catalog.py.
       Frame: origin at the bottom centre, z up, front facing +x. -->
  <default>
    <geom contype="0" conaffinity="0"/>
  </default>
  <asset>
    <material name="main" rgba="0.12 0.12 0.13 1" specular="0.5"/>
    <material name="coil" rgba="1 0.3 0.05 1" emission="0.8"/>
    <material name="grate" rgba="0.05 0.05 0.05 1"/>
  </asset>
  <worldbody>
    <geom type="cylinder" material="main" pos="0 0 0.004" size="0.1 0.004"/>
    <geom type="cylinder" material="coil" pos="0 0 0.01" size="0.085 0.002"/>
    <geom type="cylinder" material="main" pos="0 0 0.0103" size="0.065 0.0023"/>
    <geom type="cylinder" material="coil" pos="0 0 0.0105" size="0.045 0.0025"/>
    <geom type="cylinder" material="main" pos="0 0 0.0107" size="0.025 0.0027"/>
    <geom type="box" material="grate" pos="0 0 0.017" size="0.095 0.004 0.003"/>
    <geom type="box" material="grate" pos="0 0 0.017" size="0.004 0.095 0.003"/>
  </worldbody>
</mujoco>
