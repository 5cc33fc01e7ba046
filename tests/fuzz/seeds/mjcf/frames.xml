<mujoco>
  <worldbody>
    <frame pos="0 0 1" axisangle="0 0 1 90">
      <body name="b" zaxis="1 0 0"><joint/><geom type="sphere" size="0.1"/>
        <frame euler="0 90 0"><geom type="box" size="0.1 0.2 0.3" pos="0 0 0.5"/><site name="tip" pos="0 0 1"/></frame>
      </body>
    </frame>
  </worldbody>
  <sensor><framepos objtype="site" objname="tip"/></sensor>
  <visual><global offwidth="100"/></visual>
</mujoco>
