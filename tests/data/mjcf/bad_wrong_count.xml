<mujoco>
  <worldbody>
    <body>
      <joint axis="0 1"/>
      <geom size="0.1"/>
    </body>
  </worldbody>
</mujoco>
