<mujoco>
  <default>
    <default class="leg"><joint damping="1"/></default>
  </default>
  <worldbody>
    <body>
      <joint class="arm"/>
      <geom size="0.1"/>
    </body>
  </worldbody>
</mujoco>
