<!-- A mammal-like quadruped for cpgait's import tests (issue 16): 12 kg, roll-pitch-pitch legs
     (abduction about x, hip and knee pitch about +y), knees back, a home keyframe standing 0.30 m
     high with the feet under the hips; torque motors (no position servos). -->
<mujoco model="dog12">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.002" integrator="implicitfast"/>
  <default>
    <joint damping="0.5" armature="0.01"/>
    <motor ctrlrange="-30 30"/>
    <default class="abduct"><joint axis="1 0 0" range="-0.6 0.6"/></default>
    <default class="hip"><joint axis="0 1 0" range="-1.6 1.6"/></default>
    <default class="knee"><joint axis="0 1 0" range="-2.7 -0.3"/></default>
    <default class="link"><geom type="capsule" rgba="0.8 0.5 0.2 1"/></default>
    <default class="foot"><geom type="sphere" size="0.02" friction="1 0.005 0.0001" rgba="0.1 0.1 0.1 1"/></default>
  </default>
  <worldbody>
    <body name="torso" pos="0 0 0.4">
      <freejoint name="root"/>
      <geom name="torso" type="box" size="0.25 0.11 0.05" mass="8" rgba="0.3 0.4 0.6 1"/>
      <body name="rf_hip" pos="0.2 -0.1 0">
        <joint name="rf_abduct" class="abduct"/>
        <geom class="link" fromto="0 0 0 0 0 -0.04" size="0.03" mass="0.3"/>
        <body name="rf_thigh" pos="0 0 -0.04">
          <joint name="rf_hip" class="hip"/>
          <geom class="link" fromto="0 0 0 0 0 -0.2" size="0.025" mass="0.5"/>
          <body name="rf_calf" pos="0 0 -0.2">
            <joint name="rf_knee" class="knee"/>
            <geom class="link" fromto="0 0 0 0 0 -0.18" size="0.015" mass="0.17"/>
            <geom name="rf_toe" class="foot" pos="0 0 -0.2" mass="0.03"/>
            <site name="rf_foot" pos="0 0 -0.2" size="0.005"/>
          </body>
        </body>
      </body>
      <body name="lh_hip" pos="-0.2 0.1 0">
        <joint name="lh_abduct" class="abduct"/>
        <geom class="link" fromto="0 0 0 0 0 -0.04" size="0.03" mass="0.3"/>
        <body name="lh_thigh" pos="0 0 -0.04">
          <joint name="lh_hip" class="hip"/>
          <geom class="link" fromto="0 0 0 0 0 -0.2" size="0.025" mass="0.5"/>
          <body name="lh_calf" pos="0 0 -0.2">
            <joint name="lh_knee" class="knee"/>
            <geom class="link" fromto="0 0 0 0 0 -0.18" size="0.015" mass="0.17"/>
            <geom name="lh_toe" class="foot" pos="0 0 -0.2" mass="0.03"/>
            <site name="lh_foot" pos="0 0 -0.2" size="0.005"/>
          </body>
        </body>
      </body>
      <body name="lf_hip" pos="0.2 0.1 0">
        <joint name="lf_abduct" class="abduct"/>
        <geom class="link" fromto="0 0 0 0 0 -0.04" size="0.03" mass="0.3"/>
        <body name="lf_thigh" pos="0 0 -0.04">
          <joint name="lf_hip" class="hip"/>
          <geom class="link" fromto="0 0 0 0 0 -0.2" size="0.025" mass="0.5"/>
          <body name="lf_calf" pos="0 0 -0.2">
            <joint name="lf_knee" class="knee"/>
            <geom class="link" fromto="0 0 0 0 0 -0.18" size="0.015" mass="0.17"/>
            <geom name="lf_toe" class="foot" pos="0 0 -0.2" mass="0.03"/>
            <site name="lf_foot" pos="0 0 -0.2" size="0.005"/>
          </body>
        </body>
      </body>
      <body name="rh_hip" pos="-0.2 -0.1 0">
        <joint name="rh_abduct" class="abduct"/>
        <geom class="link" fromto="0 0 0 0 0 -0.04" size="0.03" mass="0.3"/>
        <body name="rh_thigh" pos="0 0 -0.04">
          <joint name="rh_hip" class="hip"/>
          <geom class="link" fromto="0 0 0 0 0 -0.2" size="0.025" mass="0.5"/>
          <body name="rh_calf" pos="0 0 -0.2">
            <joint name="rh_knee" class="knee"/>
            <geom class="link" fromto="0 0 0 0 0 -0.18" size="0.015" mass="0.17"/>
            <geom name="rh_toe" class="foot" pos="0 0 -0.2" mass="0.03"/>
            <site name="rh_foot" pos="0 0 -0.2" size="0.005"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="rf_abduct" joint="rf_abduct"/>
    <motor name="rf_hip" joint="rf_hip"/>
    <motor name="rf_knee" joint="rf_knee"/>
    <motor name="lh_abduct" joint="lh_abduct"/>
    <motor name="lh_hip" joint="lh_hip"/>
    <motor name="lh_knee" joint="lh_knee"/>
    <motor name="lf_abduct" joint="lf_abduct"/>
    <motor name="lf_hip" joint="lf_hip"/>
    <motor name="lf_knee" joint="lf_knee"/>
    <motor name="rh_abduct" joint="rh_abduct"/>
    <motor name="rh_hip" joint="rh_hip"/>
    <motor name="rh_knee" joint="rh_knee"/>
  </actuator>
  <keyframe>
    <key name="home" qpos="0 0 0.322 1 0 0 0 0 0.863212 -1.726424 0 0.863212 -1.726424 0 0.863212 -1.726424 0 0.863212 -1.726424"/>
  </keyframe>
</mujoco>
