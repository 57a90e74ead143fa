# data: track, dataset writer/reader, references, time sync; no simulator needed.
bacsim_add_test(test_data test_dataset.cc test_references.cc test_time_sync.cc LIBS bacsim::data)
