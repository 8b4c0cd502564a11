# `pbd benchmark tasks --json --table FILE`: one run prints the JSON and writes the table.
# Run by ctest as cmake -DPBD=<pbd> -DOUT=<table file> -P this file.
file(REMOVE "${OUT}")
execute_process(COMMAND "${PBD}" benchmark tasks --tasks 4 --situations 1 --landmarks box --physics kinematic
                        --json --quiet --table "${OUT}"
                RESULT_VARIABLE rc OUTPUT_VARIABLE json ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "pbd benchmark tasks failed (${rc}): ${err}")
endif()
if(NOT json MATCHES "\"total_trials\": 1")
  message(FATAL_ERROR "stdout is not the run's JSON: ${json}")
endif()
if(NOT EXISTS "${OUT}")
  message(FATAL_ERROR "--table did not write ${OUT}")
endif()
file(READ "${OUT}" table)
if(NOT table MATCHES "04_lift_tray_two_arms" OR NOT table MATCHES "50/60" OR NOT table MATCHES "needs physics")
  message(FATAL_ERROR "the table misses the task, the paper's total or the failure cause:\n${table}")
endif()
