bacsim_add_test(test_noise test_gyro_noise.cc test_accel_noise.cc test_measure_track.cc LIBS bacsim::noise)
bacsim_add_test(test_scenario test_scenario.cc LIBS bacsim::scenario)
