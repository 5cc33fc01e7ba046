<mujoco model="include_main">
  <!-- Includes resolve relative to this file's directory, nested ones too. -->
  <include file="include_defaults.xml"/>
  <worldbody>
    <body name="base">
      <freejoint/>
      <geom type="box" size="0.1 0.1 0.1"/>
      <include file="include_parts/include_arm.xml"/>
    </body>
  </worldbody>
</mujoco>
