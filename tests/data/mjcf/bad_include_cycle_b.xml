<mujoco>
  <worldbody>
    <geom type="plane" size="1 1 0.1"/>
  </worldbody>
  <include file="bad_include_cycle_a.xml"/>
</mujoco>
