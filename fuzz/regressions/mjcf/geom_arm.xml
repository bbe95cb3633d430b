<!-- A 7-joint arm whose inertias all come from primitive geoms (MuJoCo's
     inertiafromgeom="auto"): a slide joint at the base, angles in degrees (the compiler's
     default), Euler angles about the fixed axes, every orientation form, <include>d default
     classes, a <frame>, a body with two joints (with anchors off the body origin), a joint
     reference angle, a welded body, geoms by density and by mass, fromto capsules and
     cylinders, and a heavy geom in a group outside inertiagrouprange. Written for idim's tests. -->
<mujoco model="geom_arm">
  <compiler eulerseq="XYZ" inertiagrouprange="0 2"/>
  <include file="geom_arm_defaults.xml"/>
  <option gravity="0.3 -0.2 -9.81"/>

  <worldbody>
    <geom type="plane" size="2 2 0.1"/>
    <body name="carriage" pos="0.1 0.2 0.05" euler="0 0 30">
      <joint name="rail" type="slide" axis="1 0 0" range="-0.5 0.5" damping="20" armature="0.5" frictionloss="4"/>
      <geom type="box" size="0.1 0.08 0.04" density="7800"/>
      <geom type="sphere" size="0.5" class="visual"/>
      <body name="column" pos="0 0 0.04" axisangle="0 0 1 15">
        <joint name="swing" axis="0 0 1" range="-160 160"/>
        <geom class="link" fromto="0 0 0 0 0 0.3"/>
        <geom type="cylinder" size="0.06 0.02" pos="0 0 0.02" mass="1.5"/>
        <body name="upper" pos="0 0 0.3" xyaxes="0 0 1 0 1 0" childclass="link">
          <joint name="shoulder" axis="0 1 0" pos="0 0 0.02" range="-90 90" ref="10"/>
          <geom fromto="0 0 0 0.35 0 0.01"/>
          <geom type="ellipsoid" size="0.05 0.04 0.03" pos="0.2 0 0" euler="10 20 30"/>
          <body name="fore" pos="0.35 0 0" zaxis="0 0.3 1">
            <joint name="elbow" axis="0 1 0" range="-150 150"/>
            <frame pos="0.02 0 0" quat="0.9659258 0 0.2588190 0">
              <geom class="heavy" fromto="0 0 0 0.28 0 0" size="0.03"/>
              <geom type="cylinder" fromto="0.1 -0.03 0 0.1 0.03 0" size="0.035"/>
            </frame>
            <body name="wrist" pos="0.3 0 0" childclass="wrist">
              <joint name="wrist_pitch" axis="0 1 0" pos="0.01 0 0.005"/>
              <joint name="wrist_roll" axis="1 0.1 0" pos="0.02 0.003 0"/>
              <geom pos="0.03 0 0"/>
              <geom type="sphere" size="0.025" pos="0.06 0.01 0" mass="0.2"/>
              <body name="flange" pos="0.07 0 0" euler="0 90 0">
                <geom type="cylinder" size="0.03 0.008" density="2700"/>
                <body name="tool" pos="0 0 0.02">
                  <joint name="tool_spin" axis="0 0 1" pos="0 0.004 0"/>
                  <geom type="box" size="0.02 0.015 0.04" pos="0.005 0 0.04" quat="0.98 0.1 0.05 0.02"/>
                  <geom type="capsule" size="0.01 0.03" pos="0 0 0.09" axisangle="1 0 0 30" mass="0.05"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>
