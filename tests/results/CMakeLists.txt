bacsim_add_test(test_results test_stats.cc test_summary.cc test_results_io.cc
  LIBS bacsim::results)
bacsim_add_test(test_weighting test_weighting.cc LIBS bacsim::results LABELS unit weighting)
bacsim_add_test(test_run_folder test_run_folder.cc LIBS bacsim::results)
bacsim_add_test(test_sweep_grid test_sweep_grid.cc LIBS bacsim::results)

# The report generator on a tiny synthetic result folder made with the library itself.
add_executable(make_results_fixture make_results_fixture.cc)
target_link_libraries(make_results_fixture PRIVATE bacsim::results)
bacsim_set_warnings(make_results_fixture)
bacsim_unit_test_needs(make_results_fixture)
set(_fixture_dir ${CMAKE_CURRENT_BINARY_DIR}/report_fixture)
add_test(NAME results_report_fixture COMMAND make_results_fixture ${_fixture_dir})
set_tests_properties(results_report_fixture PROPERTIES FIXTURES_SETUP results_report_dir)
add_test(NAME results_make_report
  COMMAND ${BACSIM_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/test_make_report.py
          ${BACSIM_REPORT_SCRIPT} ${_fixture_dir})
set_tests_properties(results_report_fixture results_make_report PROPERTIES LABELS "unit")
set_tests_properties(results_make_report PROPERTIES FIXTURES_REQUIRED results_report_dir
  TIMEOUT 300)
# The report's verdict sentences against known per-horizon outcomes (agree with the table).
add_test(NAME results_verdict_sentences
  COMMAND ${BACSIM_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/test_verdict_sentences.py ${BACSIM_REPORT_SCRIPT})
set_tests_properties(results_verdict_sentences PROPERTIES LABELS "unit" TIMEOUT 120)
# report.html and sweep.html (a sweep with a failed point) in headless Chromium: the verdict
# sentences and the withheld point on the rendered page, every image loaded, a non-blank screenshot.
find_program(BACSIM_CHROMIUM NAMES chromium chromium-browser)
if(BACSIM_CHROMIUM AND BACSIM_WITH_SIM)
  add_test(NAME results_report_browser
    COMMAND ${BACSIM_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/test_report_browser.py ${BACSIM_CHROMIUM}
            $<TARGET_FILE:bacsim> ${BACSIM_REPORT_SCRIPT} ${_fixture_dir})
  set_tests_properties(results_report_browser PROPERTIES LABELS "browser;e2e"
    FIXTURES_REQUIRED results_report_dir TIMEOUT 600)
else()
  message(STATUS "no chromium or no simulator: the browser check of the report (results_report_browser) is left out")
endif()

# The statistics against Debian's SciPy: Wilcoxon p-values (exact and normal), Holm, BCa intervals
# (check_stats_scipy.py states the tolerances). A few seconds, so `unit`.
add_executable(stats_values stats_values.cc)
target_link_libraries(stats_values PRIVATE bacsim::results)
bacsim_set_warnings(stats_values)
bacsim_unit_test_needs(stats_values)
add_test(NAME results_stats_vs_scipy
  COMMAND ${BACSIM_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/check_stats_scipy.py $<TARGET_FILE:stats_values>)
set_tests_properties(results_stats_vs_scipy PROPERTIES LABELS "unit;stats" TIMEOUT 300)
# The sequential procedure of `run --until-verdict` (spending, looks) and, by simulation, its false
# verdict rate under the null (<= alpha + 3 Monte Carlo s.e.) and its early stop with an effect.
bacsim_add_test(test_sequential test_sequential.cc LIBS bacsim::results LABELS unit stats sequential)
# `bacsim power`'s estimate against the analytic sample size of a paired test on normal differences.
bacsim_add_test(test_power test_power.cc LIBS bacsim::results LABELS unit stats)
