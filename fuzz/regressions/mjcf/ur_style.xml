<!-- A 6-joint arm in the style of MuJoCo Menagerie's Universal Robots models: default classes
     for joint sizes, joint axes along y, body quaternions such as "0 0 0 -1", diagonal
     inertias with their own quaternions, actuator force ranges. Written for idim's tests
     (values of the order of a UR5e's). -->
<mujoco model="ur_style">
  <compiler angle="radian" autolimits="true"/>
  <option gravity="0 0 -9.80665"/>

  <default>
    <default class="ur">
      <joint axis="0 1 0" range="-6.28319 6.28319" armature="0.1" damping="2" frictionloss="1.5"/>
      <default class="size3">
        <joint actuatorfrcrange="-150 150"/>
        <default class="size3_limited">
          <joint range="-3.1415 3.1415"/>
        </default>
      </default>
      <default class="size1">
        <joint actuatorfrcrange="-28 28" armature="0.04" damping="0.5" frictionloss="0.4"/>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="base" quat="0 0 0 -1" childclass="ur">
      <inertial mass="4.0" pos="0 0 0" diaginertia="0.00443333156 0.00443333156 0.0072"/>
      <body name="shoulder_link" pos="0 0 0.163">
        <inertial mass="3.7" pos="0 0 0" diaginertia="0.0102675 0.0102675 0.00666"/>
        <joint name="shoulder_pan_joint" class="size3" axis="0 0 1"/>
        <body name="upper_arm_link" pos="0 0.138 0" quat="1 0 1 0">
          <inertial mass="8.393" pos="0 0 0.2125" diaginertia="0.133886 0.133886 0.0151074"/>
          <joint name="shoulder_lift_joint" class="size3"/>
          <body name="forearm_link" pos="0 -0.131 0.425">
            <inertial mass="2.275" pos="0 0 0.196" diaginertia="0.0311796 0.0311796 0.004095" quat="0.9961947 0.0871557 0 0"/>
            <joint name="elbow_joint" class="size3_limited"/>
            <body name="wrist_1_link" pos="0 0 0.392" quat="1 0 1 0">
              <inertial mass="1.219" pos="0 0.127 0" diaginertia="0.0025599 0.0025599 0.0021942"/>
              <joint name="wrist_1_joint" class="size1"/>
              <body name="wrist_2_link" pos="0 0.127 0">
                <inertial mass="1.219" pos="0 0 0.1" diaginertia="0.0025599 0.0025599 0.0021942" quat="0.7071068 0 0 0.7071068"/>
                <joint name="wrist_2_joint" axis="0 0 1" class="size1"/>
                <body name="wrist_3_link" pos="0 0 0.1">
                  <inertial mass="0.1889" pos="0 0.0771683 0" quat="1 0 0 1" diaginertia="0.000132134 9.90863e-05 9.90863e-05"/>
                  <joint name="wrist_3_joint" class="size1"/>
                  <body name="tool0" pos="0 0.1 0" quat="-1 1 0 0">
                    <inertial mass="0.35" pos="0.01 -0.005 0.03" diaginertia="0.0004 0.0003 0.0002" quat="0.9 0.1 -0.2 0.3"/>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>
