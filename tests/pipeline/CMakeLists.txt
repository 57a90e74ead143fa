# The protocol's room (bacsim::pipeline) on its own: stages B and C on a dataset folder, the one
# stage A, and fuse --online's streaming loop (online_fuse.h): causal, equal to the batch
# integration, the CSV.
bacsim_add_test(test_pipeline test_fuse_dataset.cc test_stage_a.cc LIBS bacsim::pipeline yaml-cpp)
bacsim_add_test(test_online_fuse test_online_fuse.cc LIBS bacsim::pipeline LABELS unit streaming)
