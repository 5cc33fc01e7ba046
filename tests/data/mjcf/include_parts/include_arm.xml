<mujoco>
  <!-- Included by include_main.xml inside a body. -->
  <body name="included_arm" pos="0.2 0 0" childclass="arm">
    <joint name="included_joint" axis="0 1 0"/>
    <geom/>
    <include file="include_parts/include_hand.xml"/>
  </body>
</mujoco>
