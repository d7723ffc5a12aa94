<mujoco model="Pot">
  <!-- Pot: cooking pot with a lid, knob and two side handles along y.
       Size (x depth, y width, z height) 0.250 x 0.300 x 0.180 m, as in mjnav/catalog.py.
       Frame: origin at the bottom centre, z up, front facing +x. -->
  <default>
    <geom contype="0" conaffinity="0"/>
  </default>
  <asset>
    <material name="main" rgba="0.72 0.74 0.77 1" specular="0.9" shininess="0.8"/>
    <material name="dark" rgba="0.07 0.07 0.08 1" specular="0.3"/>
  </asset>
  <worldbody>
    <geom type="cylinder" material="main" pos="0 0 0.0775" size="0.118 0.0775"/>
    <geom type="cylinder" material="main" pos="0 0 0.16" size="0.125 0.005"/>
    <geom type="ellipsoid" material="main" pos="0 0 0.165" size="0.115 0.115 0.008"/>
    <geom type="cylinder" material="dark" fromto="0 0 0.165 0 0 0.172" size="0.01"/>
    <geom type="sphere" material="dark" pos="0 0 0.167" size="0.013"/>
    <geom type="box" material="dark" pos="0 -0.131 0.12" size="0.035 0.019 0.01"/>
    <geom type="box" material="dark" pos="0 0.131 0.12" size="0.035 0.019 0.01"/>
  </worldbody>
</mujoco>
