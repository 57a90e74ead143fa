bacsim_add_test(test_runner test_runner.cc LIBS bacsim::runner LABELS e2e)
bacsim_add_test(test_calibration_e2e test_calibration_e2e.cc LIBS bacsim::runner LABELS e2e)
bacsim_add_test(test_sweep test_sweep.cc LIBS bacsim::runner LABELS e2e)
