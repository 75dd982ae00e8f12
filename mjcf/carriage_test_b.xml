<mujoco model="test_b">
  <compiler angle="degree"/>
  <option timestep="0.0001" integrator="Euler">
    <flag contact="disable"/>
  </option>
  <default>
    <joint solreffriction="0.0002 1" solimpfriction="0.99 0.9999 0.001"/>
  </default>
  <visual><global offwidth="640" offheight="480"/></visual>
  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1=".25 .26 .28" rgb2=".3 .31 .33"
     width="256" height="256"/>
    <material name="floor" texture="grid" texrepeat="8 8"/>
  </asset>
  <worldbody>
    <light pos="0.9 -1.5 3" dir="0 0.4 -1" diffuse="0.9 0.9 0.9"/>
    <geom name="floor" type="plane" size="4 2 0.1" material="floor" contype="0" conaffinity="0"/>
    <geom name="act1_body" type="cylinder" size="0.06 0.345" euler="0 90 0" pos="-0.6450 0 0.35" rgba="0.2 0.35 0.7 1" contype="0" conaffinity="0"/><geom name="carriage1_plinth" type="box" size="0.04 0.15 0.15" pos="0.9000 0 0.250" rgba="0.55 0.57 0.6 1" contype="0" conaffinity="0"/><geom name="carriage1_shaftL" type="cylinder" size="0.02 0.3" euler="0 90 0" pos="0.9000 -0.16 0.275" rgba="0.75 0.76 0.78 1" contype="0" conaffinity="0"/><geom name="carriage1_shaftR" type="cylinder" size="0.02 0.3" euler="0 90 0" pos="0.9000 0.16 0.275" rgba="0.75 0.76 0.78 1" contype="0" conaffinity="0"/><geom name="support2" type="box" size="0.04 0.15 0.125" pos="1.8000 0 0.35" rgba="0.55 0.57 0.6 1" contype="0" conaffinity="0"/><site name="support2_site" pos="1.8400 0 0.35"/>
    <body name="act1" pos="0.0000 0 0.35"><joint name="act1_x" type="slide" axis="1 0 0"/><geom name="act1_rod" type="capsule" fromto="0 0 0 -0.3 0 0" size="0.022" pos="0 0 0" rgba="0.75 0.76 0.78 1" mass="10.77" contype="0" conaffinity="0"/><body name="act1_loadcell"><geom name="act1_lc" type="cylinder" size="0.045 0.02" pos="0.02 0 0" euler="0 90 0" rgba="0.8 0.6 0.2 1" mass="0.23" contype="0" conaffinity="0"/><site name="act1_lc_site"/></body><site name="act1_tip" pos="0.04 0 0"/></body><body name="carriage1" pos="0.9000 0 0.35"><joint name="carriage1_x" type="slide" axis="1 0 0" frictionloss="11.866026761878134" damping="59.33013380939067"/><geom name="carriage1_plate" type="box" size="0.25 0.225 0.015" pos="0 0 0" rgba="0.55 0.57 0.6 1" mass="45.0" contype="0" conaffinity="0"/><geom name="carriage1_ballast1" type="box" size="0.18 0.15 0.011" pos="0 0 0.026" rgba="0.35 0.36 0.4 1" mass="20.0" contype="0" conaffinity="0"/><geom name="carriage1_ballast2" type="box" size="0.18 0.15 0.011" pos="0 0 0.050" rgba="0.35 0.36 0.4 1" mass="20.0" contype="0" conaffinity="0"/><site name="carriage1_acc_site"/><site name="carriage1_sL" pos="-0.25 0 0"/><site name="carriage1_sR" pos="0.25 0 0"/></body><body name="gap_plate" pos="1.2500 0 0.35"><joint name="gap_plate_x" type="slide" axis="1 0 0" frictionloss="30.0"/><geom name="gap_plate_geom" type="box" size="0.04 0.15 0.06" pos="0 0 0" rgba="0.7 0.3 0.3 1" mass="2.0" contype="0" conaffinity="0"/><site name="gap_plate_site"/></body>
  </worldbody>
  <tendon><fixed name="spring1" stiffness="300000.0" damping="10.0" springlength="0"><joint joint="act1_x" coef="-1"/><joint joint="carriage1_x" coef="1"/></fixed><fixed name="gap_spring" stiffness="300000.0" damping="10.0" springlength="0"><joint joint="gap_plate_x" coef="1"/></fixed><fixed name="gap_contact" limited="true" range="-10 0.0" solreflimit="0.0002 1" solimplimit="0.99 0.9999 0.001"><joint joint="carriage1_x" coef="1.0"/><joint joint="gap_plate_x" coef="-1.0"/></fixed></tendon>
  <actuator><motor name="act1_force" joint="act1_x" gear="1"/></actuator>
  <sensor><jointpos name="carriage1_lvdt" joint="carriage1_x"/><accelerometer name="carriage1_accelerometer" site="carriage1_acc_site"/><jointpos name="act1_lvdt" joint="act1_x"/></sensor>
</mujoco>
