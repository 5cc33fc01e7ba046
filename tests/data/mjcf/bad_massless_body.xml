<mujoco>
  <worldbody>
    <body name="base">
      <geom size="0.1"/>
      <body name="ghost" pos="0 0 1">
        <joint name="ghost_joint"/>
      </body>
    </body>
  </worldbody>
</mujoco>
