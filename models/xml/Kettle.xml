<mujoco model="Kettle">
  <!-- Kettle: round stovetop kettle, spout to +x, arched handle over the lid.
       Size (x depth, y width, z height) 0.200 x 0.150 x 0.250 m, as in mjnav/catalog.py.
       Frame: origin at the bottom centre, z up, front facing +x. -->
  <default>
    <geom contype="0" conaffinity="0"/>
  </default>
  <asset>
    <material name="main" rgba="0.8 0.15 0.12 1" specular="0.7" shininess="0.7"/>
    <material name="dark" rgba="0.07 0.07 0.08 1" specular="0.3"/>
    <material name="metal" rgba="0.78 0.8 0.83 1" specular="0.9" shininess="0.8"/>
  </asset>
  <worldbody>
    <geom type="cylinder" material="dark" pos="-0.025 0 0.005" size="0.06 0.005"/>
    <geom type="cylinder" material="main" pos="-0.025 0 0.059" size="0.075 0.051"/>
    <geom type="ellipsoid" material="main" pos="-0.025 0 0.11" size="0.075 0.075 0.055"/>
    <geom type="cylinder" material="metal" pos="-0.025 0 0.165" size="0.03 0.005"/>
    <geom type="sphere" material="dark" pos="-0.025 0 0.175" size="0.012"/>
    <geom type="capsule" material="main" fromto="0.03 0 0.05 0.086 0 0.15" size="0.012"/>
    <!-- arched handle over the lid -->
    <geom type="capsule" material="dark" fromto="-0.07 0 0.145 -0.07 0 0.232" size="0.009"/>
    <geom type="capsule" material="dark" fromto="0.02 0 0.145 0.02 0 0.232" size="0.009"/>
    <geom type="capsule" material="dark" fromto="-0.075 0 0.235 0.025 0 0.235" size="0.014"/>
  </worldbody>
</mujoco>
