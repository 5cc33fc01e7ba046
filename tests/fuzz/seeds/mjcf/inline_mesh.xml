<mujoco>
  <compiler exactmeshinertia="false" fusestatic="true"/>
  <asset>
    <mesh name="tetra" vertex="0 0 0  1 0 0  0 1 0  0 0 1" face="0 2 1  0 1 3  0 3 2  1 2 3" scale="0.1 0.2 0.1"/>
    <mesh name="mirror" vertex="0 0 0  1 0 0  0 1 0  0 0 1" face="0 2 1  0 1 3  0 3 2  1 2 3" scale="-0.1 0.1 0.1"/>
  </asset>
  <worldbody>
    <body name="a"><freejoint/><geom type="mesh" mesh="tetra" pos="0.1 0 0" euler="10 20 30"/>
      <body name="static"><geom type="box" mesh="mirror"/><site name="s" pos="0 0 0.1"/></body>
    </body>
  </worldbody>
</mujoco>
