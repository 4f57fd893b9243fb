<!-- gen_test.xml: a small MJCF for the qmb-gen tests. Unlike the NAO it has
     non-identity body quats everywhere, a joint whose two hinges sit in two
     bodies with a rotated frame between them, an offset after the last hinge,
     two hinges in one body, joint refs, a linear equality with a scale and an
     offset, unmeasured hinges (ju1, ju3, j8), and an IMU site on a rigidly
     attached child. -->
<mujoco model="gen_test">
  <compiler angle="radian" inertiafromgeom="false"/>
  <worldbody>
    <geom name="floor" type="plane" size="2 2 0.1"/>
    <body name="base" pos="0 0 1" quat="0.9 0.1 0.3 -0.2">
      <freejoint name="root"/>
      <inertial pos="0.01 -0.02 0.03" mass="2" fullinertia="0.02 0.03 0.04 0.001 -0.002 0.003"/>
      <geom type="sphere" size="0.05" contype="0" conaffinity="0"/>
      <body name="imu_mount" pos="0.02 0.01 0.1" quat="0.8 0.2 -0.1 0.3">
        <inertial pos="0.001 0.002 0.003" mass="0.05" diaginertia="1e-5 1e-5 1e-5"/>
        <site name="imu" pos="0.01 0.02 0.005" quat="0.7 0.1 0.6 0.2"/>
      </body>
      <body name="sh1" pos="0.1 0.2 -0.05" quat="0.95 0.1 -0.2 0.15">
        <joint name="j1" axis="0.3 0.5 0.8" ref="0.2" limited="true" range="-1 1"/>
        <inertial pos="0.01 0.0 -0.01" mass="0.1" diaginertia="1e-4 2e-4 3e-4"/>
        <body name="sh2" pos="0 0 0" quat="0.9 0.4 0.1 0">
          <joint name="j2" axis="0 1 0"/>
          <inertial pos="0.02 0.01 0.0" quat="0.6 0.8 0 0" mass="0.15" diaginertia="1e-4 2e-4 3e-4"/>
          <body name="arm" pos="0.03 -0.02 0.01" quat="0.8 0 0.6 0">
            <inertial pos="0.1 0 0" quat="0.9 0.1 0.2 0.3" mass="0.5" diaginertia="1e-3 2e-3 2.5e-3"/>
            <body name="fore" pos="0.25 0.01 0" quat="0.6 0 0 0.8">
              <joint name="j3" axis="0 0 1"/>
              <joint name="j4" axis="1 0.2 0"/>
              <inertial pos="0.08 0 0.01" mass="0.3" fullinertia="0.001 0.002 0.0025 0.0001 0.0002 -0.0001"/>
              <site name="sole_a" pos="0.15 0 -0.02" quat="0.5 0.5 0.5 0.5"/>
              <site name="fsr_a_1" pos="0.1 0.01 -0.02"/>
              <site name="fsr_a_2" pos="0.2 0.01 -0.02"/>
            </body>
          </body>
        </body>
      </body>
      <body name="u1" pos="0 -0.15 -0.1" quat="0.9 -0.3 0.2 0.1">
        <joint name="ju1" axis="0 0 1"/>
        <joint name="ju2" axis="0.6 0 0.8"/>
        <inertial pos="0 0 -0.05" mass="0.2" diaginertia="1e-4 2e-4 1e-4"/>
        <body name="u2" pos="0 0 0" quat="0.8 0 0.6 0">
          <joint name="ju3" axis="0 1 0"/>
          <inertial pos="0.01 0 -0.04" mass="0.15" diaginertia="1e-4 1e-4 1e-4"/>
        </body>
      </body>
      <body name="k1" pos="-0.1 0 0.2" quat="0.7 0.7 0 0">
        <joint name="j5" axis="0 0 1" ref="-0.3"/>
        <joint name="j6" axis="0 1 0"/>
        <inertial pos="0 0.02 0.01" mass="0.2" diaginertia="1e-4 1e-4 1e-4"/>
        <body name="k2" pos="0.05 0.05 0" quat="0.9 0 0 0.43">
          <inertial pos="0.01 0 0" mass="0.1" diaginertia="1e-4 1e-4 1e-4"/>
          <body name="k3" pos="0.1 0 0" quat="0.3 0.2 0.1 0.9">
            <joint name="j7" axis="1 0 0" ref="0.1"/>
            <inertial pos="0.03 0.01 -0.02" mass="0.12" diaginertia="1e-4 1e-4 1e-4"/>
            <body name="k4" pos="0 0.1 0" quat="0.5 -0.5 0.5 0.5">
              <joint name="j8" axis="0 1 1"/>
              <inertial pos="0 0 0.04" mass="0.07" diaginertia="1e-4 1e-4 1e-4"/>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <equality>
    <joint joint1="j7" joint2="j5" polycoef="0.1 -0.5 0 0 0"/>
  </equality>
  <sensor>
    <jointpos joint="j4"/>
    <jointpos joint="j1"/>
    <jointpos joint="j6"/>
    <jointpos joint="j2"/>
    <jointpos joint="j5"/>
    <jointpos joint="j3"/>
    <jointpos joint="ju2"/>
    <accelerometer site="imu"/>
    <gyro site="imu"/>
  </sensor>
</mujoco>
