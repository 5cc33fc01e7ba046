<mujoco>
  <worldbody>
    <body pos="0 zero 1">
      <geom size="0.1"/>
    </body>
  </worldbody>
</mujoco>
