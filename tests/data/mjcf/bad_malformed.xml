<mujoco>
  <worldbody>
    <body name="a">
      <geom size="0.1">
    </body>
  </worldbody>
</mujoco>
