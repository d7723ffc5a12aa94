<mujoco model="Toaster">
  <!-- Toaster: two-slot toaster, slots along y on top, lever and dial on the front (+x).
       Size (x depth, y width, z height) 0.180 x 0.280 x 0.200 m, as in mjnav/catalog.py.
       Frame: origin at the bottom centre, z up, front facing +x. -->
  <default>
    <geom contype="0" conaffinity="0"/>
  </default>
  <asset>
    <material name="main" rgba="0.75 0.77 0.8 1" specular="0.9" shininess="0.8"/>
    <material name="dark" rgba="0.07 0.07 0.08 1" specular="0.3"/>
    <material name="black" rgba="0.03 0.03 0.035 1" specular="0.5" shininess="0.6"/>
  </asset>
  <worldbody>
    <geom type="box" material="dark" pos="0 -0.1 0.005" size="0.07 0.01 0.005"/>
    <geom type="box" material="dark" pos="0 0.1 0.005" size="0.07 0.01 0.005"/>
    <geom type="box" material="main" pos="-0.005 0 0.103" size="0.085 0.13 0.093"/>
    <geom type="cylinder" material="main" fromto="-0.005 -0.13 0.09 -0.005 -0.14 0.09" size="0.08"/>
    <geom type="cylinder" material="main" fromto="-0.005 0.13 0.09 -0.005 0.14 0.09" size="0.08"/>
    <geom type="box" material="black" pos="-0.035 0 0.198" size="0.014 0.1 0.002"/>
    <geom type="box" material="black" pos="0.035 0 0.198" size="0.014 0.1 0.002"/>
    <geom type="box" material="black" pos="0.085 0.08 0.14" size="0.005 0.02 0.01"/>
    <geom type="box" material="dark" pos="0.0815 0.08 0.095" size="0.0015 0.01 0.065"/>
    <geom type="cylinder" material="black" fromto="0.08 -0.07 0.06 0.09 -0.07 0.06" size="0.018"/>
  </worldbody>
</mujoco>
