<!--
  The project's G1 standing on a flat floor at z = 0. Load this one to simulate; load
  g1_29dof.xml alone for kinematics.
-->
<mujoco model="rfb_g1_29dof_scene">
  <include file="g1_29dof.xml"/>

  <worldbody>
    <light name="sun" pos="0 0 3" dir="0 0 -1" directional="true"/>
    <!-- The floor is collision group 1 (environment). conaffinity 127 has every group bit of the
         robot set, so the pair passes both MuJoCo's and Bullet's filters (see g1_29dof.xml).
         friction 1.0 matches the robot's shapes: MuJoCo's max(1, 1) = Bullet's 1 * 1 = 1. -->
    <geom name="floor" type="plane" size="0 0 0.05" contype="1" conaffinity="127" condim="3"
          friction="1 0.005 0.0001" rgba="0.35 0.4 0.45 1"/>
  </worldbody>
</mujoco>
