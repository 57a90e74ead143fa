bacsim_add_test(test_fusion test_estimators.cc test_open_loop.cc test_stage_c.cc LIBS bacsim::fusion)
bacsim_add_test(test_calibration test_calibration.cc LIBS bacsim::fusion Ceres::ceres)
target_include_directories(test_calibration PRIVATE ${PROJECT_SOURCE_DIR}/fusion/src)
bacsim_add_test(test_online_bac test_online_bac.cc LIBS bacsim::fusion)
bacsim_add_test(test_hybrid test_hybrid.cc LIBS bacsim::fusion)
# The baselines and the streaming interface; the conformance suite of every registered estimator.
bacsim_add_test(test_baselines test_baselines.cc LIBS bacsim::fusion LABELS unit baselines)
bacsim_add_test(test_reference_weighting test_reference_weighting.cc LIBS bacsim::fusion LABELS unit weighting)
# Stage A's sandwich covariance against the information inverse (issue 21, point 3).
bacsim_add_test(test_stage_a_sandwich test_stage_a_sandwich.cc LIBS bacsim::fusion LABELS unit nees)
