<mujoco model="CoffeeMachine">
  <!-- CoffeeMachine: drip coffee maker, tower at -x, head over a glass carafe.
       Size (x depth, y width, z height) 0.300 x 0.220 x 0.380 m, as in mjnav/catalog.py.
       Frame: origin at the bottom centre, z up, front facing +x. -->
  <default>
    <geom contype="0" conaffinity="0"/>
  </default>
  <asset>
    <material name="main" rgba="0.12 0.12 0.13 1" specular="0.5"/>
    <material name="metal" rgba="0.78 0.8 0.83 1" specular="0.9" shininess="0.8"/>
    <material name="glass" rgba="0.55 0.7 0.8 0.45" specular="1"/>
    <material name="coffee" rgba="0.22 0.12 0.06 1"/>
    <material name="led" rgba="0.1 1 0.3 1" emission="1"/>
    <material name="dark" rgba="0.07 0.07 0.08 1" specular="0.3"/>
  </asset>
  <worldbody>
    <geom type="box" material="main" pos="0 0 0.015" size="0.15 0.11 0.015"/>
    <geom type="box" material="metal" pos="0.06 0 0.032" size="0.08 0.08 0.002"/>
    <geom type="box" material="main" pos="-0.095 0 0.205" size="0.055 0.11 0.175"/>
    <geom type="box" material="main" pos="0.055 0 0.33" size="0.095 0.11 0.05"/>
    <geom type="box" material="metal" pos="0.149 0 0.33" size="0.001 0.1 0.03"/>
    <geom type="box" material="led" pos="0.151 0.065 0.3275" size="0.001 0.015 0.0075"/>
    <geom type="cylinder" material="coffee" pos="0.05 0 0.072" size="0.06 0.038"/>
    <geom type="cylinder" material="glass" pos="0.05 0 0.117" size="0.065 0.083"/>
    <geom type="cylinder" material="dark" pos="0.05 0 0.2125" size="0.055 0.0125"/>
    <geom type="box" material="dark" pos="0.12 0 0.13" size="0.01 0.012 0.06"/>
  </worldbody>
</mujoco>
