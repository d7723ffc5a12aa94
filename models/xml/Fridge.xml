<mujoco model="Fridge">
  <!-- Fridge: tall box, freezer door over fridge door with a dark split line and bar handles.
       Size (x depth, y width, z height) 0.700 x 0.800 x 1.800 m, as in mjnav/catalog.py.
       Frame: origin at the bottom centre, z up, front facing +x. -->
  <default>
    <geom contype="0" conaffinity="0"/>
  </default>
  <asset>
    <material name="main" rgba="0.92 0.93 0.94 1" specular="0.5"/>
    <material name="metal" rgba="0.78 0.8 0.83 1" specular="0.9" shininess="0.8"/>
    <material name="dark" rgba="0.07 0.07 0.08 1" specular="0.3"/>
  </asset>
  <worldbody>
    <geom type="box" material="main" pos="-0.02 0 0.9" size="0.33 0.4 0.9"/>
    <geom type="box" material="dark" pos="0.3075 0 0.035" size="0.0075 0.4 0.035"/>
    <geom type="box" material="dark" pos="0.315 0 0.93" size="0.005 0.39 0.85"/>
    <geom type="box" material="main" pos="0.325 0 1.505" size="0.01 0.395 0.275"/>
    <geom type="box" material="main" pos="0.325 0 0.645" size="0.01 0.395 0.565"/>
    <geom type="capsule" material="metal" fromto="0.343 -0.33 1.3 0.343 -0.33 1.6" size="0.007"/>
    <geom type="box" material="metal" pos="0.34 -0.33 1.32" size="0.005 0.005 0.01"/>
    <geom type="box" material="metal" pos="0.34 -0.33 1.58" size="0.005 0.005 0.01"/>
    <geom type="capsule" material="metal" fromto="0.343 -0.33 0.75 0.343 -0.33 1.12" size="0.007"/>
    <geom type="box" material="metal" pos="0.34 -0.33 0.77" size="0.005 0.005 0.01"/>
    <geom type="box" material="metal" pos="0.34 -0.33 1.1" size="0.005 0.005 0.01"/>
  </worldbody>
</mujoco>
