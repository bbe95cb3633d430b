<!-- A 7-joint arm with a two-finger hand in the style of MuJoCo Menagerie's Franka models:
     nested default classes with childclass, quaternions, fullinertia, radians, a welded hand
     and two slide joints. Written for idim's tests (values of the order of a Panda's). -->
<mujoco model="panda_style">
  <compiler angle="radian" autolimits="true"/>
  <option integrator="implicitfast"/>

  <default>
    <default class="panda">
      <joint armature="0.1" damping="1" frictionloss="0.5" range="-2.8973 2.8973"/>
      <geom type="mesh" contype="0" conaffinity="0" group="2"/>
      <default class="wrist">
        <joint armature="0.05" damping="0.3" frictionloss="0.2" range="-2.8973 2.8973" actuatorfrcrange="-12 12"/>
      </default>
      <default class="finger">
        <joint type="slide" axis="0 1 0" range="0 0.04" armature="0.02" damping="3" frictionloss="0.1"/>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="link0" childclass="panda">
      <inertial mass="0.629769" pos="-0.041018 -0.00014 0.049974" fullinertia="0.00315 0.00388 0.004285 8.2904e-07 0.00015 8.2299e-06"/>
      <body name="link1" pos="0 0 0.333">
        <inertial mass="4.970684" pos="0.003875 0.002081 -0.04762" fullinertia="0.70337 0.70661 0.0091170 -0.00013900 0.0067720 0.019169"/>
        <joint name="joint1" actuatorfrcrange="-87 87"/>
        <body name="link2" quat="1 -1 0 0">
          <inertial mass="0.646926" pos="-0.003141 -0.02872 0.003495" fullinertia="0.0079620 2.8110e-02 2.5995e-02 -3.925e-3 1.0254e-02 7.04e-4"/>
          <joint name="joint2" range="-1.7628 1.7628" actuatorfrcrange="-87 87"/>
          <body name="link3" pos="0 -0.316 0" quat="1 1 0 0">
            <joint name="joint3" actuatorfrcrange="-87 87"/>
            <inertial mass="3.228604" pos="2.7518e-02 3.9252e-02 -6.6502e-02" fullinertia="3.7242e-02 3.6155e-02 1.0830e-02 -4.761e-03 -1.1396e-02 -1.2805e-02"/>
            <body name="link4" pos="0.0825 0 0" quat="1 1 0 0">
              <inertial mass="3.587895" pos="-5.317e-02 1.04419e-01 2.7454e-02" fullinertia="2.5853e-02 1.9552e-02 2.8323e-02 7.796e-03 -1.332e-03 8.641e-03"/>
              <joint name="joint4" range="-3.0718 -0.0698" actuatorfrcrange="-87 87"/>
              <body name="link5" pos="-0.0825 0.384 0" quat="1 -1 0 0">
                <inertial mass="1.225946" pos="-1.1953e-02 4.1065e-02 -3.8437e-02" fullinertia="3.5549e-02 2.9474e-02 8.627e-03 -2.117e-03 -4.037e-03 2.29e-04"/>
                <joint name="joint5" class="wrist"/>
                <body name="link6" quat="1 1 0 0">
                  <inertial mass="1.666555" pos="6.0149e-02 -1.4117e-02 -1.0517e-02" fullinertia="1.964e-03 4.354e-03 5.433e-03 1.09e-04 -1.158e-03 3.41e-04"/>
                  <joint name="joint6" range="-0.0175 3.7525" class="wrist"/>
                  <body name="link7" pos="0.088 0 0" quat="1 1 0 0">
                    <inertial mass="7.35522e-01" pos="1.0517e-02 -4.252e-03 6.1597e-02" fullinertia="1.2516e-02 1.0027e-02 4.815e-03 -4.28e-04 -1.196e-03 -7.41e-04"/>
                    <joint name="joint7" class="wrist"/>
                    <body name="hand" pos="0 0 0.107" quat="0.9238795 0 0 -0.3826834">
                      <inertial mass="0.73" pos="-0.01 0 0.03" diaginertia="0.001 0.0025 0.0017"/>
                      <body name="left_finger" pos="0 0 0.0584">
                        <inertial mass="0.015" pos="0 0.01 0.02" diaginertia="2.375e-06 2.375e-06 7.5e-07"/>
                        <joint name="finger_joint1" class="finger"/>
                      </body>
                      <body name="right_finger" pos="0 0 0.0584" quat="0 0 0 1">
                        <inertial mass="0.015" pos="0 0.01 0.02" diaginertia="2.375e-06 2.375e-06 7.5e-07"/>
                        <joint name="finger_joint2" class="finger"/>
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

  <actuator>
    <motor name="actuator1" joint="joint1"/>
    <motor name="actuator2" joint="joint2"/>
  </actuator>
</mujoco>
