<!--
  RoboForge Bench's own Unitree G1, 29 DoF, hardware revision 1.0.

  What is in here
    - Kinematics of rev_1_0: the same 30 bodies, body frames, joint names, axes and joint order as
      the public rev_1_0 models (nq = 36, nv = 35, nu = 29). qpos: floating base (x y z, quat w x y z),
      left leg (hip pitch, roll, yaw, knee, ankle pitch, roll), right leg, waist (yaw, roll, pitch),
      left arm (shoulder pitch, roll, yaw, elbow, wrist roll, pitch, yaw), right arm.
    - Inertials (mass, centre of mass, principal inertia) of rev_1_0; total 33.341 kg.
    - Per-joint rotor armature, and one PD position actuator per joint with the project's default
      gains and torque limits (see "Motors" below).
    - Collision geometry built from primitives only (spheres and capsules), so no mesh file is needed.
      The shapes are sized to the bounding boxes of Unitree's link meshes. A user who has the meshes
      can load Unitree's own files instead; the kinematics and inertials are the same.
    - A keyframe "stand" and sites for the bodies the metrics and the retargeter use.

  Written for MuJoCo 2.2.2 and newer as it is: every limit carries an explicit limited="true"
  (ctrllimited, forcelimited), so the file means the same with autolimits on or off; there are no
  MuJoCo 3-only attributes. Angles are radians. The robot only: scene.xml adds a floor.
