bacsim_add_test(test_fusion test_so3.cc test_estimators.cc LIBS bacsim::fusion)
bacsim_add_test(test_calibration test_calibration.cc LIBS bacsim::fusion Ceres::ceres)
target_include_directories(test_calibration PRIVATE ${PROJECT_SOURCE_DIR}/fusion/src)
bacsim_add_test(test_online_bac test_online_bac.cc LIBS bacsim::fusion)
