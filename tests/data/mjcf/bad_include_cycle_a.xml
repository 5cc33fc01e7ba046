<mujoco>
  <include file="bad_include_cycle_b.xml"/>
</mujoco>
