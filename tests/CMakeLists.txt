# one folder of tests per module, mirroring src/
foreach(module IN LISTS RB_MODULES)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt AND TARGET rb_${module})
    add_subdirectory(${module})
  endif()
endforeach()

# CI regression on recorded responses (scripts/record_regression re-records it)
if(TARGET replanbench)
  add_test(NAME regression_replay
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/regression_replay.sh $<TARGET_FILE:replanbench>
                   ${PROJECT_SOURCE_DIR})
endif()

# the faults a new user meets, through the CLI: locks, resume checks, strict inputs
if(TARGET replanbench)
  add_test(NAME faults
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/faults.sh $<TARGET_FILE:replanbench>
                   ${PROJECT_SOURCE_DIR})
endif()

# the model layer's inputs through the binary: cassettes, configurations, --image (loopback only)
if(TARGET replanbench)
  add_test(NAME integrity_vlm
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/integrity_vlm.sh $<TARGET_FILE:replanbench>
                   ${PROJECT_SOURCE_DIR})
  set_tests_properties(integrity_vlm PROPERTIES LABELS vlm TIMEOUT 300)
endif()

# inputs the loop checks on the way in and on --resume, through the CLI
if(TARGET replanbench)
  add_test(NAME integrity_loop
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/integrity_loop.sh $<TARGET_FILE:replanbench>
                   ${PROJECT_SOURCE_DIR})
endif()

# the subcommands of the CLI (src/cli/cmd_<name>.cc), each once through the binary
if(TARGET replanbench)
  add_test(NAME cli
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/cli_test.sh $<TARGET_FILE:replanbench>
                   ${PROJECT_SOURCE_DIR})
endif()

# seeds, run's summary and signals, ablate --plan's times, exit codes: through the binary
if(TARGET replanbench)
  add_test(NAME integrity_cli
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/integrity_cli.sh $<TARGET_FILE:replanbench>
                   ${PROJECT_SOURCE_DIR})
  set_tests_properties(integrity_cli PROPERTIES TIMEOUT 300)
endif()

# same seed, same database whatever the load and --jobs: a small MuJoCo grid
# idle, under competing CPU load and with one job, compared without the volatile columns
if(TARGET replanbench)
  add_test(NAME determinism_load
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/determinism_load.sh $<TARGET_FILE:replanbench>
                   ${PROJECT_SOURCE_DIR})
  set_tests_properties(determinism_load PROPERTIES TIMEOUT 300 RUN_SERIAL TRUE)
  # reused executions and captures change no result
  add_test(NAME reuse_exact
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/reuse.sh $<TARGET_FILE:replanbench>
                   ${PROJECT_SOURCE_DIR})
  set_tests_properties(reuse_exact PROPERTIES TIMEOUT 300)
endif()

# docs/calibration.md is written by scripts/calibrate.py: it must match the committed profiles
# and the fit's results (results/calibration/fit.json) without running anything
find_program(RB_PYTHON3 python3)
if(RB_PYTHON3)
  add_test(NAME calibration_doc
           COMMAND ${RB_PYTHON3} ${PROJECT_SOURCE_DIR}/scripts/calibrate.py --check)
endif()

# the house style's size limits: no file under src/ over 600 lines, no function over 120
if(RB_PYTHON3)
  add_test(NAME source_sizes COMMAND ${RB_PYTHON3} ${PROJECT_SOURCE_DIR}/scripts/check_sizes.py)
endif()

# the results database taken on no trust: damaged databases, partial outputs, incomplete runs,
# the canonical export across --jobs
if(TARGET replanbench)
  add_test(NAME integrity_store
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/integrity_store.sh $<TARGET_FILE:replanbench>
                   ${PROJECT_SOURCE_DIR})
  set_tests_properties(integrity_store PROPERTIES TIMEOUT 300)
endif()