-->
<mujoco model="rfb_g1_29dof">
  <!-- inertiafromgeom="false": masses come from the <inertial> elements only; collision shapes
       carry no mass, whatever their size. -->
  <compiler angle="radian" inertiafromgeom="false"/>

  <!-- 5 ms steps as in the training recipe (REFERENCES.md section 4). "implicit" treats the PD
       damping and joint damping implicitly, which keeps the light wrist links stable at 5 ms. -->
  <option timestep="0.005" gravity="0 0 -9.81" integrator="implicit"/>

  <default>
    <default class="g1">
      <!-- Joints: every hinge is range-limited. damping 0.05 N m s/rad is a small passive
           gear-train loss (under 6 % of the smallest PD kv below, 0.91), enough to bleed off
           residual motion of an unloaded joint. frictionloss stays 0: MuJoCo solves it as a constraint and
           btMultiBody has no counterpart, so it would be a cross-engine difference, not physics
           we know. -->
      <joint type="hinge" limited="true" damping="0.05" frictionloss="0"/>

      <!-- Contact material. One sliding friction, 1.0, on every robot shape; scene.xml gives the
           floor 1.0 too. MuJoCo combines a pair by taking the maximum, Bullet by multiplying:
           with both sides at 1.0 both engines see mu = 1.0, so no priority or combiner is
           needed. condim 3: sliding friction, no torsional or rolling friction. -->
      <geom condim="3" friction="1 0.005 0.0001" margin="0" rgba="0.62 0.64 0.68 1"/>

      <site type="sphere" size="0.01" group="4" rgba="0.9 0.2 0.2 1"/>

      <!-- Motors. A PD position servo: torque = clip(kp (target - q) - kv qdot, -effort, effort),
           with kp = armature w^2 and kv = 2 zeta armature w, w = 2 pi 10 rad/s, zeta = 2
           (REFERENCES.md section 4), effort = the motor's peak torque (section 3).
           MuJoCo 2.2.2's <position> has no kv, so each servo is written as the <general>
           actuator that <position kp kv> stands for in newer MuJoCo: fixed gain kp, affine bias
           (0, -kp, -kv). One class per motor type sets armature, gains and torque limit together;
           ctrlrange (the target) is each joint's range. -->
      <general gaintype="fixed" biastype="affine" ctrllimited="true" forcelimited="true"/>

      <!-- Unitree 7520-14: hip pitch, hip yaw, waist yaw. 88 N m. -->
      <default class="motor_7520_14">
        <joint armature="0.01017752004"/>
        <general gainprm="40.179239" biasprm="0 -40.179239 -2.557890" forcerange="-88 88"/>
      </default>
      <!-- Unitree 7520-22: hip roll, knee. 139 N m. -->
      <default class="motor_7520_22">
        <joint armature="0.025101925"/>
        <general gainprm="99.098428" biasprm="0 -99.098428 -6.308802" forcerange="-139 139"/>
      </default>
      <!-- Two 5020s through a linkage: ankle pitch and roll, waist roll and pitch. 50 N m. -->
      <default class="motor_5020_dual">
        <joint armature="0.00721945"/>
        <general gainprm="28.501246" biasprm="0 -28.501246 -1.814446" forcerange="-50 50"/>
      </default>
      <!-- Unitree 5020: shoulder pitch, roll, yaw, elbow, wrist roll. 25 N m. -->
      <default class="motor_5020">
        <joint armature="0.003609725"/>
        <general gainprm="14.250623" biasprm="0 -14.250623 -0.907223" forcerange="-25 25"/>
      </default>
      <!-- Unitree 4010: wrist pitch and yaw. 5 N m. -->
      <default class="motor_4010">
        <joint armature="0.00425"/>
        <general gainprm="16.778327" biasprm="0 -16.778327 -1.068142" forcerange="-5 5"/>
      </default>

      <!-- Collision groups. contype is the one bit naming a shape's group, conaffinity the set of
           groups it touches:
              1 environment (the floor)    2 pelvis    4 torso and head
              8 left leg    16 right leg    32 left arm    64 right arm
           The relation is symmetric, so MuJoCo's test (contype1 & conaffinity2) ||
           (contype2 & conaffinity1) and Bullet's filter (group1 & mask2) && (group2 & mask1)
           accept exactly the same pairs (the floor needs conaffinity with every bit: scene.xml).
           Every shape touches the environment. Self-collision is on between limbs: legs with each
           other and with the torso, arms with everything but their own arm. Excluded: shapes of
           the same limb (their approximate shapes overlap at every joint), pelvis with the legs
           (the hip motors sit inside the pelvis shape), pelvis with torso (waist). A backend may
           still switch self-collision off as a whole for speed. -->
      <default class="pelvis_shape">
        <geom contype="2" conaffinity="97"/>
      </default>
      <default class="torso_shape">
        <geom contype="4" conaffinity="121"/>
      </default>
      <default class="left_leg">
        <geom contype="8" conaffinity="117"/>
      </default>
      <default class="right_leg">
        <geom contype="16" conaffinity="109"/>
      </default>
      <default class="left_arm">
        <geom contype="32" conaffinity="95"/>
      </default>
      <default class="right_arm">
        <geom contype="64" conaffinity="63"/>
      </default>
    </default>
  </default>

  <!--
    Feet. Each sole is four spheres, r = 15 mm, one under each corner of the foot, their bottoms on
    the sole plane z = -35 mm of the ankle roll frame (where the foot mesh ends); together they
    span the mesh's footprint (x -65..140 mm, y +-37 mm). Why spheres: a sphere on a plane is one
    exact analytic contact in both MuJoCo and Bullet, with a normal that never flips, whereas
    a capsule or box lying flat on a plane is a line or face contact that Bullet approximates
    with a manifold of a few points gathered over several steps, which jitters when the shape is
    as thin as the 1 cm foot capsules of other G1 models and the step is 5 ms. A flat sole on flat ground touches only at its corners
    anyway, so four corner points carry the same support polygon; 15 mm rather than a few mm gives
    a smooth rolling edge when the foot tilts and room for the ~5 mm a foot can sink in one 5 ms
    step of a hard landing.
  -->
  <worldbody>
    <body name="pelvis" pos="0 0 0.793" childclass="g1">
      <inertial pos="0 0 -0.07605" quat="1 0 -0.000399148 0" mass="3.813"
                diaginertia="0.010549 0.0093089 0.0079184"/>
      <freejoint name="floating_base_joint"/>
      <geom name="pelvis_shape" class="pelvis_shape" type="capsule" size="0.07"
            fromto="0 -0.02 -0.08  0 0.02 -0.08"/>
      <site name="pelvis" pos="0 0 0"/>
      <site name="imu_in_pelvis" pos="0.04525 0 -0.08339" size="0.005"/>

      <!-- ===================== left leg ===================== -->
      <body name="left_hip_pitch_link" pos="0 0.064452 -0.1027" childclass="left_leg">
        <inertial pos="0.002741 0.047791 -0.02606" quat="0.954862 0.293964 0.0302556 0.030122"
                  mass="1.35" diaginertia="0.00181517 0.00153422 0.00116212"/>
        <joint name="left_hip_pitch_joint" class="motor_7520_14" axis="0 1 0" range="-2.5307 2.8798"/>
        <body name="left_hip_roll_link" pos="0 0.052 -0.030465" quat="0.996179 0 -0.0873386 0">
          <inertial pos="0.029812 -0.001045 -0.087934" quat="0.977808 -1.97119e-05 0.205576 -0.0403793"
                    mass="1.52" diaginertia="0.00254986 0.00241169 0.00148755"/>
          <joint name="left_hip_roll_joint" class="motor_7520_22" axis="1 0 0" range="-0.5236 2.9671"/>
          <!-- hip roll motor housing -->
          <geom name="left_hip_shape" type="capsule" size="0.05" fromto="0.027 0 0  0.027 0 -0.07"/>
          <site name="left_hip_roll" pos="0 0 0"/>
          <body name="left_hip_yaw_link" pos="0.025001 0 -0.12412">
            <inertial pos="-0.057709 -0.010981 -0.15078" quat="0.600598 0.15832 0.223482 0.751181"
                      mass="1.702" diaginertia="0.00776166 0.00717575 0.00160139"/>
            <joint name="left_hip_yaw_joint" class="motor_7520_14" axis="0 0 1" range="-2.7576 2.7576"/>
            <!-- thigh, slanting back towards the knee -->
            <geom name="left_thigh_shape" type="capsule" size="0.05" fromto="0 0 -0.03  -0.07 0 -0.17"/>
            <body name="left_knee_link" pos="-0.078273 0.0021489 -0.17734" quat="0.996179 0 0.0873386 0">
              <inertial pos="0.005457 0.003964 -0.12074" quat="0.923418 -0.0327699 0.0158246 0.382067"
                        mass="1.932" diaginertia="0.0113804 0.0112778 0.00146458"/>
              <joint name="left_knee_joint" class="motor_7520_22" axis="0 1 0" range="-0.087267 2.8798"/>
              <!-- shin: thick upper part (knee motor), thin lower part (ankle linkage) -->
              <geom name="left_shin_shape" type="capsule" size="0.042" fromto="0.012 0 -0.01  0.01 0 -0.16"/>
              <geom name="left_lower_shin_shape" type="capsule" size="0.03" fromto="0.01 0 -0.16  0.005 0 -0.25"/>
              <site name="left_knee" pos="0 0 0"/>
              <body name="left_ankle_pitch_link" pos="0 -9.4445e-05 -0.30001">
                <inertial pos="-0.007269 0 0.011137" quat="0.603053 0.369225 0.369225 0.603053"
                          mass="0.074" diaginertia="1.89e-05 1.40805e-05 6.9195e-06"/>
                <joint name="left_ankle_pitch_joint" class="motor_5020_dual" axis="0 1 0" range="-0.87267 0.5236"/>
                <body name="left_ankle_roll_link" pos="0 0 -0.017558">
                  <inertial pos="0.026505 0 -0.016425" quat="-0.000481092 0.728482 -0.000618967 0.685065"
                            mass="0.608" diaginertia="0.00167218 0.0016161 0.000217621"/>
                  <joint name="left_ankle_roll_joint" class="motor_5020_dual" axis="1 0 0" range="-0.2618 0.2618"/>
                  <geom name="left_heel_outer" type="sphere" size="0.015" pos="-0.05 0.022 -0.02"/>
                  <geom name="left_heel_inner" type="sphere" size="0.015" pos="-0.05 -0.022 -0.02"/>
                  <geom name="left_toe_outer" type="sphere" size="0.015" pos="0.125 0.022 -0.02"/>
                  <geom name="left_toe_inner" type="sphere" size="0.015" pos="0.125 -0.022 -0.02"/>
                  <site name="left_ankle_roll" pos="0 0 0"/>
                  <!-- on the sole plane: centre of the four contact points, heel, and a toe point
                       10 cm ahead of the ankle axis (the retargeter's foot target) -->
                  <site name="left_sole" pos="0.0375 0 -0.035" size="0.005"/>
                  <site name="left_heel" pos="-0.05 0 -0.035" size="0.005"/>
                  <site name="left_toe" pos="0.1 0 -0.035" size="0.005"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>

      <!-- ===================== right leg (mirror of the left in y) ===================== -->
      <body name="right_hip_pitch_link" pos="0 -0.064452 -0.1027" childclass="right_leg">
        <inertial pos="0.002741 -0.047791 -0.02606" quat="0.954862 -0.293964 0.0302556 -0.030122"
                  mass="1.35" diaginertia="0.00181517 0.00153422 0.00116212"/>
        <joint name="right_hip_pitch_joint" class="motor_7520_14" axis="0 1 0" range="-2.5307 2.8798"/>
        <body name="right_hip_roll_link" pos="0 -0.052 -0.030465" quat="0.996179 0 -0.0873386 0">
          <inertial pos="0.029812 0.001045 -0.087934" quat="0.977808 1.97119e-05 0.205576 0.0403793"
                    mass="1.52" diaginertia="0.00254986 0.00241169 0.00148755"/>
          <joint name="right_hip_roll_joint" class="motor_7520_22" axis="1 0 0" range="-2.9671 0.5236"/>
          <geom name="right_hip_shape" type="capsule" size="0.05" fromto="0.027 0 0  0.027 0 -0.07"/>
          <site name="right_hip_roll" pos="0 0 0"/>
          <body name="right_hip_yaw_link" pos="0.025001 0 -0.12412">
            <inertial pos="-0.057709 0.010981 -0.15078" quat="0.751181 0.223482 0.15832 0.600598"
                      mass="1.702" diaginertia="0.00776166 0.00717575 0.00160139"/>
            <joint name="right_hip_yaw_joint" class="motor_7520_14" axis="0 0 1" range="-2.7576 2.7576"/>
            <geom name="right_thigh_shape" type="capsule" size="0.05" fromto="0 0 -0.03  -0.07 0 -0.17"/>
            <body name="right_knee_link" pos="-0.078273 -0.0021489 -0.17734" quat="0.996179 0 0.0873386 0">
              <inertial pos="0.005457 -0.003964 -0.12074" quat="0.923439 0.0345276 0.0116333 -0.382012"
                        mass="1.932" diaginertia="0.011374 0.0112843 0.00146452"/>
              <joint name="right_knee_joint" class="motor_7520_22" axis="0 1 0" range="-0.087267 2.8798"/>
              <geom name="right_shin_shape" type="capsule" size="0.042" fromto="0.012 0 -0.01  0.01 0 -0.16"/>
              <geom name="right_lower_shin_shape" type="capsule" size="0.03" fromto="0.01 0 -0.16  0.005 0 -0.25"/>
              <site name="right_knee" pos="0 0 0"/>
              <body name="right_ankle_pitch_link" pos="0 9.4445e-05 -0.30001">
                <inertial pos="-0.007269 0 0.011137" quat="0.603053 0.369225 0.369225 0.603053"
                          mass="0.074" diaginertia="1.89e-05 1.40805e-05 6.9195e-06"/>
                <joint name="right_ankle_pitch_joint" class="motor_5020_dual" axis="0 1 0" range="-0.87267 0.5236"/>
                <body name="right_ankle_roll_link" pos="0 0 -0.017558">
                  <inertial pos="0.026505 0 -0.016425" quat="0.000481092 0.728482 0.000618967 0.685065"
                            mass="0.608" diaginertia="0.00167218 0.0016161 0.000217621"/>
                  <joint name="right_ankle_roll_joint" class="motor_5020_dual" axis="1 0 0" range="-0.2618 0.2618"/>
                  <geom name="right_heel_outer" type="sphere" size="0.015" pos="-0.05 -0.022 -0.02"/>
                  <geom name="right_heel_inner" type="sphere" size="0.015" pos="-0.05 0.022 -0.02"/>
                  <geom name="right_toe_outer" type="sphere" size="0.015" pos="0.125 -0.022 -0.02"/>
                  <geom name="right_toe_inner" type="sphere" size="0.015" pos="0.125 0.022 -0.02"/>
                  <site name="right_ankle_roll" pos="0 0 0"/>
                  <site name="right_sole" pos="0.0375 0 -0.035" size="0.005"/>
                  <site name="right_heel" pos="-0.05 0 -0.035" size="0.005"/>
                  <site name="right_toe" pos="0.1 0 -0.035" size="0.005"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>

      <!-- ===================== waist, torso, head ===================== -->
      <body name="waist_yaw_link" childclass="torso_shape">
        <inertial pos="0.003494 0.000233 0.018034" quat="0.289697 0.591001 -0.337795 0.672821"
                  mass="0.214" diaginertia="0.000163531 0.000107714 0.000102205"/>
        <joint name="waist_yaw_joint" class="motor_7520_14" axis="0 0 1" range="-2.618 2.618"/>
        <body name="waist_roll_link" pos="-0.0039635 0 0.044">
          <inertial pos="0 2.3e-05 0" quat="0.5 0.5 -0.5 0.5" mass="0.086"
                    diaginertia="8.245e-06 7.079e-06 6.339e-06"/>
          <joint name="waist_roll_joint" class="motor_5020_dual" axis="1 0 0" range="-0.52 0.52"/>
          <body name="torso_link">
            <!-- the torso inertial includes the head and the chest logo plate -->
            <inertial pos="0.00203158 0.000339683 0.184568" quat="0.999803 -6.03319e-05 0.0198256 0.00131986"
                      mass="7.818" diaginertia="0.121847 0.109825 0.0273735"/>
            <joint name="waist_pitch_joint" class="motor_5020_dual" axis="0 1 0" range="-0.52 0.52"/>
            <!-- trunk from the waist to the shoulder line, and the head -->
            <geom name="trunk_shape" type="capsule" size="0.085" fromto="0.01 0 0.05  0.01 0 0.22"/>
            <geom name="head_shape" type="sphere" size="0.075" pos="0.01 0 0.40"/>
            <site name="torso" pos="0 0 0"/>
            <site name="imu_in_torso" pos="-0.03959 -0.00224 0.14792" size="0.005"/>

            <!-- ===================== left arm ===================== -->
            <body name="left_shoulder_pitch_link" pos="0.0039563 0.10022 0.24778"
                  quat="0.990264 0.139201 1.38722e-05 -9.86868e-05" childclass="left_arm">
              <inertial pos="0 0.035892 -0.011628" quat="0.654152 0.0130458 -0.326267 0.68225"
                        mass="0.718" diaginertia="0.000465864 0.000432842 0.000406394"/>
              <joint name="left_shoulder_pitch_joint" class="motor_5020" axis="0 1 0" range="-3.0892 2.6704"/>
              <body name="left_shoulder_roll_link" pos="0 0.038 -0.013831" quat="0.990268 -0.139172 0 0">
                <inertial pos="-0.000227 0.00727 -0.063243" quat="0.701256 -0.0196223 -0.00710317 0.712604"
                          mass="0.643" diaginertia="0.000691311 0.000618011 0.000388977"/>
                <joint name="left_shoulder_roll_joint" class="motor_5020" axis="1 0 0" range="-1.5882 2.2515"/>
                <geom name="left_shoulder_shape" type="capsule" size="0.036" fromto="0 0.004 -0.02  0 0.004 -0.09"/>
                <site name="left_shoulder_roll" pos="0 0 0"/>
                <body name="left_shoulder_yaw_link" pos="0 0.00624 -0.1032">
                  <inertial pos="0.010773 -0.002949 -0.072009" quat="0.716879 -0.0964829 -0.0679942 0.687134"
                            mass="0.734" diaginertia="0.00106187 0.00103217 0.000400661"/>
                  <joint name="left_shoulder_yaw_joint" class="motor_5020" axis="0 0 1" range="-2.618 2.618"/>
                  <geom name="left_upper_arm_shape" type="capsule" size="0.034" fromto="0.005 0 -0.01  0.012 0 -0.075"/>
                  <body name="left_elbow_link" pos="0.015783 0 -0.080518">
                    <inertial pos="0.064956 0.004454 -0.010062" quat="0.541765 0.636132 0.388821 0.388129"
                              mass="0.6" diaginertia="0.000443035 0.000421612 0.000259353"/>
                    <joint name="left_elbow_joint" class="motor_5020" axis="0 1 0" range="-1.0472 2.0944"/>
                    <geom name="left_forearm_shape" type="capsule" size="0.032" fromto="0.005 0 -0.008  0.085 0 -0.008"/>
                    <site name="left_elbow" pos="0 0 0"/>
                    <body name="left_wrist_roll_link" pos="0.1 0.00188791 -0.01">
                      <inertial pos="0.0171394 0.000537591 4.8864e-07" quat="0.575338 0.411667 -0.574906 0.411094"
                                mass="0.085445" diaginertia="5.48211e-05 4.96646e-05 3.57798e-05"/>
                      <joint name="left_wrist_roll_joint" class="motor_5020" axis="1 0 0" range="-1.97222 1.97222"/>
                      <body name="left_wrist_pitch_link" pos="0.038 0 0">
                        <inertial pos="0.0229999 -0.00111685 -0.00111658" quat="0.249998 0.661363 0.293036 0.643608"
                                  mass="0.48405" diaginertia="0.000430353 0.000429873 0.000164648"/>
                        <joint name="left_wrist_pitch_joint" class="motor_4010" axis="0 1 0" range="-1.61443 1.61443"/>
                        <geom name="left_wrist_shape" type="capsule" size="0.029" fromto="-0.01 0 0  0.05 0 0"/>
                        <body name="left_wrist_yaw_link" pos="0.046 0 0">
                          <inertial pos="0.0708244 0.000191745 0.00161742" quat="0.510571 0.526295 0.468078 0.493188"
                                    mass="0.254576" diaginertia="0.000646113 0.000559993 0.000147566"/>
                          <joint name="left_wrist_yaw_joint" class="motor_4010" axis="0 0 1" range="-1.61443 1.61443"/>
                          <!-- the rubber hand: a fat capsule over its bounding box -->
                          <geom name="left_hand_shape" type="capsule" size="0.04" fromto="0.075 -0.01 0.01  0.135 -0.01 0.01"/>
                          <site name="left_wrist_yaw" pos="0 0 0"/>
                          <site name="left_palm" pos="0.08 0 0" size="0.005"/>
                        </body>
                      </body>
                    </body>
                  </body>
                </body>
              </body>
            </body>

            <!-- ===================== right arm (mirror of the left in y) ===================== -->
            <body name="right_shoulder_pitch_link" pos="0.0039563 -0.10021 0.24778"
                  quat="0.990264 -0.139201 1.38722e-05 9.86868e-05" childclass="right_arm">
              <inertial pos="0 -0.035892 -0.011628" quat="0.68225 -0.326267 0.0130458 0.654152"
                        mass="0.718" diaginertia="0.000465864 0.000432842 0.000406394"/>
              <joint name="right_shoulder_pitch_joint" class="motor_5020" axis="0 1 0" range="-3.0892 2.6704"/>
              <body name="right_shoulder_roll_link" pos="0 -0.038 -0.013831" quat="0.990268 0.139172 0 0">
                <inertial pos="-0.000227 -0.00727 -0.063243" quat="0.712604 -0.00710317 -0.0196223 0.701256"
                          mass="0.643" diaginertia="0.000691311 0.000618011 0.000388977"/>
                <joint name="right_shoulder_roll_joint" class="motor_5020" axis="1 0 0" range="-2.2515 1.5882"/>
                <geom name="right_shoulder_shape" type="capsule" size="0.036" fromto="0 -0.004 -0.02  0 -0.004 -0.09"/>
                <site name="right_shoulder_roll" pos="0 0 0"/>
                <body name="right_shoulder_yaw_link" pos="0 -0.00624 -0.1032">
                  <inertial pos="0.010773 0.002949 -0.072009" quat="0.687134 -0.0679942 -0.0964829 0.716879"
                            mass="0.734" diaginertia="0.00106187 0.00103217 0.000400661"/>
                  <joint name="right_shoulder_yaw_joint" class="motor_5020" axis="0 0 1" range="-2.618 2.618"/>
                  <geom name="right_upper_arm_shape" type="capsule" size="0.034" fromto="0.005 0 -0.01  0.012 0 -0.075"/>
                  <body name="right_elbow_link" pos="0.015783 0 -0.080518">
                    <inertial pos="0.064956 -0.004454 -0.010062" quat="0.388129 0.388821 0.636132 0.541765"
                              mass="0.6" diaginertia="0.000443035 0.000421612 0.000259353"/>
                    <joint name="right_elbow_joint" class="motor_5020" axis="0 1 0" range="-1.0472 2.0944"/>
                    <geom name="right_forearm_shape" type="capsule" size="0.032" fromto="0.005 0 -0.008  0.085 0 -0.008"/>
                    <site name="right_elbow" pos="0 0 0"/>
                    <body name="right_wrist_roll_link" pos="0.1 -0.00188791 -0.01">
                      <inertial pos="0.0171394 -0.000537591 4.8864e-07" quat="0.411667 0.575338 -0.411094 0.574906"
                                mass="0.085445" diaginertia="5.48211e-05 4.96646e-05 3.57798e-05"/>
                      <joint name="right_wrist_roll_joint" class="motor_5020" axis="1 0 0" range="-1.97222 1.97222"/>
                      <body name="right_wrist_pitch_link" pos="0.038 0 0">
                        <inertial pos="0.0229999 0.00111685 -0.00111658" quat="0.643608 0.293036 0.661363 0.249998"
                                  mass="0.48405" diaginertia="0.000430353 0.000429873 0.000164648"/>
                        <joint name="right_wrist_pitch_joint" class="motor_4010" axis="0 1 0" range="-1.61443 1.61443"/>
                        <geom name="right_wrist_shape" type="capsule" size="0.029" fromto="-0.01 0 0  0.05 0 0"/>
                        <body name="right_wrist_yaw_link" pos="0.046 0 0">
                          <inertial pos="0.0708244 -0.000191745 0.00161742" quat="0.493188 0.468078 0.526295 0.510571"
                                    mass="0.254576" diaginertia="0.000646113 0.000559993 0.000147566"/>
                          <joint name="right_wrist_yaw_joint" class="motor_4010" axis="0 0 1" range="-1.61443 1.61443"/>
                          <geom name="right_hand_shape" type="capsule" size="0.04" fromto="0.075 0.01 0.01  0.135 0.01 0.01"/>
                          <site name="right_wrist_yaw" pos="0 0 0"/>
                          <site name="right_palm" pos="0.08 0 0" size="0.005"/>
                        </body>
                      </body>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <!-- One servo per joint, in qpos order; each is named after its joint. -->
  <actuator>
    <general name="left_hip_pitch_joint" joint="left_hip_pitch_joint" class="motor_7520_14" ctrlrange="-2.5307 2.8798"/>
    <general name="left_hip_roll_joint" joint="left_hip_roll_joint" class="motor_7520_22" ctrlrange="-0.5236 2.9671"/>
    <general name="left_hip_yaw_joint" joint="left_hip_yaw_joint" class="motor_7520_14" ctrlrange="-2.7576 2.7576"/>
    <general name="left_knee_joint" joint="left_knee_joint" class="motor_7520_22" ctrlrange="-0.087267 2.8798"/>
    <general name="left_ankle_pitch_joint" joint="left_ankle_pitch_joint" class="motor_5020_dual" ctrlrange="-0.87267 0.5236"/>
    <general name="left_ankle_roll_joint" joint="left_ankle_roll_joint" class="motor_5020_dual" ctrlrange="-0.2618 0.2618"/>
    <general name="right_hip_pitch_joint" joint="right_hip_pitch_joint" class="motor_7520_14" ctrlrange="-2.5307 2.8798"/>
    <general name="right_hip_roll_joint" joint="right_hip_roll_joint" class="motor_7520_22" ctrlrange="-2.9671 0.5236"/>
    <general name="right_hip_yaw_joint" joint="right_hip_yaw_joint" class="motor_7520_14" ctrlrange="-2.7576 2.7576"/>
    <general name="right_knee_joint" joint="right_knee_joint" class="motor_7520_22" ctrlrange="-0.087267 2.8798"/>
    <general name="right_ankle_pitch_joint" joint="right_ankle_pitch_joint" class="motor_5020_dual" ctrlrange="-0.87267 0.5236"/>
    <general name="right_ankle_roll_joint" joint="right_ankle_roll_joint" class="motor_5020_dual" ctrlrange="-0.2618 0.2618"/>
    <general name="waist_yaw_joint" joint="waist_yaw_joint" class="motor_7520_14" ctrlrange="-2.618 2.618"/>
    <general name="waist_roll_joint" joint="waist_roll_joint" class="motor_5020_dual" ctrlrange="-0.52 0.52"/>
    <general name="waist_pitch_joint" joint="waist_pitch_joint" class="motor_5020_dual" ctrlrange="-0.52 0.52"/>
    <general name="left_shoulder_pitch_joint" joint="left_shoulder_pitch_joint" class="motor_5020" ctrlrange="-3.0892 2.6704"/>
    <general name="left_shoulder_roll_joint" joint="left_shoulder_roll_joint" class="motor_5020" ctrlrange="-1.5882 2.2515"/>
    <general name="left_shoulder_yaw_joint" joint="left_shoulder_yaw_joint" class="motor_5020" ctrlrange="-2.618 2.618"/>
    <general name="left_elbow_joint" joint="left_elbow_joint" class="motor_5020" ctrlrange="-1.0472 2.0944"/>
    <general name="left_wrist_roll_joint" joint="left_wrist_roll_joint" class="motor_5020" ctrlrange="-1.97222 1.97222"/>
    <general name="left_wrist_pitch_joint" joint="left_wrist_pitch_joint" class="motor_4010" ctrlrange="-1.61443 1.61443"/>
    <general name="left_wrist_yaw_joint" joint="left_wrist_yaw_joint" class="motor_4010" ctrlrange="-1.61443 1.61443"/>
    <general name="right_shoulder_pitch_joint" joint="right_shoulder_pitch_joint" class="motor_5020" ctrlrange="-3.0892 2.6704"/>
    <general name="right_shoulder_roll_joint" joint="right_shoulder_roll_joint" class="motor_5020" ctrlrange="-2.2515 1.5882"/>
    <general name="right_shoulder_yaw_joint" joint="right_shoulder_yaw_joint" class="motor_5020" ctrlrange="-2.618 2.618"/>
    <general name="right_elbow_joint" joint="right_elbow_joint" class="motor_5020" ctrlrange="-1.0472 2.0944"/>
    <general name="right_wrist_roll_joint" joint="right_wrist_roll_joint" class="motor_5020" ctrlrange="-1.97222 1.97222"/>
    <general name="right_wrist_pitch_joint" joint="right_wrist_pitch_joint" class="motor_4010" ctrlrange="-1.61443 1.61443"/>
    <general name="right_wrist_yaw_joint" joint="right_wrist_yaw_joint" class="motor_4010" ctrlrange="-1.61443 1.61443"/>
  </actuator>

  <!--
    "stand": the slightly crouched default pose of the BeyondMimic/mjlab G1 (hip pitch -0.312,
    knee 0.669, shoulder pitch 0.2, shoulder roll +-0.2, elbow 0.6), with ankle pitch -0.357
    instead of -0.363 so that hip pitch + knee + ankle pitch = 0 and the soles are exactly level.
    The pelvis height puts the lowest foot points on z = 0. ctrl holds the same pose.
  -->
  <keyframe>
    <key name="stand"
         qpos="0 0 0.7566983  1 0 0 0
               -0.312 0 0 0.669 -0.357 0
               -0.312 0 0 0.669 -0.357 0
               0 0 0
               0.2 0.2 0 0.6 0 0 0
               0.2 -0.2 0 0.6 0 0 0"
         ctrl="-0.312 0 0 0.669 -0.357 0
               -0.312 0 0 0.669 -0.357 0
               0 0 0
               0.2 0.2 0 0.6 0 0 0
               0.2 -0.2 0 0.6 0 0 0"/>
  </keyframe>
</mujoco>
