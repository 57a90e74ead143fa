# core: SO(3), number text, text and atomic files, JSON, seeds, CSV, the parallel-for, the median and quantile.
bacsim_add_test(test_core test_so3.cc test_so3_near_pi.cc test_csv.cc test_text_io.cc test_json.cc test_seed.cc test_parallel_for.cc test_quantile.cc LIBS bacsim::core LABELS unit core)
