# sim: MuJoCo rig, motion, driver, time sync, dataset (and the camera pipeline's suites).
bacsim_add_test(test_sim
  test_mujoco_model.cc
  test_motion.cc
  test_driver.cc
  test_time_sync.cc
  test_dataset.cc
  LIBS bacsim::sim mujoco::mujoco yaml-cpp)
bacsim_add_test(test_camera test_camera.cc LIBS bacsim::sim mujoco::mujoco)
