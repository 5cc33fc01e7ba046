<mujoco>
  <worldbody>
    <body>
      <joint/>
      <geom size="0.1" pos="0 nan 0"/>
    </body>
  </worldbody>
</mujoco>
