<mujoco>
  <default>
    <default class="arm"><joint damping="0.7"/><geom type="capsule" size="0.02 0.1"/></default>
  </default>
</mujoco>
