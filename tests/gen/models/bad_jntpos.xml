<!-- bad_jntpos.xml: a hinge away from its body origin (qmb-gen must refuse it). -->
<mujoco model="bad_jntpos">
  <compiler angle="radian" inertiafromgeom="false"/>
  <worldbody>
    <body name="base" pos="0 0 1">
      <freejoint name="root"/>
      <inertial pos="0 0 0" mass="1" diaginertia="0.01 0.01 0.01"/>
      <body name="tip" pos="0 0.1 0">
        <joint name="ja" axis="1 0 0" pos="0 0 0.02"/>
        <inertial pos="0 0 0" mass="0.1" diaginertia="1e-4 1e-4 1e-4"/>
      </body>
    </body>
  </worldbody>
</mujoco>
