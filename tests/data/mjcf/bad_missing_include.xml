<mujoco>
  <worldbody>
    <include file="no_such_part.xml"/>
  </worldbody>
</mujoco>
