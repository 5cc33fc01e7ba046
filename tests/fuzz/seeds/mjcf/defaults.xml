<mujoco>
  <compiler angle="radian" eulerseq="zyx" autolimits="true" inertiafromgeom="auto" boundmass="0.001"/>
  <default>
    <joint damping="1" armature="0.01"/>
    <default class="leg">
      <joint range="-1 1" stiffness="2"/>
      <geom type="capsule" size="0.05" friction="0.8 0.01"/>
      <default class="foot"><geom type="box" size="0.1 0.05 0.02" condim="3" priority="1"/></default>
    </default>
  </default>
  <worldbody>
    <body name="pelvis" pos="0 0 1" childclass="leg">
      <freejoint/>
      <inertial pos="0 0 0" mass="5" diaginertia="0.1 0.1 0.1"/>
      <body name="thigh" euler="0.1 0 0"><joint name="hip" axis="0 1 0"/><geom fromto="0 0 0 0 0 -0.4"/>
        <body name="foot" pos="0 0 -0.45" xyaxes="1 0 0 0 1 0"><joint name="ankle" type="ball" range="0 0.5"/><geom class="foot"/></body>
      </body>
    </body>
  </worldbody>
</mujoco>
