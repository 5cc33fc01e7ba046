<mujoco>
  <worldbody>
    <body>
      <geom size="0.1"/>
      <joint name="spin" axis="0 0 0"/>
    </body>
  </worldbody>
</mujoco>
