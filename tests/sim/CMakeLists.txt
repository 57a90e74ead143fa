# sim: MuJoCo rig, motion, driver (and the camera pipeline's suites).
bacsim_add_test(test_sim
  test_mujoco_model.cc
  test_motion.cc
  test_driver.cc
  LIBS bacsim::sim mujoco::mujoco)
bacsim_add_test(test_camera test_camera.cc LIBS bacsim::sim mujoco::mujoco)
