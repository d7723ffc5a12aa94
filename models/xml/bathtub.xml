<mujoco model="bathtub">
  <!-- bathtub: white tub, thick rim walls, pale inside, chrome spout at -y.
       Size (x depth, y width, z height) 0.750 x 1.600 x 0.550 m, as in mjnav/catalog.py.
       Frame: origin at the bottom centre, z up, front facing +x. -->
  <default>
    <geom contype="0" conaffinity="0"/>
  </default>
  <asset>
    <material name="main" rgba="0.96 0.96 0.95 1" specular="0.5"/>
    <material name="inside" rgba="0.88 0.9 0.92 1"/>
    <material name="chrome" rgba="0.85 0.87 0.9 1" specular="1" shininess="0.95"/>
    <material name="dark" rgba="0.07 0.07 0.08 1" specular="0.3"/>
  </asset>
  <worldbody>
    <geom type="box" material="inside" pos="0 0 0.05" size="0.295 0.72 0.05"/>
    <geom type="box" material="main" pos="-0.335 0 0.275" size="0.04 0.8 0.275"/>
    <geom type="box" material="main" pos="0 -0.76 0.275" size="0.295 0.04 0.275"/>
    <geom type="box" material="main" pos="0.335 0 0.275" size="0.04 0.8 0.275"/>
    <geom type="box" material="main" pos="0 0.76 0.275" size="0.295 0.04 0.275"/>
    <geom type="capsule" material="chrome" fromto="0 -0.73 0.5 0 -0.62 0.49" size="0.015"/>
    <geom type="cylinder" material="dark" pos="0 0.6 0.101" size="0.03 0.001"/>
  </worldbody>
</mujoco>
