<!-- Default classes of geom_arm.xml, brought in by <include>. -->
<mujoco>
  <default>
    <joint damping="0.8" armature="0.05" frictionloss="0.3"/>
    <geom density="2700"/>
    <default class="link">
      <geom type="capsule" size="0.04"/>
      <default class="heavy">
        <geom density="7800"/>
      </default>
    </default>
    <default class="wrist">
      <joint damping="0.2" armature="0.01" frictionloss="0.1" range="-170 170"/>
      <geom type="box" size="0.03 0.02 0.015"/>
    </default>
    <default class="visual">
      <geom group="3" type="sphere" size="0.5" density="5000"/>
    </default>
  </default>
</mujoco>
