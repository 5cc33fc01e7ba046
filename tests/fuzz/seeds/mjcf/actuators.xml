<mujoco>
  <option timestep="0.005" integrator="implicitfast" iterations="10" cone="elliptic"/>
  <default><motor ctrlrange="-1 1"/><default class="pd"><position kp="40" kv="2" forcerange="-50 50"/></default></default>
  <worldbody>
    <body name="arm"><joint name="shoulder" range="-90 90" actuatorfrcrange="-20 20"/>
      <geom type="cylinder" size="0.03 0.2" mass="1"/>
      <body name="hand" pos="0 0 0.4"><joint name="wrist" type="slide" range="0 0.1"/><geom type="ellipsoid" size="0.05 0.04 0.03"/></body>
    </body>
  </worldbody>
  <contact><exclude body1="arm" body2="hand"/></contact>
  <actuator>
    <motor joint="shoulder" gear="10"/>
    <position joint="wrist" class="pd"/>
    <position joint="shoulder" kp="10" dampratio="1" inheritrange="0.8"/>
    <velocity joint="wrist" kv="3"/>
    <general joint="shoulder" gainprm="5" biastype="affine" biasprm="0 -5 -0.5"/>
  </actuator>
  <keyframe><key name="home" time="0" qpos="0.1 0.05" ctrl="0 0 0 0 0"/><key/></keyframe>
</mujoco>
