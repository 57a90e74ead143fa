# The bacsim CLI on bad input (exit status, message, nothing written); fast, so `unit`.
add_test(NAME cli_bad_input
  COMMAND ${BACSIM_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/test_cli_errors.py $<TARGET_FILE:bacsim>)
set_tests_properties(cli_bad_input PROPERTIES LABELS "unit;cli" TIMEOUT 600)
bacsim_unit_test_needs(bacsim)
# bacsim sync on every reference layout (the same offset from each) and on a wrapped clock; fast.
add_test(NAME cli_sync_layouts
  COMMAND ${BACSIM_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/test_cli_sync.py $<TARGET_FILE:bacsim>)
set_tests_properties(cli_sync_layouts PROPERTIES LABELS "unit;cli" TIMEOUT 300)
# bacsim sessions through the command line: exit statuses, messages, shards equal to one run.
add_test(NAME cli_sessions
  COMMAND ${BACSIM_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/test_cli_sessions.py $<TARGET_FILE:bacsim>)
set_tests_properties(cli_sessions PROPERTIES LABELS "e2e;cli" TIMEOUT 600)
# bacsim evaluate, calibrate and fuse on plain recordings (no simulator files, a ground truth on its
# own clock): clocks printed and recovered, the self-check refusing a wrong clock with exit 3.
add_test(NAME cli_evaluate
  COMMAND ${BACSIM_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/test_cli_evaluate.py $<TARGET_FILE:bacsim>)
set_tests_properties(cli_evaluate PROPERTIES LABELS "e2e;cli" TIMEOUT 600)
# `run` and `run --resume` of one folder started together: both exit 0 and summary.json is written
# (by whichever finishes the last track); fast, so `unit`.
add_test(NAME cli_concurrent_run
  COMMAND ${BACSIM_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/test_cli_concurrent_run.py $<TARGET_FILE:bacsim>)
set_tests_properties(cli_concurrent_run PROPERTIES LABELS "unit;cli" TIMEOUT 300)
# No nan from `fuse`: a 1e200 or 150 rad/s gyro sample in the open loop refuses the track naming the
# sample (exit 1, nothing written); the clean track's files hold no nan. Fast, so `unit`.
add_test(NAME cli_numbers
  COMMAND ${BACSIM_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/test_cli_numbers.py $<TARGET_FILE:bacsim>)
set_tests_properties(cli_numbers PROPERTIES LABELS "unit;cli" TIMEOUT 300)
# A sweep whose second point fails its stage A: the point withheld with its reason, the sweep goes
# on, exit 3 names it, sweep.html says so; summarize (--allow-missing) of the folder works.
add_test(NAME cli_sweep_withheld
  COMMAND ${BACSIM_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/test_cli_sweep_withheld.py $<TARGET_FILE:bacsim>)
set_tests_properties(cli_sweep_withheld PROPERTIES LABELS "e2e;cli" TIMEOUT 600)
# What a person learning the CLI sees: bare `bacsim` prints the help, every --help fits 100 columns
# and has an example, "did you mean" for subcommands, options and scenarios (exit 2). Fast: `unit`.
add_test(NAME cli_help
  COMMAND ${BACSIM_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/test_cli_help.py $<TARGET_FILE:bacsim>)
set_tests_properties(cli_help PROPERTIES LABELS "unit;cli" TIMEOUT 300)
# The example of every subcommand's --help, run as written in one folder (simulate first); the
# rendered `paper` scenario, a few minutes: `e2e`.
add_test(NAME cli_examples
  COMMAND ${BACSIM_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/test_cli_examples.py $<TARGET_FILE:bacsim>)
set_tests_properties(cli_examples PROPERTIES LABELS "e2e;cli" TIMEOUT 1200)
# Stage A against the constant C the calibration track supports: paper seeds 4-6 pass (run and
# simulate --calibration + calibrate), a 173 deg reference and a 20 % scale jump still fail.
add_test(NAME cli_stage_a
  COMMAND ${BACSIM_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/test_cli_stage_a.py $<TARGET_FILE:bacsim>
          ${PROJECT_SOURCE_DIR}/experiments/scenarios)
set_tests_properties(cli_stage_a PROPERTIES LABELS "cli;regression" TIMEOUT 600)
# The runner's time accounting on a short rendered run with its report (one thread): every stage's
# wall and CPU entry in timings.json, explained_wall their sum, within 10 % of total_wall (docs/measurements.md). A consistency check, not a speed test.
add_test(NAME cli_timings
  COMMAND ${BACSIM_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/test_cli_timings.py $<TARGET_FILE:bacsim>)
set_tests_properties(cli_timings PROPERTIES LABELS "e2e;cli;speed" TIMEOUT 600)
# `run --until-verdict` on small synthetic-camera scenarios: an effect stops at look 1, resume after
# deleting the last look and shards + summarize reproduce it byte for byte, no verdict goes to the
# last look; `bacsim power` on the run and the report's sentence; usage errors exit 2.
add_test(NAME cli_sequential
  COMMAND ${BACSIM_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/test_cli_sequential.py $<TARGET_FILE:bacsim>)
set_tests_properties(cli_sequential PROPERTIES LABELS "e2e;cli;sequential" TIMEOUT 900)
# bacsim fuse --online on a simulated dataset and on a plain recording with its ground truth as the
# only reference (own clock): one row per IMU sample, phases, the aided error at the reference's
# level and the open loop drifting, the TUM file; usage errors (affine or unknown --method) exit 2.
add_test(NAME cli_online
  COMMAND ${BACSIM_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/test_cli_online.py $<TARGET_FILE:bacsim>)
set_tests_properties(cli_online PROPERTIES LABELS "e2e;cli;streaming" TIMEOUT 600)
# --format (data/recording_source.h): evaluate of a simulated dataset as euroc and as bacsim gives
# auto's bytes; calibrate and fuse take the recording path under --format euroc; unknown, wrong
# and undetected formats are errors naming what and where.
add_test(NAME cli_format
  COMMAND ${BACSIM_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/test_cli_format.py $<TARGET_FILE:bacsim>)
set_tests_properties(cli_format PROPERTIES LABELS "e2e;cli;formats" TIMEOUT 600)
