<!-- A hexapod for cpgait's generic-IK tests (issue 16): yaw-pitch-pitch legs whose coxa axes are
     tilted 25 deg outwards from the vertical (as on kits with angled coxa servos), so neither
     closed-form topology fits; femur and tibia about the leg frames' +y, the tibia straight down at
     0; 1.6 kg; a home keyframe with the femurs 0.15 rad down; torque motors (no position servos). -->
<mujoco model="tilt6">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.002" integrator="implicitfast"/>
  <default>
    <joint damping="0.05" armature="0.002"/>
    <motor ctrlrange="-2 2"/>
    <default class="coxa"><joint axis="0.422618 0 0.906308" range="-0.7 0.7"/></default>
    <default class="femur"><joint axis="0 1 0" range="-1.2 1.2"/></default>
    <default class="tibia"><joint axis="0 1 0" range="-1.2 1.2"/></default>
    <default class="link"><geom type="capsule" size="0.008" rgba="0.8 0.5 0.2 1"/></default>
    <default class="foot"><geom type="sphere" size="0.01" friction="1 0.005 0.0001" rgba="0.1 0.1 0.1 1"/></default>
  </default>
  <worldbody>
    <body name="chassis" pos="0 0 0.16">
      <freejoint name="root"/>
      <geom name="chassis" type="box" size="0.12 0.07 0.02" mass="0.7" rgba="0.3 0.4 0.6 1"/>
      <body name="rf_coxa" pos="0.12 -0.07 0" euler="0 0 -0.785398163">
        <joint name="rf_coxa" class="coxa"/>
        <geom class="link" fromto="0 0 0 0.04 0 0" mass="0.05"/>
        <body name="rf_femur" pos="0.04 0 0">
          <joint name="rf_femur" class="femur"/>
          <geom class="link" fromto="0 0 0 0.07 0 0" mass="0.05"/>
          <body name="rf_tibia" pos="0.07 0 0">
            <joint name="rf_tibia" class="tibia"/>
            <geom class="link" fromto="0 0 0 0 0 -0.11" mass="0.035"/>
            <geom name="rf_toe" class="foot" pos="0 0 -0.11" mass="0.015"/>
            <site name="rf_foot" pos="0 0 -0.11" size="0.004"/>
          </body>
        </body>
      </body>
      <body name="lf_coxa" pos="0.12 0.07 0" euler="0 0 0.785398163">
        <joint name="lf_coxa" class="coxa"/>
        <geom class="link" fromto="0 0 0 0.04 0 0" mass="0.05"/>
        <body name="lf_femur" pos="0.04 0 0">
          <joint name="lf_femur" class="femur"/>
          <geom class="link" fromto="0 0 0 0.07 0 0" mass="0.05"/>
          <body name="lf_tibia" pos="0.07 0 0">
            <joint name="lf_tibia" class="tibia"/>
            <geom class="link" fromto="0 0 0 0 0 -0.11" mass="0.035"/>
            <geom name="lf_toe" class="foot" pos="0 0 -0.11" mass="0.015"/>
            <site name="lf_foot" pos="0 0 -0.11" size="0.004"/>
          </body>
        </body>
      </body>
      <body name="rm_coxa" pos="0.0 -0.08 0" euler="0 0 -1.570796327">
        <joint name="rm_coxa" class="coxa"/>
        <geom class="link" fromto="0 0 0 0.04 0 0" mass="0.05"/>
        <body name="rm_femur" pos="0.04 0 0">
          <joint name="rm_femur" class="femur"/>
          <geom class="link" fromto="0 0 0 0.07 0 0" mass="0.05"/>
          <body name="rm_tibia" pos="0.07 0 0">
            <joint name="rm_tibia" class="tibia"/>
            <geom class="link" fromto="0 0 0 0 0 -0.11" mass="0.035"/>
            <geom name="rm_toe" class="foot" pos="0 0 -0.11" mass="0.015"/>
            <site name="rm_foot" pos="0 0 -0.11" size="0.004"/>
          </body>
        </body>
      </body>
      <body name="lm_coxa" pos="0.0 0.08 0" euler="0 0 1.570796327">
        <joint name="lm_coxa" class="coxa"/>
        <geom class="link" fromto="0 0 0 0.04 0 0" mass="0.05"/>
        <body name="lm_femur" pos="0.04 0 0">
          <joint name="lm_femur" class="femur"/>
          <geom class="link" fromto="0 0 0 0.07 0 0" mass="0.05"/>
          <body name="lm_tibia" pos="0.07 0 0">
            <joint name="lm_tibia" class="tibia"/>
            <geom class="link" fromto="0 0 0 0 0 -0.11" mass="0.035"/>
            <geom name="lm_toe" class="foot" pos="0 0 -0.11" mass="0.015"/>
            <site name="lm_foot" pos="0 0 -0.11" size="0.004"/>
          </body>
        </body>
      </body>
      <body name="rh_coxa" pos="-0.12 -0.07 0" euler="0 0 -2.356194490">
        <joint name="rh_coxa" class="coxa"/>
        <geom class="link" fromto="0 0 0 0.04 0 0" mass="0.05"/>
        <body name="rh_femur" pos="0.04 0 0">
          <joint name="rh_femur" class="femur"/>
          <geom class="link" fromto="0 0 0 0.07 0 0" mass="0.05"/>
          <body name="rh_tibia" pos="0.07 0 0">
            <joint name="rh_tibia" class="tibia"/>
            <geom class="link" fromto="0 0 0 0 0 -0.11" mass="0.035"/>
            <geom name="rh_toe" class="foot" pos="0 0 -0.11" mass="0.015"/>
            <site name="rh_foot" pos="0 0 -0.11" size="0.004"/>
          </body>
        </body>
      </body>
      <body name="lh_coxa" pos="-0.12 0.07 0" euler="0 0 2.356194490">
        <joint name="lh_coxa" class="coxa"/>
        <geom class="link" fromto="0 0 0 0.04 0 0" mass="0.05"/>
        <body name="lh_femur" pos="0.04 0 0">
          <joint name="lh_femur" class="femur"/>
          <geom class="link" fromto="0 0 0 0.07 0 0" mass="0.05"/>
          <body name="lh_tibia" pos="0.07 0 0">
            <joint name="lh_tibia" class="tibia"/>
            <geom class="link" fromto="0 0 0 0 0 -0.11" mass="0.035"/>
            <geom name="lh_toe" class="foot" pos="0 0 -0.11" mass="0.015"/>
            <site name="lh_foot" pos="0 0 -0.11" size="0.004"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="rf_coxa" joint="rf_coxa"/>
    <motor name="rf_femur" joint="rf_femur"/>
    <motor name="rf_tibia" joint="rf_tibia"/>
    <motor name="lf_coxa" joint="lf_coxa"/>
    <motor name="lf_femur" joint="lf_femur"/>
    <motor name="lf_tibia" joint="lf_tibia"/>
    <motor name="rm_coxa" joint="rm_coxa"/>
    <motor name="rm_femur" joint="rm_femur"/>
    <motor name="rm_tibia" joint="rm_tibia"/>
    <motor name="lm_coxa" joint="lm_coxa"/>
    <motor name="lm_femur" joint="lm_femur"/>
    <motor name="lm_tibia" joint="lm_tibia"/>
    <motor name="rh_coxa" joint="rh_coxa"/>
    <motor name="rh_femur" joint="rh_femur"/>
    <motor name="rh_tibia" joint="rh_tibia"/>
    <motor name="lh_coxa" joint="lh_coxa"/>
    <motor name="lh_femur" joint="lh_femur"/>
    <motor name="lh_tibia" joint="lh_tibia"/>
  </actuator>
  <keyframe>
    <key name="home" qpos="0 0 0.14 1 0 0 0 0 0.15 -0.15 0 0.15 -0.15 0 0.15 -0.15 0 0.15 -0.15 0 0.15 -0.15 0 0.15 -0.15"/>
  </keyframe>
</mujoco>
