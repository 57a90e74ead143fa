# data: track, dataset writer/reader, the recording reader, references, time sync; no simulator needed.
bacsim_add_test(test_data test_data_dir.cc test_dataset.cc test_recording.cc test_references.cc test_time_sync.cc test_stage_a_target.cc LIBS bacsim::data yaml-cpp)
# The calibration files; the synthetic stage-A data of the fusion tests.
bacsim_add_test(test_calibration_io test_calibration_io.cc LIBS bacsim::data yaml-cpp)
target_include_directories(test_calibration_io PRIVATE ${PROJECT_SOURCE_DIR}/tests/fusion)
# The recording formats behind one interface and their registry; test_flat_source.cc defines a
# format of its own (the extension point).
bacsim_add_test(test_recording_source test_recording_source.cc test_flat_source.cc LIBS bacsim::data
  LABELS unit formats)
