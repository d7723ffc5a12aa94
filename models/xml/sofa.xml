<mujoco model="sofa">
  <!-- sofa: three-seater, seat cushions open to +x, backrest at -x, arms at +-y.
       Size (x depth, y width, z height) 0.900 x 2.000 x 0.850 m, as in mjnav/catalog.py.
       Frame: origin at the bottom centre, z up, front facing +x. -->
  <default>
    <geom contype="0" conaffinity="0"/>
  </default>
  <asset>
    <material name="main" rgba="0.35 0.42 0.55 1"/>
    <material name="seam" rgba="0.1 0.1 0.12 1"/>
    <material name="dark" rgba="0.07 0.07 0.08 1" specular="0.3"/>
  </asset>
  <worldbody>
    <geom type="cylinder" material="dark" pos="-0.38 -0.92 0.04" size="0.03 0.04"/>
    <geom type="cylinder" material="dark" pos="-0.38 0.92 0.04" size="0.03 0.04"/>
    <geom type="cylinder" material="dark" pos="0.38 -0.92 0.04" size="0.03 0.04"/>
    <geom type="cylinder" material="dark" pos="0.38 0.92 0.04" size="0.03 0.04"/>
    <geom type="box" material="main" pos="-0.015 0 0.24" size="0.435 0.85 0.16"/>
    <geom type="box" material="main" pos="-0.335 0 0.625" size="0.115 0.85 0.225"/>
    <geom type="box" material="main" pos="0 -0.925 0.355" size="0.45 0.075 0.275"/>
    <geom type="box" material="main" pos="0 0.925 0.355" size="0.45 0.075 0.275"/>
    <geom type="box" material="main" pos="0.11 -0.5625 0.46" size="0.33 0.2695 0.06"/>
    <geom type="box" material="main" pos="-0.17 -0.5625 0.65" size="0.07 0.2695 0.15"/>
    <geom type="box" material="main" pos="0.11 0 0.46" size="0.33 0.277 0.06"/>
    <geom type="box" material="main" pos="-0.17 0 0.65" size="0.07 0.277 0.15"/>
    <geom type="box" material="main" pos="0.11 0.5625 0.46" size="0.33 0.2695 0.06"/>
    <geom type="box" material="main" pos="-0.17 0.5625 0.65" size="0.07 0.2695 0.15"/>
    <geom type="box" material="seam" pos="0.165 -0.285 0.4625" size="0.265 0.008 0.0525"/>
    <geom type="box" material="seam" pos="-0.17 -0.285 0.655" size="0.06 0.008 0.135"/>
    <geom type="box" material="seam" pos="0.165 0.285 0.4625" size="0.265 0.008 0.0525"/>
    <geom type="box" material="seam" pos="-0.17 0.285 0.655" size="0.06 0.008 0.135"/>
  </worldbody>
</mujoco>
