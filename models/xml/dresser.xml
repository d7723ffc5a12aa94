<mujoco model="dresser">
  <!-- dresser: wide chest of three full-width drawers with bar handles, on a dark plinth.
       Size (x depth, y width, z height) 0.500 x 1.200 x 0.850 m, as in mjnav/catalog.py.
       Frame: origin at the bottom centre, z up, front facing +x. -->
  <default>
    <geom contype="0" conaffinity="0"/>
  </default>
  <asset>
    <material name="main" rgba="0.82 0.78 0.72 1"/>
    <material name="gap" rgba="0.12 0.1 0.09 1"/>
    <material name="metal" rgba="0.78 0.8 0.83 1" specular="0.9" shininess="0.8"/>
    <material name="dark" rgba="0.07 0.07 0.08 1" specular="0.3"/>
  </asset>
  <worldbody>
    <geom type="box" material="dark" pos="-0.02 0 0.03" size="0.23 0.58 0.03"/>
    <geom type="box" material="main" pos="-0.01 0 0.4425" size="0.24 0.6 0.3825"/>
    <geom type="box" material="gap" pos="0.232 0 0.4425" size="0.002 0.59 0.3725"/>
    <geom type="box" material="main" pos="0 0 0.8375" size="0.25 0.6 0.0125"/>
    <geom type="box" material="main" pos="0.236 0 0.195" size="0.002 0.59 0.121"/>
    <geom type="box" material="metal" pos="0.244 -0.3 0.195" size="0.006 0.08 0.008"/>
    <geom type="box" material="metal" pos="0.244 0.3 0.195" size="0.006 0.08 0.008"/>
    <geom type="box" material="main" pos="0.236 0 0.445" size="0.002 0.59 0.121"/>
    <geom type="box" material="metal" pos="0.244 -0.3 0.445" size="0.006 0.08 0.008"/>
    <geom type="box" material="metal" pos="0.244 0.3 0.445" size="0.006 0.08 0.008"/>
    <geom type="box" material="main" pos="0.236 0 0.695" size="0.002 0.59 0.121"/>
    <geom type="box" material="metal" pos="0.244 -0.3 0.695" size="0.006 0.08 0.008"/>
    <geom type="box" material="metal" pos="0.244 0.3 0.695" size="0.006 0.08 0.008"/>
  </worldbody>
</mujoco>
