<mujoco>
  <compiler meshdir="meshes"/>
  <asset>
    <mesh name="gone" file="no_such_mesh.stl"/>
  </asset>
  <worldbody>
    <body><freejoint/><geom type="mesh" mesh="gone"/></body>
  </worldbody>
</mujoco>
