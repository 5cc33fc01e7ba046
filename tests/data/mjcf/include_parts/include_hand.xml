<mujoco>
  <body name="nested_hand" pos="0 0 -0.2">
    <joint axis="1 0 0"/>
    <geom type="sphere" size="0.03"/>
  </body>
</mujoco>
