bacsim_add_test(test_fusion test_so3.cc test_estimators.cc test_stage_c.cc LIBS bacsim::fusion)
bacsim_add_test(test_calibration test_calibration.cc LIBS bacsim::fusion Ceres::ceres yaml-cpp)
target_include_directories(test_calibration PRIVATE ${PROJECT_SOURCE_DIR}/fusion/src)
