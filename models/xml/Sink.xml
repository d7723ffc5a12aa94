<mujoco model="Sink">
  <!-- Sink: white basin standing ON a counter top (origin = counter top) with a chrome gooseneck
       faucet and two taps at the back (-x).
       Size (x depth, y width, z height) 0.450 x 0.600 x 0.350 m, as in mjnav/catalog.py.
       Frame: origin at the bottom centre, z up, front facing +x. -->
  <default>
    <geom contype="0" conaffinity="0"/>
  </default>
  <asset>
    <material name="main" rgba="0.96 0.96 0.95 1" specular="0.6"/>
    <material name="basin" rgba="0.85 0.87 0.88 1"/>
    <material name="chrome" rgba="0.85 0.87 0.9 1" specular="1" shininess="0.95"/>
    <material name="dark" rgba="0.07 0.07 0.08 1" specular="0.3"/>
  </asset>
  <worldbody>
    <geom type="box" material="main" pos="-0.1775 0 0.025" size="0.0475 0.3 0.025"/>
    <geom type="box" material="basin" pos="0.0475 0 0.0075" size="0.1775 0.3 0.0075"/>
    <geom type="cylinder" material="dark" pos="0.05 0 0.016" size="0.03 0.001"/>
    <geom type="box" material="main" pos="0.21 0 0.07" size="0.015 0.3 0.07"/>
    <geom type="box" material="main" pos="-0.145 0 0.07" size="0.015 0.3 0.07"/>
    <geom type="box" material="main" pos="0.0325 -0.285 0.07" size="0.1625 0.015 0.07"/>
    <geom type="box" material="main" pos="0.0325 0.285 0.07" size="0.1625 0.015 0.07"/>
    <geom type="cylinder" material="chrome" pos="-0.19 0 0.19" size="0.018 0.14"/>
    <geom type="capsule" material="chrome" fromto="-0.19 0 0.33 -0.02 0 0.33" size="0.015"/>
    <geom type="capsule" material="chrome" fromto="-0.02 0 0.33 -0.02 0 0.28" size="0.013"/>
    <geom type="cylinder" material="chrome" pos="-0.19 -0.1 0.075" size="0.02 0.025"/>
    <geom type="cylinder" material="chrome" pos="-0.19 0.1 0.075" size="0.02 0.025"/>
  </worldbody>
</mujoco>
