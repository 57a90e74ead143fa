<!-- The hand-held rig of bacsim in front of its tag screen (open it in MuJoCo's viewer:
     `simulate bacsim_rig.xml`). The simulator loads this file and applies the scenario to the
     loaded model: IMU mountings and positions (site_quat, site_pos of imu0..imuN-1), the camera's
     fovy and resolution, the screen's size and distance and its board texture (tag_board.png is
     replaced by the board the scenario lays out). The values here are the defaults of the
     `paper` scenario: three IMUs imu0..imu2 a few degrees apart around the camera and 13 more
     sites on a grid for IMU arrays of up to 16.

     Frames: the world {W} is the tag board (x right, y up in the screen plane, z towards the
     camera; the screen face is the plane z = 0). Body "rig" is the camera frame {M} in the vision
     convention (x right, y down, z along the optical axis); its free joint "rig_free" is driven
     kinematically. Site imuK's frame is IMU K's frame: its quat is R_m_i. Names are the contract
     with the simulator: rig, rig_free, cam0, screen, screen_face, imu0..imu15, gyro_imu0.. -->
<mujoco model="bacsim_rig">
  <compiler angle="radian"/>
  <!-- No contacts: the rig moves kinematically; gravity only documents {W}'s -z. -->
  <option timestep="0.001" gravity="0 0 -9.81">
    <flag contact="disable"/>
  </option>
  <visual>
    <!-- Off-screen buffer = the camera's resolution; no MSAA (4x costs 2-4x, same pose accuracy). -->
    <global offwidth="640" offheight="480"/>
    <quality offsamples="0"/>
  </visual>
  <asset>
    <!-- The default 2 x 3 board of tag36h11 ids 0-5, 8 texels per tag cell. -->
    <texture name="tagboard" type="2d" file="tag_board.png"/>
    <material name="tagboard" texture="tagboard" texrepeat="1 1" emission="1" specular="0" shininess="0" reflectance="0"/>
  </asset>
  <worldbody>
    <light name="top" pos="0 0 2" dir="0 0 -1" directional="true"/>
    <!-- The monitor: a box whose +z face (z = 0) shows the board, image right = +x, up = +y. -->
    <body name="screen" pos="0 0 0">
      <geom name="screen_face" type="box" pos="0 0 -0.005" size="0.2 0.14 0.005" contype="0" conaffinity="0" material="tagboard"/>
    </body>
    <!-- The rig at rest 0.6 m in front of the screen, looking at it (z of {M} = -z of {W}). -->
    <body name="rig" pos="0 0 0.6">
      <freejoint name="rig_free"/>
      <!-- Isotropic inertia at the origin: the free body has no gyroscopic bias force. -->
      <inertial pos="0 0 0" mass="0.3" diaginertia="0.001 0.001 0.001"/>
      <geom name="plate" type="box" pos="0 0 -0.02" size="0.07 0.05 0.004" contype="0" conaffinity="0" rgba="0.3 0.3 0.3 1"/>
      <!-- MuJoCo's camera looks along its -z with y up: R_m_gl = diag(1, -1, -1). -->
      <camera name="cam0" pos="0 0 0" quat="0 1 0 0" fovy="42.5"/>
      <site name="imu0" pos="-0.04 0.02 -0.01" quat="0.999505072 -0.026172961 -0.000456851 0.017446426" size="0.005" rgba="0.9 0.2 0.2 1"/>
      <site name="imu1" pos="0.04 0.02 -0.01" quat="0.999305207 -0.000456820 0.034896507 -0.013081622" size="0.005" rgba="0.9 0.2 0.2 1"/>
      <site name="imu2" pos="0 -0.03 -0.01" quat="0.999295729 0.021804710 -0.030531246 -0.000666194" size="0.005" rgba="0.9 0.2 0.2 1"/>
      <site name="imu3" pos="-0.06 0.045 -0.01" size="0.005" rgba="0.2 0.5 0.9 1"/>
      <site name="imu4" pos="-0.03 0.045 -0.01" size="0.005" rgba="0.2 0.5 0.9 1"/>
      <site name="imu5" pos="0 0.045 -0.01" size="0.005" rgba="0.2 0.5 0.9 1"/>
      <site name="imu6" pos="0.03 0.045 -0.01" size="0.005" rgba="0.2 0.5 0.9 1"/>
      <site name="imu7" pos="0.06 0.045 -0.01" size="0.005" rgba="0.2 0.5 0.9 1"/>
      <site name="imu8" pos="-0.06 -0.045 -0.01" size="0.005" rgba="0.2 0.5 0.9 1"/>
      <site name="imu9" pos="-0.03 -0.045 -0.01" size="0.005" rgba="0.2 0.5 0.9 1"/>
      <site name="imu10" pos="0 -0.045 -0.01" size="0.005" rgba="0.2 0.5 0.9 1"/>
      <site name="imu11" pos="0.03 -0.045 -0.01" size="0.005" rgba="0.2 0.5 0.9 1"/>
      <site name="imu12" pos="0.06 -0.045 -0.01" size="0.005" rgba="0.2 0.5 0.9 1"/>
      <site name="imu13" pos="-0.06 0 -0.01" size="0.005" rgba="0.2 0.5 0.9 1"/>
      <site name="imu14" pos="0.06 0 -0.01" size="0.005" rgba="0.2 0.5 0.9 1"/>
      <site name="imu15" pos="0 0 -0.01" size="0.005" rgba="0.2 0.5 0.9 1"/>
    </body>
  </worldbody>
  <!-- One gyro per IMU site; noise is added by the simulator's error models, not here. -->
  <sensor>
    <gyro name="gyro_imu0" site="imu0"/>
    <gyro name="gyro_imu1" site="imu1"/>
    <gyro name="gyro_imu2" site="imu2"/>
    <gyro name="gyro_imu3" site="imu3"/>
    <gyro name="gyro_imu4" site="imu4"/>
    <gyro name="gyro_imu5" site="imu5"/>
    <gyro name="gyro_imu6" site="imu6"/>
    <gyro name="gyro_imu7" site="imu7"/>
    <gyro name="gyro_imu8" site="imu8"/>
    <gyro name="gyro_imu9" site="imu9"/>
    <gyro name="gyro_imu10" site="imu10"/>
    <gyro name="gyro_imu11" site="imu11"/>
    <gyro name="gyro_imu12" site="imu12"/>
    <gyro name="gyro_imu13" site="imu13"/>
    <gyro name="gyro_imu14" site="imu14"/>
    <gyro name="gyro_imu15" site="imu15"/>
  </sensor>
</mujoco>
